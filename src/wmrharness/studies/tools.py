"""The closed loop's system files in other tools: libcosim (libcosimpy) on the SSP or the OSP
system structure, and the Rust master wmr-cosim, measured the same way (max |e_i| over the last
5 s, max |e_theta| after 4.96 s)."""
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
    or set to the value given; returns (max |e_i| over the last 5 s, e_i of the plant's pose
    against the controller's reference (14), max |e_theta| after 4.96 s), asserting every value
    finite."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    from ..metrics import tracking_error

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
    c_vrs = [refs[ctrl][n] for n in ["x_r", "y_r", "phi_r", "e_v", "e_omega", "u1", "u2"]]
    p_vrs = [refs[plant][n] for n in ["x", "y", "phi"]]
    e_last5 = e_theta = 0.0
    for k in range(int(round(stop / h))):
        if not ex.step():
            raise RuntimeError(f"libcosim refused step {k}")
        v = np.asarray(obs.last_real_values(ctrl, c_vrs))
        q = np.asarray(obs.last_real_values(plant, p_vrs))
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(q))):
            raise RuntimeError(f"non-finite value at step {k}: {v}, {q}")
        e = tracking_error(*q, *v[:3])
        t = (k + 1) * h
        if t >= stop - 5.0 - 1e-9:
            e_last5 = max(e_last5, float(np.max(np.abs(e))))
        if t >= 4.96 - 1e-9:
            e_theta = max(e_theta, *map(abs, v[3:5]))
    return e_last5, e_theta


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
