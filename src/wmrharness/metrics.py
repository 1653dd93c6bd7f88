"""The metrics of a closed-loop run and its error signals, as wmr-cosim computes them
(wmr-model/src/metrics.rs: the one definition both masters use) from the run's signals. The
position errors e_i are the robot's own, its pose against the reference at the same point;
e_theta_i, the voltages and the estimates are the controller's outputs."""
from __future__ import annotations

import numpy as np

from . import cosim


def __getattr__(name):
    """PAPER_E_BOUND and PAPER_E_THETA_BOUND: the bounds section V reports for the proposed
    controller (wmr-cosim --claims)."""
    keys = {"PAPER_E_BOUND": "e_bound", "PAPER_E_THETA_BOUND": "e_theta_bound"}
    if name in keys:
        return cosim.claims()["proposed"][keys[name]]
    raise AttributeError(name)


def compute(res, against: str | None = None) -> dict:
    """The metrics of run `res` (the keys of metrics.json); `against` a configuration of
    section V adds the run against its claim."""
    return cosim.measure(res, against)["metrics"]


def errors(res) -> dict:
    """The error signals of run `res`: e1, e2, e3 (14), e_max = max_i |e_i| and
    e_theta_max = max_i |e_theta_i|, one value per communication point (NaN where a run's
    signals were not finite)."""
    return {k: np.asarray(v, dtype=float) for k, v in cosim.measure(res, errors=True)["errors"].items()}


def error_norms(res):
    """max_i |e_i| and max_i |e_theta_i| per communication point."""
    e = errors(res)
    return e["e_max"], e["e_theta_max"]


def max_abs_u(m: dict) -> float:
    """The largest |u| the controller asked for, from the metrics' u1_range and u2_range."""
    return max(abs(x) for x in (*m["u1_range"], *m["u2_range"]))
