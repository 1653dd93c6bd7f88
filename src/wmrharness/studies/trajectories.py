"""The controller on the paths of systems/wmr_trajectory_loop.toml: each parameter set (a
velocity profile of the reference robot) run for 20 s at 1 ms through the fmpy master, measured,
drawn, and tabulated in results/trajectories/TRAJECTORIES.md."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .. import master, metrics  # noqa: E402
from ..output import Staged  # noqa: E402
from ..system import System, system_path  # noqa: E402
from .reproduce import table  # noqa: E402

SYSTEM = "wmr_trajectory_loop"


def _t(x):
    return "never" if x is None else f"{x:.3f} s"


def _g(x, fmt=".3g"):
    """A metric, or why there is none (a run too short for its window)."""
    return "not reached" if x is None else format(x, fmt)


def figure(res, name, description, path):
    """The reference path and the robot's, and the voltages over time."""
    fig, (ax, au) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [1, 1.4]})
    ax.plot(res["reference.x_r"], res["reference.y_r"], "-", lw=1.2, label="reference (13)")
    ax.plot(res["x"], res["y"], "--", lw=1, label="robot")
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title=name)
    ax.legend(fontsize=8)
    au.plot(res.t, res["controller.u1"], "-", lw=0.8, label="u1")
    au.plot(res.t, res["controller.u2"], "-", lw=0.8, label="u2")
    au.set(xlabel="t [s]", ylabel="voltage [V]", title=description[:70] + ("..." if len(description) > 70 else ""))
    au.grid(alpha=0.3)
    au.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_study(fmu_dir, out="results/trajectories", stop=20.0, step=1e-3, sets=None, with_figures=True):
    """Runs each parameter set of the trajectory loop (or those named in `sets`); writes
    TRAJECTORIES.md and one figure per path into `out` (in full or not at all). Returns
    {set: metrics}."""
    path = system_path(SYSTEM)
    system = System.load(path)
    names = list(sets or system.parameter_sets)
    measured = {}
    with Staged(out) as tmp:
        for name in names:
            res = master.run(fmu_dir, stop=stop, step=step, parameter_set=name, system=path, progress=True)
            measured[name] = metrics.compute(res)
            if with_figures:
                figure(res, name, system.parameter_sets[name]["description"], os.path.join(tmp, f"{name}.png"))
        with open(os.path.join(tmp, "TRAJECTORIES.md"), "w") as f:
            f.write(report(system, measured, stop, step, with_figures))
    return measured


def report(system, measured, stop, step, with_figures) -> str:
    bound = metrics.PAPER_E_BOUND
    header = ["path", "reference robot", "max |e_i| last 5 s", f"into the paper's bound {bound:g} from",
              "max |e_theta| after 4.96 s", "max |u| [V]", "largest u jump after 1 s [V]"]
    rows = []
    for name, m in measured.items():
        e = m["max_e_last_5s"]
        rows.append([f"`{name}`", system.parameter_sets[name]["description"],
                     f"{e:.4f}" + ("" if e <= bound else " (outside)"), _t(m["settle_e_paper_bound"]),
                     _g(m["max_e_theta_after_4.96s"]), f"{metrics.max_abs_u(m):.2f}",
                     _g(m["max_u_jump_after_1s"])])
    lines = [
        "# The controller on other paths",
        "",
        f"Written by `./scripts/demo` (`python -m wmrharness trajectories`): `systems/{SYSTEM}.toml`, "
        f"`wmr_reference.fmu` feeding the controller's reference inputs (`reference` = 2), the paper's gains, "
        f"{stop:g} s at a communication step of {step * 1e3:g} ms through the fmpy master. e_i are the robot's "
        "pose against the reference robot's at the same point (14); times are the first instant after which "
        "the bound holds to the end.",
        "",
        table(header, rows),
        "",
    ]
    if with_figures:
        lines += ["Figures: " + ", ".join(f"`{n}.png`" for n in measured) + " (the paths, and the voltages over time).", ""]
    return "\n".join(lines)
