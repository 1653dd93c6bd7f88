"""The robustness study of the bench loop (systems/wmr_hil_loop.toml): for each configuration of
section V, the tail tracking error, the largest voltage jump per step and the largest voltage,
against pose noise, delay, resolution and voltage limits; and the same for paths of the
trajectory loop (`PATHS`, with the paper's controller and with its `calm` option) on the bench
loop on any path (systems/wmr_trajectory_hil_loop.toml). Writes ROBUSTNESS.md, robustness.csv
and one plot per condition."""
from __future__ import annotations

import csv
import os

from .. import master, metrics
from ..output import Staged
from ..system import System, system_path


# (condition, level label, overrides). Noise is x/y in m with the matching phi in rad.
CONDITIONS = [
    ("noise", [(f"{mm:g} mm / {mm:g} mrad", {"sensor.sigma_xy": mm * 1e-3, "sensor.sigma_phi": mm * 1e-3}) for mm in (0, 0.1, 1, 5)]),
    ("delay", [(f"{ms:g} ms", {"sensor.delay": ms * 1e-3}) for ms in (0, 1, 2, 5)]),
    ("resolution", [(f"{mm:g} mm / {mm:g} mrad", {"sensor.quantum_xy": mm * 1e-3, "sensor.quantum_phi": mm * 1e-3}) for mm in (0, 1, 5)]),
    ("saturation", [("none", {})] + [(f"{v:g} V", {"plant.saturate": "true", "plant.u_max": v}) for v in (12, 5, 2)]),
]


# Paths of the trajectory loop run on the bench loop on any path, as (label, the path's set,
# whether the calm option's items are applied too).
PATHS = [("snake", "snake", False), ("snake + calm", "snake", True)]


def _items(overrides):
    return [f"{k}={v}" for k, v in overrides.items()]


def _loops(paths):
    """(configuration label, bench system, its items): every configuration of section V on the
    bench loop, then each path of `paths` on the bench loop on any path."""
    closed = System.load()
    hil = System.load(system_path("wmr_hil_loop"))
    for config in closed.parameter_sets:
        # The configuration's controller settings, applied on the bench loop.
        yield config, hil, closed.items(config)
    trajectory = System.load(system_path("wmr_trajectory_loop"))
    bench = System.load(system_path("wmr_trajectory_hil_loop"))
    for label, path, calm in paths:
        yield label, bench, trajectory.items(path) + (trajectory.items("calm") if calm else [])


def study(fmu_dir, stop=20.0, step=1e-3, conditions=CONDITIONS, paths=PATHS):
    """Rows: configuration, condition, level, and the three numbers (None when a run fails)."""
    rows = []
    for config, system, config_items in _loops(paths):
        for condition, levels in conditions:
            for label, overrides in levels:
                try:
                    res = master.run(fmu_dir, stop=stop, step=step, parameter_set="bench_ideal",
                                     sets=config_items + _items(overrides), system=system)
                    m = metrics.compute(res)
                    u = metrics.max_abs_u(m)
                    row = (config, condition, label, m["max_e_last_5s"], m["max_u_jump_after_1s"], u, "ok" if m["all_finite"] else "non-finite")
                except master.MasterError as e:
                    row = (config, condition, label, None, None, None, f"failed: {e}")
                rows.append(row)
    return rows


def _fmt(x, spec):
    return "-" if x is None else format(x, spec)


def report(rows, stop, step):
    lines = [
        "# Robustness of the controller on a bench",
        "",
        f"Written by `python -m wmrharness robustness` (`./scripts/demo`): the loop of `systems/wmr_hil_loop.toml` "
        "(the paths: `systems/wmr_trajectory_hil_loop.toml` with the trajectory loop's sets), "
        f"{stop:g} s at {step * 1e3:g} ms, one condition changed at a time from the ideal bench. Max |e_i| over the last 5 s "
        "(the paper's bound is 2.402e-2), the largest change of a voltage between two steps after 1 s, and the largest "
        "|u| the controller asks for (the plant clips it when saturated).",
        "",
        "| configuration | condition | level | max \\|e_i\\| last 5 s | largest voltage jump per step [V] | max \\|u\\| [V] | status |",
        "|---|---|---|---|---|---|---|",
    ]
    for config, condition, label, e, jump, u, status in rows:
        lines.append(f"| {config} | {condition} | {label} | {_fmt(e, '.4f')} | {_fmt(jump, '.3g')} | {_fmt(u, '.2f')} | {status} |")
    return "\n".join(lines) + "\n"


def plots(rows, out_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for condition, levels in CONDITIONS:
        labels = [label for label, _ in levels]
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for config in dict.fromkeys(r[0] for r in rows):
            sel = {r[2]: r for r in rows if r[0] == config and r[1] == condition}
            if not sel:
                continue
            ys = [sel.get(lb, (None,) * 7) for lb in labels]
            axes[0].plot(labels, [y[3] if y[3] is not None else float("nan") for y in ys], "o-", label=config)
            axes[1].plot(labels, [y[4] if y[4] is not None else float("nan") for y in ys], "o-", label=config)
        axes[0].axhline(2.402e-2, color="k", lw=0.8, ls="--", label="paper's bound")
        axes[0].set_ylabel("max |e_i|, last 5 s")
        axes[1].set_ylabel("largest voltage jump per step [V]")
        axes[1].set_yscale("log")
        for ax in axes:
            ax.set_xlabel(condition)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, f"robustness_{condition}.png"), dpi=110)
        plt.close(fig)


def run_study(fmu_dir, out, stop=20.0, step=1e-3, conditions=CONDITIONS, with_plots=True, paths=PATHS):
    rows = study(fmu_dir, stop, step, conditions, paths)
    with Staged(out) as tmp:
        with open(os.path.join(tmp, "robustness.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["configuration", "condition", "level", "max_e_last_5s", "max_u_jump_after_1s", "max_abs_u", "status"])
            w.writerows(rows)
        with open(os.path.join(tmp, "ROBUSTNESS.md"), "w") as f:
            f.write(report(rows, stop, step))
        if with_plots:
            plots(rows, tmp)
    return rows
