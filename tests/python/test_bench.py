"""The bench pieces over the built FMUs through fmpy: the sensor FMU (an exact copy by default,
noise of the declared standard deviation, resolution, delay, losses, FMU states that replay the
same noise), the plant's voltage limit, and the HIL loop of systems/wmr_hil_loop.toml."""
import os

import numpy as np
import pytest
from lxml import etree

from conftest import FMU_DIR
from wmrharness import master, metrics
from wmrharness.system import System

SENSOR = os.path.join(FMU_DIR, "wmr_sensor.fmu")
PLANT = os.path.join(FMU_DIR, "wmr_plant.fmu")
HIL = os.path.join(os.path.dirname(__file__), "..", "..", "systems", "wmr_hil_loop.toml")


def _sensor(params, n, h=1e-3, tag="s"):
    """The sensor stepped n times at h on the pose (k h, 0.5, 2 k h): (true poses, outputs)."""
    f = master.Fmu(SENSOR, f"sensor-{tag}")
    try:
        f.slave.setupExperiment(startTime=0.0)
        for k, v in params.items():
            f.set(k, v)
        f.slave.enterInitializationMode()
        f.slave.exitInitializationMode()
        f.running = True
        pose_vr, out_vr = f.vr(["x", "y", "phi"]), f.vr(["x_meas", "y_meas", "phi_meas"])
        true, out = [], []
        for k in range(n):
            p = [k * h, 0.5, 2 * k * h]
            f.slave.setReal(pose_vr, p)
            true.append(p)
            out.append(f.slave.getReal(out_vr))
            f.slave.doStep(k * h, h)
        return np.array(true), np.array(out)
    finally:
        f.close()


def test_the_sensor_at_its_defaults_is_an_exact_copy():
    true, out = _sensor({}, 500)
    assert np.array_equal(true, out)


def test_the_sensor_noise_has_the_declared_deviation_and_zero_mean():
    n, sigma = 20000, 1e-3
    true, out = _sensor({"sigma_xy": sigma, "sigma_phi": 2e-3, "seed": 3}, n)
    e = out - true
    for col, s in [(0, sigma), (1, sigma), (2, 2e-3)]:
        # Four standard errors: s / sqrt(n) on the mean, s / sqrt(2 n) on the deviation.
        assert abs(e[:, col].mean()) < 4 * s / np.sqrt(n), col
        assert abs(e[:, col].std(ddof=1) - s) < 4 * s / np.sqrt(2 * n), col
    assert abs(np.corrcoef(e[:-1, 1], e[1:, 1])[0, 1]) < 4 / np.sqrt(n), "white"


def test_the_sensor_rounds_to_its_resolution_and_delays_by_whole_steps():
    true, out = _sensor({"quantum_xy": 1e-2, "delay": 3e-3}, 100)
    # Rounding half away from zero (the values here are >= 0).
    assert np.allclose(out[3:, 0], np.floor(true[:-3, 0] / 1e-2 + 0.5) * 1e-2, rtol=0, atol=1e-15)
    assert np.array_equal(out[3:, 2], true[:-3, 2]), "phi: delayed, not rounded"
    assert np.array_equal(out[:3], np.repeat(out[:1], 3, axis=0)), "the first sample before the delay"


def test_lost_samples_hold_the_previous_one():
    _, out = _sensor({"dropout": 0.3, "seed": 5}, 2000)
    held = np.mean(np.all(out[1:] == out[:-1], axis=1))
    assert 0.25 < held < 0.35, held


def test_fmu_states_replay_the_same_noise():
    f = master.Fmu(SENSOR, "sensor-state")
    try:
        f.slave.setupExperiment(startTime=0.0)
        f.set("sigma_xy", 1e-3)
        f.set("dropout", 0.2)
        f.slave.enterInitializationMode()
        f.slave.exitInitializationMode()
        f.running = True
        out_vr = f.vr(["x_meas", "y_meas", "phi_meas"])
        for k in range(50):
            f.slave.doStep(k * 1e-3, 1e-3)
        state = f.slave.getFMUstate()
        blob = f.slave.serializeFMUstate(state)

        def run():
            vals = []
            for k in range(50, 100):
                vals.append(f.slave.getReal(out_vr))
                f.slave.doStep(k * 1e-3, 1e-3)
            return vals

        first = run()
        f.slave.setFMUstate(state)
        assert run() == first
        f.slave.setFMUstate(f.slave.deSerializeFMUstate(blob))
        assert run() == first
        f.slave.freeFMUstate(state)
    finally:
        f.close()


def _plant(u, saturate, u_max=24.0):
    f = master.Fmu(PLANT, f"plant-sat-{u}-{saturate}")
    try:
        f.slave.setupExperiment(startTime=0.0)
        f.set("saturate", saturate)
        f.set("u_max", u_max)
        f.slave.enterInitializationMode()
        f.slave.setReal(f.vr(["u1", "u2"]), [u, u])
        f.slave.exitInitializationMode()
        f.running = True
        for k in range(100):
            f.slave.doStep(k * 1e-3, 1e-3)
        return f.slave.getReal(f.vr(["x", "v"])), f.slave.getBoolean([f.vars["saturated"].valueReference])[0]
    finally:
        f.close()


def test_the_plant_clips_its_voltages_and_says_so():
    clipped, flag = _plant(30.0, True)
    at_limit, flag_at = _plant(24.0, True)
    free, flag_free = _plant(30.0, False)
    assert clipped == at_limit and flag and not flag_at and not flag_free
    assert free[1] > clipped[1]


@pytest.mark.parametrize("name", ["bench_ideal", "bench_mocap", "bench_odometry", "saturated_12V"])
def test_the_hil_loop_runs_each_bench_condition(name):
    system = master.System.load(HIL)
    res = master.run(FMU_DIR, stop=6.0, parameter_set=name, system=system)
    m = metrics.compute(res)
    assert m["all_finite"] and m["max_e_after_3.124s"] < 0.05, (name, m)
    assert "sensor.x_meas" in res.signals


def test_the_hil_ssp_is_valid():
    import zipfile

    import fmpy.ssp

    z = zipfile.ZipFile(os.path.join(FMU_DIR, "wmr_hil_loop.ssp"))
    schema = etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.ssp.__file__), "schema", "SystemStructureDescription.xsd"))
    assert schema.validate(etree.fromstring(z.read("SystemStructure.ssd"))), schema.error_log
    assert "resources/wmr_sensor.fmu" in z.namelist() and "resources/saturated_12V.ssv" in z.namelist()


def test_the_robustness_study_runs_in_its_quick_mode(tmp_path):
    from wmrharness.studies import robustness

    quick = [("noise", [("1 mm / 1 mrad", {"sensor.sigma_xy": 1e-3, "sensor.sigma_phi": 1e-3})]),
             ("saturation", [("2 V", {"plant.saturate": "true", "plant.u_max": 2.0})])]
    rows = robustness.run_study(FMU_DIR, str(tmp_path / "rob"), stop=6.0, conditions=quick, with_plots=False)
    configurations = len(System.load().parameter_sets) + len(robustness.PATHS)
    assert len(rows) == configurations * 2 and all(r[-1] == "ok" for r in rows), rows
    by = {(r[0], r[1]): r for r in rows}
    # Pose noise turns into voltage jumps of volts per step (9.3 V measured for 20 s).
    assert by[("proposed", "noise")][4] > 1.0
    # The snake runs on the bench loop on any path, with the paper's controller and the calm
    # option: 1 mm of noise makes both jump by volts (the calm option is no noise filter; that is
    # pose_noise's prefilter).
    assert by[("snake", "noise")][4] > 1.0 and by[("snake + calm", "noise")][4] > 1.0
    text = (tmp_path / "rob" / "ROBUSTNESS.md").read_text()
    assert "max \\|e_i\\| last 5 s" in text and text.count("\n| proposed |") == 2
