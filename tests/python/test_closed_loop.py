"""The closed loop of section V through fmpy over the real .fmu files."""
import numpy as np
import pytest

from conftest import CONTROLLER, FMU_DIR, PLANT, section_v
from wmrharness import master, metrics


# The measured reproduction of section V (docs/paper-notes.md, "Measured against the paper"):
# |e_i| into 2.402e-2 from 3.117 s, max |e_theta| after 4.96 s 1.894e-3. Tolerances: 10 ms on
# the settling time (ten samples) and 2 % on the maximum, far above the last-bit differences a
# compiler change could make and far below what a changed law or wiring makes.
MEASURED_SETTLE_E = 3.117
MEASURED_MAX_E_THETA = 1.894e-3


def test_proposed_scheme_reproduces_the_measured_section_v_result():
    m = metrics.compute(section_v("proposed"))
    assert m["all_finite"]
    assert m["settle_e_paper_bound"] == pytest.approx(MEASURED_SETTLE_E, abs=0.01), m
    assert m["max_e_theta_after_4.96s"] == pytest.approx(MEASURED_MAX_E_THETA, rel=0.02), m
    assert m["u1_range"][1] < 5 and m["u2_range"][0] > -5, m


def test_the_papers_velocity_error_bound_is_not_met_as_documented():
    # The paper claims max |e_theta| <= 5.909e-4 after 4.96 s; with its adaptation law (19) the
    # observer keeps a bias and the error stays about 3 times above (docs/paper-notes.md, item
    # 5). If this starts failing, the reproduction table of docs/results.md is stale.
    m = metrics.compute(section_v("proposed"))
    assert m["max_e_theta_after_4.96s"] > 2 * metrics.PAPER_E_THETA_BOUND, m
    assert m["bias_v_hat_minus_v_last_5s"] > 5e-3 and m["bias_omega_hat_minus_omega_last_5s"] > 0.03, m


def test_the_output_error_adaptation_law_removes_the_bias_and_meets_the_papers_bounds():
    # Parameter set output_error (adaptation = 2, not in the paper): the targets of the "beyond
    # the paper" work, through the real FMUs, 20 s at 1 ms.
    m = metrics.compute(section_v("output_error"))
    assert m["all_finite"]
    assert abs(m["bias_v_hat_minus_v_last_5s"]) < 1e-3, m
    assert abs(m["bias_omega_hat_minus_omega_last_5s"]) < 5e-3, m
    assert m["settle_e_paper_bound"] is not None and m["settle_e_paper_bound"] <= 3.2, m
    # Its velocity error beats the paper's controller (1.894e-3) with the default one-sample
    # delay (measured 1.237e-3), and meets the paper's bound with direct feedthrough in a
    # Gauss-Seidel master (5.575e-4): the switching of (32) it provokes is sensitive to the delay.
    assert m["max_e_theta_after_4.96s"] < metrics.compute(section_v("proposed"))["max_e_theta_after_4.96s"], m
    ft = metrics.compute(master.run(FMU_DIR, stop=20.0, parameter_set="output_error", sets=["controller.output_timing=1"]))
    assert ft["max_e_theta_after_4.96s"] <= metrics.PAPER_E_THETA_BOUND, ft


def test_itsm_converges_faster_than_conventional_ism():
    itsm = metrics.compute(section_v("proposed"))
    ism = metrics.compute(section_v("ism"))
    assert ism["all_finite"]
    assert itsm["settle_e_paper_bound"] < ism["settle_e_paper_bound"], (itsm, ism)
    assert itsm["max_e_theta_after_4.96s"] < ism["max_e_theta_after_4.96s"]


def test_high_gain_observer_comparison_converges_with_larger_voltages():
    m = metrics.compute(section_v("hgo"))
    assert m["all_finite"]
    assert m["settle_e_paper_bound"] is not None and m["settle_e_paper_bound"] < 10, m
    assert m["u1_range"][0] < -5, m


def _plant_alone(steps, stop):
    """The plant FMU under held voltages, stepped by the repeated pattern `steps`: {time: pose}."""
    f = master.Fmu(PLANT, "plant-steps")
    try:
        f.slave.setupExperiment(startTime=0.0)
        f.slave.setReal(f.vr(["u1", "u2"]), [1.0, 0.5])
        f.slave.enterInitializationMode()
        f.slave.exitInitializationMode()
        times, hs = master.pattern_points(0.0, stop, steps or [1e-3])
        out = {}
        for t, h in zip(times, hs):
            f.slave.doStep(t, h)
            out[round(t + h, 9)] = f.slave.getReal(f.vr(["x", "y", "phi", "v", "omega"]))
        return out
    finally:
        f.close()


@pytest.mark.parametrize("pattern", [[0.25e-3, 1.75e-3], [1e-3] * 9 + [41e-3]])
def test_the_plant_gives_the_same_trajectory_whatever_the_step_pattern(pattern):
    # The plant subdivides any step into RK4 sub-steps of at most internal_step (0.25 ms), so
    # at common points a step pattern must agree with uniform 1 ms steps to the integrator's
    # rounding, not to a loose tolerance: a plant that assumed 1 ms steps is off by the
    # fraction of the step it ignores (about 75 % of the motion over a 1.75 ms step).
    uniform = _plant_alone(None, 0.2)
    varied = _plant_alone(pattern, 0.2)
    common = sorted(set(uniform) & set(varied))
    assert len(common) >= 4
    for t in common:
        assert varied[t] == pytest.approx(uniform[t], rel=1e-11, abs=1e-13), t


def test_variable_communication_steps_give_a_converging_loop():
    # The closed loop under an alternating pattern: the controller's own numbers under such
    # patterns are checked bit for bit against the pure-Rust loop in tests/rust/pure_loop.rs.
    res = master.run(FMU_DIR, stop=20.0, steps=[0.25e-3, 1.75e-3])
    assert np.isclose(res.t[-1], 20.0)
    m = metrics.compute(res)
    assert m["all_finite"] and m["settle_e_paper_bound"] is not None and m["settle_e_paper_bound"] < 5, m


def test_parameter_override_changes_the_run_and_still_converges():
    res = master.run(FMU_DIR, stop=20.0, sets=["plant.m=40"])
    m = metrics.compute(res)
    base = section_v("proposed")
    assert not np.array_equal(res["x"], base["x"])
    assert m["all_finite"] and m["settle_e_paper_bound"] is not None and m["settle_e_paper_bound"] < 10, m


def test_two_runs_are_bit_identical():
    a = master.run(FMU_DIR, stop=2.0)
    b = master.run(FMU_DIR, stop=2.0)
    for name in a.signals:
        assert np.array_equal(a[name], b[name]), name


def _pair(tag):
    return [master.Fmu(PLANT, f"plant{tag}"), master.Fmu(CONTROLLER, f"controller{tag}")]


def _session(pair, stop):
    return master.Session(master.plan(stop=stop, fmu_dir=FMU_DIR), fmus=pair)


def test_two_instances_alive_in_one_process_match_a_solo_run():
    solo = master.run(FMU_DIR, stop=2.0)
    a, b = _pair("A"), _pair("B")
    try:
        # Interleave two loops step by step.
        sa, sb = _session(a, 2.0), _session(b, 2.0)
        for k in range(2000):
            for s in (sa, sb):
                s.advance(k * 1e-3, 1e-3)
        for p in (a, b):
            x = p[0].slave.getReal(p[0].vr(["x", "y", "phi"]))
            assert x == [solo["x"][-1], solo["y"][-1], solo["phi"][-1]]
    finally:
        for p in (a, b):
            for f in p:
                f.close()


def _run_to(session, pair, t0, t1, h=1e-3):
    for k in range(int(round((t1 - t0) / h))):
        session.advance(t0 + k * h, h)
    return pair[0].slave.getReal(pair[0].vr(["x", "y", "phi", "v", "omega"])) + pair[1].slave.getReal(pair[1].vr(["u1", "u2", "v_hat", "s1"]))


def test_fmu_state_restore_and_serialization_are_bit_identical():
    pair = _pair("S")
    try:
        s = _session(pair, 20.0)
        _run_to(s, pair, 0.0, 5.0)
        states = [f.slave.getFMUstate() for f in pair]
        first = _run_to(s, pair, 5.0, 6.0)
        for f, st in zip(pair, states):
            f.slave.setFMUstate(st)
        s.exchange()
        again = _run_to(s, pair, 5.0, 6.0)
        assert first == again
        # Serialize at 6 s, go on, come back from the bytes.
        blobs = [f.slave.serializeFMUstate(f.slave.getFMUstate()) for f in pair]
        ahead = _run_to(s, pair, 6.0, 6.5)
        for f, blob in zip(pair, blobs):
            f.slave.setFMUstate(f.slave.deSerializeFMUstate(blob))
        s.exchange()
        assert _run_to(s, pair, 6.0, 6.5) == ahead
        # A buffer from the other model is refused, naming why.
        with pytest.raises(master.FMICallException):
            pair[1].slave.deSerializeFMUstate(blobs[0])
        assert "belongs to the model with GUID" in pair[1].messages[-1][1]
    finally:
        for f in pair:
            f.close()


def test_reset_then_rerun_is_bit_identical():
    pair = _pair("R")
    try:
        a = master.run(stop=1.0, fmus=pair)
        for f in pair:
            f.slave.reset()
        b = master.run(stop=1.0, fmus=pair)
        for name in a.signals:
            assert np.array_equal(a[name], b[name]), name
    finally:
        for f in pair:
            f.close()


@pytest.mark.parametrize("scheme", ["jacobi", "jacobi-reread"])
def test_the_defaults_give_the_gauss_seidel_loop_in_jacobi_and_re_reading_fmpy_masters(scheme):
    # With the default output timing no output depends on an input at the same point, so the
    # exchange order and extra reads change no bit of any signal (measured 0.019356 in all).
    gs = section_v("proposed")
    other = master.run(FMU_DIR, stop=20.0, parameter_set="proposed", scheme=scheme)
    assert list(other.signals) == list(gs.signals)
    for name in gs.signals:
        assert np.array_equal(other[name].view(np.uint64), gs[name].view(np.uint64)), name
    e = metrics.compute(other)["max_e_last_5s"]
    assert e < metrics.PAPER_E_BOUND and abs(e / 0.0194 - 1) < 0.1, e
