import os

import pytest

from wmrharness import interface, master

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
FMU_DIR = os.environ.get("WMR_FMU_DIR", os.path.join(ROOT, "target", "fmu"))
PLANT = os.path.join(FMU_DIR, "wmr_plant.fmu")
CONTROLLER = os.path.join(FMU_DIR, "wmr_controller.fmu")
REFERENCE = os.path.join(FMU_DIR, "wmr_reference.fmu")
TRAJECTORY = os.path.join(ROOT, "systems", "wmr_trajectory_loop.toml")
# Every FMU the build packs, by model identifier.
FMUS = interface.project_fmus()


def pytest_sessionstart(session):
    for p in (PLANT, CONTROLLER, REFERENCE):
        if not os.path.isfile(p):
            raise pytest.UsageError(f"{p} is missing: run scripts/build-fmus (scripts/test does) first")


_cache = {}


def section_v(config: str, step: float = 1e-3):
    """The 20 s run of one configuration, computed once per session."""
    key = (config, step)
    if key not in _cache:
        _cache[key] = master.run(FMU_DIR, stop=20.0, step=step, parameter_set=config)
    return _cache[key]
