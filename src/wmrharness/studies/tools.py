"""The closed loop's system files in other tools: libcosim (libcosimpy) on the SSP or the OSP
system structure, and the Rust master wmr-cosim, measured by the same metrics (max |e_i| over
the last 5 s, max |e_theta| after 4.96 s)."""
from __future__ import annotations

import json
import os
import subprocess
import tempfile

import numpy as np

from .. import paths


def libcosim(fmu_dir: str, source: str = "ssp", output_timing: int | None = None, h: float = 1e-3, stop: float = 20.0):
    """Runs the loop in libcosim from `<fmu_dir>/wmr_closed_loop.ssp` (source "ssp") or
    `<fmu_dir>/osp/` ("osp", at its base step), with the controller's `output_timing` as shipped
    or set to the value given; returns (max |e_i| over the last 5 s, max |e_theta| after 4.96 s)
    of the communication points after the start, asserting every value finite."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    from .. import metrics
    from ..master import Result

    log_output_level(CosimLogLevel.WARNING)
    if source == "ssp":
        # The step size must be given: without it libcosimpy 0.0.6 fails on an SSD without OSP
        # annotations.
        ex = CosimExecution.from_ssp_file(os.path.join(fmu_dir, "wmr_closed_loop.ssp"), step_size=int(round(h * 1e9)))
    else:
        ex = CosimExecution.from_osp_config_file(os.path.join(fmu_dir, "osp"))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    plant, ctrl = index["plant"], index["controller"]
    refs = {i: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for i in (plant, ctrl)}
    if output_timing is not None:
        assert ex.integer_initial_value(ctrl, refs[ctrl]["output_timing"], output_timing)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    c_names = ["x_r", "y_r", "phi_r", "e_v", "e_omega", "u1", "u2", "v_hat", "omega_hat"]
    p_names = ["x", "y", "phi", "v", "omega"]
    c_vrs = [refs[ctrl][n] for n in c_names]
    p_vrs = [refs[plant][n] for n in p_names]
    n = int(round(stop / h))
    rows = np.empty((n, len(p_names) + len(c_names)))
    for k in range(n):
        if not ex.step():
            raise RuntimeError(f"libcosim refused step {k}")
        rows[k] = obs.last_real_values(plant, p_vrs) + obs.last_real_values(ctrl, c_vrs)
        if not np.all(np.isfinite(rows[k])):
            raise RuntimeError(f"non-finite value at step {k}: {rows[k]}")
    names = p_names + [f"controller.{c}" for c in c_names]
    res = Result(t=h * np.arange(1, n + 1), signals={name: rows[:, j] for j, name in enumerate(names)})
    m = metrics.compute(res)
    return m["max_e_last_5s"], m["max_e_theta_after_4.96s"]


def wmr_cosim(fmu_dir: str, scheme: str, output_timing: int, h: float):
    """The same two numbers from the Rust master."""
    with tempfile.TemporaryDirectory() as d:
        r = subprocess.run([paths.wmr_cosim(), "--fmu-dir", fmu_dir, "--step", repr(h), "--scheme", scheme,
                            "--set", f"controller.output_timing={output_timing}", "--out", os.path.join(d, "run")],
                           capture_output=True, text=True, check=True)
    m = json.loads(r.stdout)
    return m["max_e_last_5s"], m["max_e_theta_after_4.96s"]


def schemes_table(fmu_dir: str) -> str:
    """Markdown: both numbers for output_timing 2 (the default) and 1 under every scheme of
    wmr-cosim and in libcosim (whose fixed-step algorithm is Jacobi), at 1 and 5 ms."""
    lines = [
        "| master | h | `output_timing` = 2 (default) | `output_timing` = 1 |",
        "|---|---|---|---|",
    ]
    fmt = lambda p: f"{p[0]:.4f} / {p[1]:.3g}"
    for h in (1e-3, 5e-3):
        for label, run in [
            ("wmr-cosim, Gauss-Seidel", lambda t, h=h: wmr_cosim(fmu_dir, "gauss-seidel", t, h)),
            ("wmr-cosim, Jacobi", lambda t, h=h: wmr_cosim(fmu_dir, "jacobi", t, h)),
            ("wmr-cosim, Jacobi reading every output again after setting the inputs", lambda t, h=h: wmr_cosim(fmu_dir, "jacobi-reread", t, h)),
            ("libcosim (SSP)", lambda t, h=h: libcosim(fmu_dir, "ssp", t, h)),
        ]:
            lines.append(f"| {label} | {h * 1e3:g} ms | {fmt(run(2))} | {fmt(run(1))} |")
    return "\n".join(lines) + "\n"
