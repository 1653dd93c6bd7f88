"""The harness measures and writes a run through wmr-cosim (--metrics): the metrics of
wmr-model/src/metrics.rs on the fmpy master's signals, the files the Rust master writes."""
import csv

import numpy as np
import pytest

from conftest import FMU_DIR
from wmrharness import cosim, master, metrics
from wmrharness.output import write_run

CONTROLLER = ["x_r", "y_r", "phi_r", "e_v", "e_omega", "u1", "u2", "v_hat", "omega_hat"]


def synthetic(n=11, **override):
    """A run of n points over 1 s: the robot at rest at the origin, heading 0, the reference
    moving along x (x_r = t), so e1 = t, e2 = e3 = 0 (14)."""
    t = np.linspace(0.0, 1.0, n)
    signals = {k: np.zeros(n) for k in ["x", "y", "phi", "v", "omega"]}
    signals.update({f"controller.{k}": np.zeros(n) for k in CONTROLLER})
    signals["controller.x_r"] = t.copy()
    signals.update(override)
    return master.Result(t=t, signals=signals)


def test_the_error_signals_are_those_of_14():
    res = synthetic(phi=np.full(11, np.pi / 2))
    e = metrics.errors(res)
    # Heading pi/2: the reference ahead along x is to the robot's right, e2 = -x_r.
    assert np.allclose(e["e1"], 0.0, atol=1e-15) and np.allclose(e["e2"], -res.t)
    assert np.allclose(e["e3"], -np.pi / 2) and np.allclose(e["e_max"], np.maximum(res.t, np.pi / 2))
    m = metrics.compute(res)
    assert m["samples"] == 11 and m["stop_time"] == 1.0 and m["all_finite"] is True
    assert m["max_e_theta_after_4.96s"] is None, "a 1 s run does not reach the paper's time"


def test_a_run_that_is_not_finite_is_measured_not_refused():
    u1 = np.zeros(11)
    u1[5] = np.nan
    res = synthetic(**{"controller.u1": u1})
    m = metrics.compute(res)
    assert m["all_finite"] is False


def test_bad_signals_are_named():
    res = synthetic()
    del res.signals["controller.u1"]
    with pytest.raises(master.MasterError, match='the run has no signal "controller.u1"'):
        metrics.compute(res)
    with pytest.raises(master.MasterError, match='--against "fast": section V reports no such configuration'):
        metrics.compute(synthetic(), against="fast")


def test_the_written_signals_are_the_masters_values_to_the_bit(tmp_path):
    res = master.run(FMU_DIR, stop=0.5, parameter_set="pose_noise")
    m = write_run(res, "pose_noise", str(tmp_path), with_figures=False, against="proposed")
    assert m["settle_e_into_paper_bound_of_this_config"] == m["settle_e_paper_bound"]
    with open(tmp_path / "signals.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time"] + list(res.signals)
    written = np.array([[float(x) for x in r] for r in rows[1:]])
    sent = np.column_stack([res.t] + list(res.signals.values()))
    assert written.view(np.uint64).tolist() == sent.view(np.uint64).tolist()


def test_the_tail_metrics_are_judged_over_the_last_5_s_exactly():
    """Errors of 1e-3 but for a peak 0.5 s inside the last 5 s (5e-3 at 15.5 s) and a larger
    one 0.5 s outside (9e-3 at 14.5 s): a window of 4 s would give 1e-3, one of 6 s 9e-3; an
    observer bias of 0.2 from 14.5 s to 15 s lies outside it."""
    t = np.arange(20001) * 1e-3
    e = np.full(t.size, 1e-3)
    e[15500], e[14500] = 5e-3, 9e-3
    bias = np.where((t >= 14.5) & (t < 15.0), 0.2, 0.0)
    # The robot at x = -e, heading 0, the reference at rest at the origin: e1 = e (14).
    res = synthetic(n=t.size, x=-e, **{"controller.x_r": np.zeros(t.size), "controller.e_v": e,
                                       "controller.v_hat": bias, "controller.omega_hat": bias})
    res.t = t
    m = metrics.compute(res)
    assert m["max_e_last_5s"] == 5e-3 and m["max_e_theta_last_5s"] == 5e-3
    assert m["bias_v_hat_minus_v_last_5s"] == 0.0 and m["bias_omega_hat_minus_omega_last_5s"] == 0.0


def test_the_claims_are_those_of_section_v():
    c = cosim.claims()
    assert sorted(c) == ["hgo", "ism", "proposed"]
    assert metrics.PAPER_E_BOUND == c["proposed"]["e_bound"] == 2.402e-2
    assert metrics.PAPER_E_THETA_BOUND == 5.909e-4
