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


# The OSP system structure of a system, as pack-ssp writes it.
OSP_DIRS = {"wmr_closed_loop": "osp", "wmr_trajectory_loop": "osp_trajectory"}

# libcosim's codes of a variable's type and causality (cosim_variable_type, cosim_variable_causality).
_REAL, _INTEGER, _BOOLEAN = 0, 1, 3
_OUTPUT = 2


def libcosim_run(fmu_dir: str, system: str = "wmr_closed_loop", source: str = "ssp", parameter_set: str | None = None,
                 values: dict | None = None, h: float = 1e-3, stop: float = 20.0, scenario: str | None = None):
    """Runs `system` in libcosim from `<fmu_dir>/<system>.ssp` (source "ssp") or its OSP system
    structure (source "osp": `<fmu_dir>/osp/` of the closed loop, `osp_trajectory/` of the
    trajectory loop, at its base step, with its first parameter set), with the values of its parameter set
    `parameter_set` (as `wmr-cosim --describe` gives them) and then `values`
    ({"component.NAME": value}) as initial values; returns a master.Result of every Real output
    of every component at the communication points after the start, named as the masters name
    them (the system's signal prefixes), asserting every value finite. With `scenario` (a
    scenario file's path), libcosim's scenario manager plays it from the start."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    from ..master import Result
    from ..system import System, system_path

    described = System.load(system_path(system))
    log_output_level(CosimLogLevel.WARNING)
    if source == "ssp":
        # The step size must be given: without it libcosimpy 0.0.6 fails on an SSD without OSP
        # annotations.
        ex = CosimExecution.from_ssp_file(os.path.join(fmu_dir, f"{system}.ssp"), step_size=int(round(h * 1e9)))
    else:
        ex = CosimExecution.from_osp_config_file(os.path.join(fmu_dir, OSP_DIRS[system]))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    variables = {i: {v.name.decode(): v for v in ex.slave_variables(i)} for i in index.values()}
    given = dict(described.parameter_sets[parameter_set]["values"]) if parameter_set else {}
    given.update(values or {})
    for key, value in given.items():
        comp, name = key.split(".", 1)
        i = index[comp]
        v = variables[i][name]
        set_initial = {_REAL: ex.real_initial_value, _INTEGER: ex.integer_initial_value,
                       _BOOLEAN: ex.boolean_initial_value}[v.type]
        assert set_initial(i, v.reference, value), key
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    if scenario is not None:
        from libcosimpy.CosimManipulator import CosimManipulator

        manager = CosimManipulator.create_scenario_manager()
        assert ex.add_manipulator(manager)
        assert ex.load_scenario(manager, os.path.abspath(scenario)), scenario
    recorded = []  # (slave, value references, signal names)
    for c in described.components:
        i = index[c.name]
        outs = [v for v in variables[i].values() if v.causality == _OUTPUT and v.type == _REAL]
        recorded.append((i, [v.reference for v in outs], [c.signal_prefix + v.name.decode() for v in outs]))
    n = int(round(stop / h))
    names = [name for _, _, ns in recorded for name in ns]
    rows = np.empty((n, len(names)))
    for k in range(n):
        if not ex.step():
            raise RuntimeError(f"libcosim refused step {k}")
        rows[k] = [x for i, vrs, _ in recorded for x in obs.last_real_values(i, vrs)]
        if not np.all(np.isfinite(rows[k])):
            raise RuntimeError(f"non-finite value at step {k}: {rows[k]}")
    return Result(t=h * np.arange(1, n + 1), signals={name: rows[:, j] for j, name in enumerate(names)})


def libcosim(fmu_dir: str, source: str = "ssp", output_timing: int | None = None, h: float = 1e-3, stop: float = 20.0):
    """The closed loop of section V in libcosim ([`libcosim_run`]), with the controller's
    `output_timing` as shipped or set to the value given: (max |e_i| over the last 5 s,
    max |e_theta| after 4.96 s)."""
    from .. import metrics

    values = {} if output_timing is None else {"controller.output_timing": output_timing}
    m = metrics.compute(libcosim_run(fmu_dir, source=source, values=values, h=h, stop=stop))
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
