"""The controller on the paths of systems/wmr_trajectory_loop.toml: each parameter set (a
velocity profile of the reference robot) run for 20 s at 1 ms through the fmpy master with the
paper's controller and with the values of each option (the sets `calm` and `recommended`)
applied on top, measured, drawn, and tabulated in results/trajectories/TRAJECTORIES.md against
the target of the calm option."""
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
CALM = "calm"  # the parameter set of the option, applied on every path by its items
# The sets of the trajectory loop that are controller options on the circle, not paths; each is
# applied on every path by its items.
OPTIONS = (CALM, "recommended")
LABELS = {"paper": "the paper's", CALM: "calm option", "recommended": "recommended"}
# What the calm option is for, on every path at 1 ms (docs/paper-notes.md).
TARGET_JUMP = 0.05  # V per step after 1 s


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
    """Runs each path (parameter set) of the trajectory loop but the OPTIONS (or those named in
    `sets`) with the paper's controller and with each option; writes TRAJECTORIES.md and one
    figure per path and controller into `out` (in full or not at all). Returns
    {(set, "paper" or an option): metrics}."""
    path = system_path(SYSTEM)
    system = System.load(path)
    names = list(sets or (n for n in system.parameter_sets if n not in OPTIONS))
    laws = [("paper", [])] + [(o, system.items(o)) for o in OPTIONS]
    measured = {}
    with Staged(out) as tmp:
        for name in names:
            for law, items in laws:
                res = master.run(fmu_dir, stop=stop, step=step, parameter_set=name, system=path, sets=items,
                                 progress=True)
                measured[name, law] = metrics.compute(res)
                if with_figures:
                    title = system.parameter_sets[name]["description"]
                    figure(res, f"{name} ({law})", title, os.path.join(tmp, f"{name}-{law}.png"))
        with open(os.path.join(tmp, "TRAJECTORIES.md"), "w") as f:
            f.write(report(system, measured, stop, step, with_figures))
    return measured


def meets_target(m) -> bool:
    """The calm option's target: max |e_i| over the last 5 s within the paper's bound and no
    voltage jump over TARGET_JUMP per step after 1 s."""
    return m["max_e_last_5s"] <= metrics.PAPER_E_BOUND and m["max_u_jump_after_1s"] <= TARGET_JUMP


def report(system, measured, stop, step, with_figures) -> str:
    bound = metrics.PAPER_E_BOUND
    header = ["path", "controller", "max |e_i| last 5 s", f"into the paper's bound {bound:g} from",
              "max |e_theta| after 4.96 s", "max |u| [V]", "largest u jump after 1 s [V]", "target met"]
    rows = []
    for (name, law), m in measured.items():
        e = m["max_e_last_5s"]
        rows.append([f"`{name}`", LABELS[law],
                     f"{e:.4f}" + ("" if e <= bound else " (outside)"), _t(m["settle_e_paper_bound"]),
                     _g(m["max_e_theta_after_4.96s"]), f"{metrics.max_abs_u(m):.2f}",
                     _g(m["max_u_jump_after_1s"]), "yes" if meets_target(m) else "no"])
    paths = list(dict.fromkeys(name for name, _ in measured))
    described = [f"- `{n}`: {system.parameter_sets[n]['description']}" for n in paths]
    lines = [
        "# The controller on other paths",
        "",
        f"Written by `./scripts/demo` (`python -m wmrharness trajectories`): `systems/{SYSTEM}.toml`, "
        f"`wmr_reference.fmu` feeding the controller's reference inputs (`reference` = 2), the paper's gains, "
        f"{stop:g} s at a communication step of {step * 1e3:g} ms through the fmpy master. e_i are the robot's "
        "pose against the reference robot's at the same point (14); times are the first instant after which "
        "the bound holds to the end. The calm option is the parameter set `calm` "
        f"({system.parameter_sets[CALM]['description']}); its target: max |e_i| over the last 5 s within {bound:g} "
        f"and no voltage jump over {TARGET_JUMP:g} V per step after 1 s. `recommended` is the parameter set of that name "
        "(docs/results.md, 'Which setting to use'), judged by the same target.",
        "",
        table(header, rows),
        "",
        "The paths:",
        "",
        *described,
        "",
    ]
    if with_figures:
        lines += ["Figures: `<path>-paper.png`, `<path>-calm.png` and `<path>-recommended.png` (the paths, and the "
                  "voltages over time).", ""]
    return "\n".join(lines)
