"""Where the harness finds the project's files: the built FMUs, the system files, the example
sweep specifications and the Rust master (which also resolves every run's plan for the fmpy
master). Each is an environment variable if set, else the folder of that name in the working
directory or the nearest parent that has one (a checkout, wherever in it the command runs),
else what the installed release ships (the wheel of scripts/release carries the FMUs, the
system files and the examples in `wmrharness/_bundle/`, and wmr-cosim beside the Python
interpreter's scripts), else that folder under the working directory (so the error names where
it looked). A development install (scripts/setup) has no bundle: the checkout's are used."""
from __future__ import annotations

import os
import shutil
import sysconfig
from importlib import resources

# The folder of the installed release's files inside the package (scripts/release fills it).
BUNDLE = "_bundle"


def bundle(relative: str) -> str | None:
    """`relative` in the installed release's bundle, if the package has one."""
    root = resources.files("wmrharness").joinpath(BUNDLE)
    candidate = root.joinpath(*relative.split("/"))
    # The wheel installs as files, so the bundle is a real folder.
    return str(candidate) if candidate.is_dir() or candidate.is_file() else None


def _found(relative: str, variable: str, shipped: str | None = None) -> str:
    if os.environ.get(variable):
        return os.environ[variable]
    here = os.getcwd()
    d = here
    while True:
        candidate = os.path.join(d, relative)
        if os.path.exists(candidate):
            return candidate
        parent = os.path.dirname(d)
        if parent == d:
            break
        d = parent
    return (shipped and bundle(shipped)) or os.path.join(here, relative)


def fmu_dir() -> str:
    """$WMR_FMU_DIR, else target/fmu (scripts/build-fmus writes it), else the release's FMUs."""
    return _found(os.path.join("target", "fmu"), "WMR_FMU_DIR", "fmu")


def systems_dir() -> str:
    """$WMR_SYSTEMS_DIR, else systems/ (the system files of the checkout), else the release's."""
    return _found("systems", "WMR_SYSTEMS_DIR", "systems")


def examples_dir() -> str:
    """examples/ of the checkout beside its systems/ (the sweep specifications), else the
    release's."""
    beside = os.path.join(os.path.dirname(systems_dir()), "examples")
    return beside if os.path.isdir(beside) else (bundle("examples") or beside)


# The error when wmr_cosim() names no executable.
NO_WMR_COSIM = "{}: no wmr-cosim here (build it with cargo build --release -p wmr-cosim, or set WMR_COSIM)"


def wmr_cosim() -> str:
    """$WMR_COSIM, else target/release/wmr-cosim (cargo build --release -p wmr-cosim), else the
    release's, installed beside this interpreter's scripts, else a wmr-cosim on the PATH
    (cargo install --path wmr-cosim)."""
    found = _found(os.path.join("target", "release", "wmr-cosim"), "WMR_COSIM")
    if os.path.exists(found):
        return found
    installed = os.path.join(sysconfig.get_path("scripts"), "wmr-cosim")
    return installed if os.path.isfile(installed) else shutil.which("wmr-cosim") or found
