"""Metrics of a closed-loop run, computed from the raw signals (the definitions of the Rust
closed_loop::Metrics). The position errors e_i are the robot's own, its pose against the
reference at the same point; e_theta_i, the voltages and the estimates are the controller's
outputs."""
from __future__ import annotations

import numpy as np

PAPER_E_BOUND = 2.402e-2
PAPER_E_THETA_BOUND = 5.909e-4


def settling_time(t, value, bound):
    """First time after which value <= bound holds to the end (None if it never does)."""
    bad = np.nonzero(value > bound)[0]
    if bad.size == 0:
        return float(t[0])
    if bad[-1] + 1 >= len(t):
        return None
    return float(t[bad[-1] + 1])


def _max(values, mask):
    """max over the masked samples, None when the run does not reach them."""
    return float(values[mask].max()) if mask.any() else None


def max_abs_u(m: dict) -> float:
    """The largest |u| the controller asked for, from the metrics' u1_range and u2_range."""
    return max(abs(x) for x in (*m["u1_range"], *m["u2_range"]))


E_SOURCE = "plant pose (x, y, phi) against the reference (controller x_r, y_r, phi_r) at the same communication point, eq. (14)"


def tracking_error(x, y, phi, x_r, y_r, phi_r):
    """The tracking errors (14) e1, e2, e3 of the robot's pose against the reference pose (the
    expression of wmr_model::reference::tracking_error, so both masters agree to the bit)."""
    dx, dy = x_r - x, y_r - y
    sp, cp = np.sin(phi), np.cos(phi)
    return np.vstack([dx * cp + dy * sp, -dx * sp + dy * cp, phi_r - phi])


def position_errors(res):
    """e1, e2, e3 (rows) of the robot: the plant's pose against the controller's reference."""
    c = lambda n: res[f"controller.{n}"]
    return tracking_error(res["x"], res["y"], res["phi"], c("x_r"), c("y_r"), c("phi_r"))


def error_norms(res):
    """max_i |e_i| of the robot (position_errors) and max_i |e_theta_i| of the controller, per
    communication point."""
    c = lambda n: res[f"controller.{n}"]
    e = np.max(np.abs(position_errors(res)), axis=0)
    eth = np.max(np.abs(np.vstack([c("e_v"), c("e_omega")])), axis=0)
    return e, eth


def compute(res) -> dict:
    t = res.t
    c = lambda n: res[f"controller.{n}"]
    e, eth = error_norms(res)
    end = t[-1]
    last5 = t >= end - 5.0 - 1e-12
    u1, u2 = c("u1"), c("u2")
    after1 = t[:-1] >= 1.0
    jumps = np.maximum(np.abs(np.diff(u1)), np.abs(np.diff(u2)))[after1]
    finite = all(np.all(np.isfinite(v)) for v in res.signals.values())
    return {
        "stop_time": float(end),
        "samples": int(len(t)),
        "settle_e_paper_bound": settling_time(t, e, PAPER_E_BOUND),
        "settle_e_1e-2": settling_time(t, e, 1e-2),
        "settle_e_theta_paper_bound": settling_time(t, eth, PAPER_E_THETA_BOUND),
        "settle_e_theta_1e-2": settling_time(t, eth, 1e-2),
        "max_e_theta_after_4.96s": _max(eth, t >= 4.96 - 1e-12),
        "max_e_after_3.124s": _max(e, t >= 3.124 - 1e-12),
        "max_e_last_5s": _max(e, last5),
        "max_e_theta_last_5s": _max(eth, last5),
        "u1_range": [float(u1.min()), float(u1.max())],
        "u2_range": [float(u2.min()), float(u2.max())],
        "max_u_jump_after_1s": float(jumps.max()) if jumps.size else 0.0,
        "bias_v_hat_minus_v_last_5s": float(np.mean(c("v_hat")[last5] - res["v"][last5])),
        "bias_omega_hat_minus_omega_last_5s": float(np.mean(c("omega_hat")[last5] - res["omega"][last5])),
        "all_finite": bool(finite),
    }
