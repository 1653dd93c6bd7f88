"""Each FMU on its own, as a tool sees it: validation, model structure, standalone simulation."""
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import CONTROLLER, FMU_DIR, FMUS, PLANT, REFERENCE, ROOT


def test_validate_fmu_reports_no_problem():
    assert validate_fmu(PLANT) == []
    assert validate_fmu(CONTROLLER) == []
    assert validate_fmu(REFERENCE) == []


def test_one_version_and_one_licence_for_the_workspace_the_package_and_every_fmu():
    """The workspace's version and licence (Cargo.toml) are the Python package's and every
    FMU's, in both FMI versions, beside one copyright notice and the licence files."""
    import importlib.metadata
    import os
    import re

    manifest = open(os.path.join(ROOT, "Cargo.toml")).read()
    package = manifest[manifest.index("[workspace.package]"):]
    version = re.search(r'^version = "([^"]+)"', package, re.M).group(1)
    licence = re.search(r'^license = "([^"]+)"', package, re.M).group(1)
    assert licence == "MIT OR Apache-2.0"
    assert importlib.metadata.version("wmrharness") == version
    assert importlib.metadata.metadata("wmrharness")["License"] == licence
    seen = set()
    for fmu in FMUS:
        for path in (os.path.join(FMU_DIR, f"{fmu}.fmu"), os.path.join(FMU_DIR, "fmi3", f"{fmu}.fmu")):
            md = read_model_description(path)
            assert (md.version, md.license) == (version, licence), path
            seen.add(md.copyright)
    assert len(seen) == 1 and seen.pop().startswith("Copyright (c) ")
    for name in ("LICENSE-MIT", "LICENSE-APACHE", "CHANGELOG.md"):
        assert os.path.isfile(os.path.join(ROOT, name)), name


def _deps(path):
    md = read_model_description(path)
    return {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}


def test_model_structure_declares_direct_feedthrough():
    plant = _deps(PLANT)
    assert set(plant) == {"x", "y", "phi", "v", "omega", "saturated"}
    assert all(d == [] for d in plant.values()), plant
    ctrl = _deps(CONTROLLER)
    pose = ["phi", "x", "y"]
    reference = ["omega_ref", "phi_ref", "v_ref", "x_ref", "y_ref"]
    for name in ["u1", "u2", "e1", "e2", "e3", "e_v", "e_omega", "s1", "s2", "v_c", "omega_c"]:
        assert ctrl[name] == sorted(pose + reference), (name, ctrl[name])
    for name in ["v_hat", "omega_hat"]:
        assert ctrl[name] == pose, (name, ctrl[name])
    assert [ctrl["x_r"], ctrl["y_r"], ctrl["phi_r"]] == [["x_ref"], ["y_ref"], ["phi_ref"]]
    assert ctrl["x_hat"] == []
    # The reference robot has no inputs: its outputs depend on time only.
    assert all(d == [] for d in _deps(REFERENCE).values())


def test_every_variable_has_a_description_and_si_units():
    for path in (PLANT, CONTROLLER, REFERENCE):
        md = read_model_description(path)
        units = {u.name for u in md.unitDefinitions}
        for v in md.modelVariables:
            assert v.description, v.name
            if v.unit:
                assert v.unit in units, v.name


def test_plant_alone_runs_to_stop_time():
    res = simulate_fmu(PLANT, stop_time=20.0, start_values={"u1": 1.0, "u2": 1.0})
    assert np.isclose(res["time"][-1], 20.0)
    # Equal voltages, eq. (4) with f of section V: v' = 0.8 v + 0.5 + 3 sin(0.01 t) + a11 U1 - a12 v
    # settles (time constant 1/(a12 - 0.8) = 0.37 s, slow drift) at the quasi-static value.
    a11, a12 = 0.687240, 3.482014
    v_qs = (2 * a11 + 0.5 + 3 * np.sin(0.2)) / (a12 - 0.8)
    assert abs(res["v"][-1] - v_qs) < 0.01, (res["v"][-1], v_qs)


def test_controller_alone_runs_to_stop_time():
    res = simulate_fmu(CONTROLLER, stop_time=2.0, start_values={"x": 0.1, "y": 0.2})
    assert np.isclose(res["time"][-1], 2.0)
    for name in ["u1", "u2", "v_hat", "e1"]:
        assert np.all(np.isfinite(res[name])), name


def test_invalid_parameter_is_refused_at_exit_initialization_and_nothing_is_lost():
    from wmrharness import master

    ctrl = master.Fmu(CONTROLLER, "c")
    try:
        ctrl.slave.setupExperiment(startTime=0.0)
        ctrl.set("gamma1", 1.0)  # on its declared max, but 0 < gamma1 < 1 is required by (29)
        ctrl.slave.enterInitializationMode()
        ctrl.slave.setReal(ctrl.vr(["x", "y"]), [0.1, 0.2])
        with pytest.raises(master.FMICallException):
            ctrl.slave.exitInitializationMode()
        assert "parameter `gamma1` = 1: must satisfy 0 < value < 1" in ctrl.messages[-1][1]
        # Still in initialisation mode with every value kept: fix the parameter and go on.
        ctrl.set("gamma1", 0.8)
        ctrl.slave.exitInitializationMode()
        assert ctrl.slave.getReal(ctrl.vr(["x", "y"])) == [0.1, 0.2]
        ctrl.slave.doStep(0.0, 1e-3)
    finally:
        ctrl.close()
