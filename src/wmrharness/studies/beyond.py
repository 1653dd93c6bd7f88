"""Beyond the paper: each of four shortcomings of the paper's design against the option that
fixes it, measured in the same run (`python -m wmrharness beyond`, `./scripts/demo`). Writes
BEYOND.md, beyond.csv, three figures, and Monte-Carlo sweeps of each pair over the plant's mass,
inertia and friction (`monte-carlo/<problem>-<law>/`, the sweep's own outputs; not for the
path problem, whose paths are the trajectories study's).

A problem is a loop (system, parameter set of it, step, fixed settings), the paper's controller
and the option: a parameter set of systems/wmr_closed_loop.toml (or of the problem's own
system) whose controller values are applied on that loop. Targets are checked on the worst run (over the sensor seeds where the
loop has a noisy sensor)."""
from __future__ import annotations

import csv
import operator
import os
import tomllib
from dataclasses import dataclass, field

import numpy as np

from .. import master, metrics, paths
from ..output import Staged
from ..system import System, system_path

HIL = "wmr_hil_loop"
TRAJECTORY = "wmr_trajectory_loop"


def monte_carlo_spec() -> str:
    """examples/sweep-monte-carlo.toml of the project (beside its systems/, or the release's)."""
    return os.path.join(paths.examples_dir(), "sweep-monte-carlo.toml")
NOISE = ["sensor.sigma_xy=1e-3", "sensor.sigma_phi=1e-3"]


@dataclass(frozen=True)
class Target:
    metric: str  # a key of metrics.compute and of LABELS
    cmp: str  # "<", "<=", "abs<": |value| < bound
    bound: float

    def met(self, v) -> bool:
        if v is None:
            return False
        if self.cmp == "abs<":
            return abs(v) < self.bound
        return {"<": operator.lt, "<=": operator.le}[self.cmp](v, self.bound)

    @property
    def label(self) -> str:
        return LABELS[self.metric]

    def text(self) -> str:
        return f"{'|x|' if self.cmp == 'abs<' else 'x'} {self.cmp.removeprefix('abs')} {self.bound:g}"


@dataclass(frozen=True)
class Problem:
    key: str
    title: str
    option: str  # parameter set of `option_system`
    step: float
    targets: tuple
    shown: tuple = ()  # further metrics reported without a target
    system: str | None = None  # None: the closed loop
    parameter_set: str = "proposed"  # of `system`, for the paper's controller and the option
    sets: tuple = ()
    seeds: tuple = (None,)  # sensor seeds (None: no sensor)
    option_system: str | None = None  # the system whose set `option` is (None: the closed loop)
    monte_carlo: bool = True  # also a Monte-Carlo sweep over the plant


JUMP = "max_u_jump_after_1s"
TAIL = "max_e_last_5s"
SETTLE = "settle_e_paper_bound"
LABELS = {
    "bias_v_hat_minus_v_last_5s": "mean(v_hat - v), last 5 s [m/s]",
    "bias_omega_hat_minus_omega_last_5s": "mean(omega_hat - omega), last 5 s [rad/s]",
    "max_e_theta_after_4.96s": "max \\|e_theta\\| after 4.96 s",
    SETTLE: "\\|e_i\\| within the paper's 2.402e-2 from [s]",
    JUMP: "largest voltage jump per step after 1 s [V]",
    TAIL: "max \\|e_i\\| over the last 5 s",
}
LONG_STEP_TARGETS = (Target(JUMP, "<", 0.01), Target(TAIL, "<=", 0.03))
PROBLEMS = (
    Problem("bias", "Observer bias: the adaptation law (19) is driven by v_hat, not by an error", "output_error", 1e-3,
            (Target("bias_v_hat_minus_v_last_5s", "abs<", 1e-3),
             Target("bias_omega_hat_minus_omega_last_5s", "abs<", 5e-3),
             Target("max_e_theta_after_4.96s", "<=", metrics.PAPER_E_THETA_BOUND),
             Target(SETTLE, "<=", 3.2)),
            shown=(TAIL, JUMP)),
    Problem("long_step_5ms", "Long steps, 5 ms: the power term |s_i|^rho chatters", "long_step", 5e-3,
            LONG_STEP_TARGETS),
    Problem("long_step_10ms", "Long steps, 10 ms", "long_step", 1e-2, LONG_STEP_TARGETS),
    Problem("noise", "Pose noise 1 mm / 1 mrad at 1 ms (bench loop, sensor seeds 1 to 3)", "pose_noise", 1e-3,
            (Target(JUMP, "<=", 0.5), Target(TAIL, "<=", 0.03)),
            shown=(SETTLE,), system=HIL, parameter_set="bench_ideal", sets=tuple(NOISE), seeds=(1, 2, 3)),
    Problem("path", "Any path: on a snake the sign terms chatter where s_i hovers at 0 and the bias of (19) leaves the "
            "bound (trajectory loop)", "calm", 1e-3, (Target(JUMP, "<=", 0.05), Target(TAIL, "<=", metrics.PAPER_E_BOUND)),
            shown=(SETTLE,), system=TRAJECTORY, parameter_set="snake", option_system=TRAJECTORY, monte_carlo=False),
)
LAWS = ("paper", "option")


@dataclass
class Measured:
    problem: Problem
    runs: dict = field(default_factory=dict)  # (law, seed) -> metrics
    results: dict = field(default_factory=dict)  # law -> the Result of the first seed (figures)

    def worst(self, law, metric):
        """The worst value over the seeds: the largest magnitude (None if a run lacks it)."""
        vals = [m.get(metric) for (lw, _), m in self.runs.items() if lw == law]
        if any(v is None for v in vals):
            return None
        return max(vals, key=abs)


def _option_items(problem: Problem) -> list:
    """The option's parameter set as --set items."""
    system = System.load(system_path(problem.option_system)) if problem.option_system else System.load()
    return system.items(problem.option)


def _law_items(problem: Problem, law: str) -> list:
    return list(problem.sets) + (_option_items(problem) if law == "option" else [])


def measure(problem: Problem, fmu_dir, stop=20.0) -> Measured:
    system = System.load(system_path(problem.system)) if problem.system else System.load()
    out = Measured(problem)
    for law in LAWS:
        for seed in problem.seeds:
            seed_items = [] if seed is None else [f"sensor.seed={seed}"]
            res = master.run(fmu_dir, stop=stop, step=problem.step, parameter_set=problem.parameter_set,
                             sets=_law_items(problem, law) + seed_items, system=system)
            out.runs[(law, seed)] = metrics.compute(res)
            out.results.setdefault(law, res)
    return out


def _fmt(v) -> str:
    return "-" if v is None else format(v, ".4g")


def table(m: Measured) -> list:
    p = m.problem
    lines = [f"| | paper's controller | `{p.option}` | target | met |", "|---|---|---|---|---|"]
    for t in p.targets:
        a, b = m.worst("paper", t.metric), m.worst("option", t.metric)
        lines.append(f"| {t.label} | {_fmt(a)} | {_fmt(b)} | {t.text().replace('|', chr(92) + '|')} "
                     f"| {'yes' if t.met(b) else '**no**'} |")
    for key in p.shown:
        lines.append(f"| {LABELS[key]} | {_fmt(m.worst('paper', key))} | {_fmt(m.worst('option', key))} | | |")
    return lines


def verdict(m: Measured) -> str:
    missed = [t.label for t in m.problem.targets if not t.met(m.worst("option", t.metric))]
    return "every target met" if not missed else "not met: " + "; ".join(missed)


def _trailing_mean(t, x, n):
    """(t, mean of x over the last n samples), from the n-th sample on."""
    c = np.cumsum(np.concatenate([[0.0], x]))
    return t[n - 1:], (c[n:] - c[:-n]) / n


def figures(measured: dict, out_dir) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    bias = measured["bias"]
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for law in LAWS:
        res = bias.results[law]
        n = max(1, int(round(0.5 / bias.problem.step)))
        label = "paper, eq. (19)" if law == "paper" else bias.problem.option
        axes[0].plot(*_trailing_mean(res.t, res["controller.v_hat"] - res["v"], n), label=label)
        axes[1].plot(*_trailing_mean(res.t, res["controller.omega_hat"] - res["omega"], n), label=label)
    axes[0].set_ylabel("v_hat - v [m/s]\n(mean over the last 0.5 s)")
    axes[1].set_ylabel("omega_hat - omega [rad/s]\n(mean over the last 0.5 s)")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.axhline(0.0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    names.append(_save(fig, out_dir, "beyond_bias.png"))
    for key, name, window in (("long_step_10ms", "beyond_voltages_10ms.png", (10.0, 11.0)),
                              ("noise", "beyond_voltages_noise.png", (10.0, 10.5))):
        m = measured[key]
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
        for ax, law in zip(axes, LAWS):
            res = m.results[law]
            sel = (res.t >= window[0]) & (res.t <= window[1])
            for u in ("u1", "u2"):
                ax.step(res.t[sel], res[f"controller.{u}"][sel], where="post", lw=0.8, label=u)
            ax.set_title("paper's controller" if law == "paper" else m.problem.option, fontsize=9)
            ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("voltage [V]")
        axes[0].legend(fontsize=8)
        seed = "" if m.problem.seeds == (None,) else f", sensor seed {m.problem.seeds[0]}"
        fig.suptitle(f"{m.problem.title}: t = {window[0]:g} to {window[1]:g} s{seed}", fontsize=9)
        names.append(_save(fig, out_dir, name))
    return names


def _save(fig, out_dir, name):
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return name


def monte_carlo_specs(runs=None, stop=None) -> list:
    """(problem key, law, spec) for the Monte-Carlo sweep of each problem's loop: the draws of
    examples/sweep-monte-carlo.toml (plant mass, inertia, friction), the loop's step and settings,
    and on the bench loop the sensor's seed drawn too."""
    from ..sweep import spec as specs

    spec_path = monte_carlo_spec()
    with open(spec_path, "rb") as f:
        base = tomllib.load(f)
    out = []
    for p in PROBLEMS:
        if p.key == "long_step_5ms" or not p.monte_carlo:
            continue  # 10 ms is the harder of the two long steps
        for law in LAWS:
            data = {"sweep": dict(base["sweep"]), "monte_carlo": {**base["monte_carlo"]}}
            data["monte_carlo"]["parameters"] = dict(base["monte_carlo"]["parameters"])
            sw = data["sweep"]
            sw.update(system=p.system or sw["system"], parameter_set=p.parameter_set, step=p.step,
                      set=_law_items(p, law))
            if stop is not None:
                sw["stop"] = stop
            if runs is not None:
                data["monte_carlo"]["runs"] = runs
            if p.seeds != (None,):
                data["monte_carlo"]["parameters"]["sensor.seed"] = {"dist": "integers", "low": 1, "high": 1_000_000}
            out.append((p.key, law, specs.parse(data, spec_path)))
    return out


def monte_carlo(fmu_dir, out_dir, runs=None, stop=None, workers=None) -> dict:
    """Runs every spec of monte_carlo_specs on one local cluster: (key, law) -> Outcome."""
    from .. import sweep

    done = {}
    with sweep.connect(workers=workers) as (client, n):
        for key, law, spec in monte_carlo_specs(runs, stop):
            folder = os.path.join(out_dir, "monte-carlo", f"{key}-{law}")
            done[(key, law)] = sweep.run(client, n, spec, folder, fmu_dir, progress=False)
    return done


def monte_carlo_table(done: dict) -> list:
    from ..sweep import report

    lines = ["| problem | controller | runs finished | paper's bound after 3.124 s holds | time into the bound [s]: "
             "median / 95 % (never) | max \\|e_i\\| last 5 s: median / 95 % / max "
             "| largest voltage jump [V]: median / max | max \\|u\\| [V] |", "|---|---|---|---|---|---|---|---|"]
    for (key, law), o in done.items():
        held, ok = report.bound_held(o.rows)
        settle, tail, jump, u = (report.values(o.rows, k) for k in (SETTLE, TAIL, JUMP, report.U))
        never = sum(1 for r in o.rows if r["status"] == "ok" and r.get(SETTLE) is None)
        pct = lambda v, qs: " / ".join(format(x, ".3g") for x in np.percentile(v, qs)) if v.size else "-"
        name = "paper's" if law == "paper" else f"`{next(p.option for p in PROBLEMS if p.key == key)}`"
        lines.append(f"| {key} | {name} | {ok} of {len(o.rows)} | {held} ({100 * held / max(ok, 1):.1f} %) "
                     f"| {pct(settle, [50, 95])} ({never}) | {pct(tail, [50, 95, 100])} | {pct(jump, [50, 100])} "
                     f"| {pct(u, [100])} |")
    return lines


def _paragraph(m: Measured) -> str:
    w = lambda law, k: _fmt(m.worst(law, k))
    key = m.problem.key
    if key == "bias":
        text = (f"Eq. (19) adapts on v_hat itself, which stays near v_r whether the estimate is right or not, so the "
                f"fuzzy parameters settle where the leakage balances that drive and the observer keeps a bias: "
                f"{w('paper', 'bias_v_hat_minus_v_last_5s')} m/s and {w('paper', 'bias_omega_hat_minus_omega_last_5s')} "
                f"rad/s over the last 5 s. Driven by the output error (x_tilde, phi_tilde) it is "
                f"{w('option', 'bias_v_hat_minus_v_last_5s')} m/s and {w('option', 'bias_omega_hat_minus_omega_last_5s')} "
                f"rad/s; max |e_theta| after 4.96 s goes from {w('paper', 'max_e_theta_after_4.96s')} to "
                f"{w('option', 'max_e_theta_after_4.96s')} (the paper claims 5.909e-4) and the tracking error over "
                f"the last 5 s from {w('paper', TAIL)} to {w('option', TAIL)}. The cost is in the voltages: a g_hat "
                f"that learns faster makes the sign term of (32) switch, and the largest jump per step grows from "
                f"{w('paper', JUMP)} V to {w('option', JUMP)} V.")
    elif key.startswith("long_step"):
        text = (f"At {m.problem.step * 1e3:g} ms the paper's reaching term k_i2 |s_i|^rho sign(s_i), whose slope is "
                f"unbounded at s = 0, makes the sampled loop jump by {w('paper', JUMP)} V per step; its chord inside "
                f"|s_i| < s0 jumps by {w('option', JUMP)} V, with max |e_i| over the last 5 s {w('paper', TAIL)} "
                f"(paper) and {w('option', TAIL)} (`{m.problem.option}`).")
    elif key == "path":
        text = (f"Off the circle s_i come back to 0 and hover there, and the sign term of (32) switches at every "
                f"step: the paper's controller jumps by {w('paper', JUMP)} V per step on the snake, and the bias of "
                f"(19) leaves max |e_i| over the last 5 s at {w('paper', TAIL)}. The boundary layer of Remark 4, the "
                f"chord of the power term, the output-error law and a 50 ms filter (57) give {w('option', JUMP)} V "
                f"and {w('option', TAIL)} (`{m.problem.option}`; every path in `results/trajectories/`).")
    else:
        text = (f"The voltages are a direct function of the measured pose through large gains (l2 = 50 in v_hat, "
                f"1 / alpha_i = 100 in the filter derivative), so 1 mm of noise makes the paper's controller jump by "
                f"up to {w('paper', JUMP)} V per millisecond (worst of the seeds). The prefilter passes a "
                f"measurement's change on with a gain of about 2 omega h, and s0 bounds the slope of the power term "
                f"near s = 0: the jumps are {w('option', JUMP)} V, with max |e_i| over the last 5 s "
                f"{w('paper', TAIL)} (paper) and {w('option', TAIL)} (`{m.problem.option}`).")
    return text + f" **{verdict(m)[0].upper() + verdict(m)[1:]}.**"


def report(measured: dict, done: dict, stop: float) -> str:
    lines = [
        "# Beyond the paper: four shortcomings and the options that fix them", "",
        f"Written by `python -m wmrharness beyond` (`./scripts/demo`): each pair run in the same study, {stop:g} s, "
        "through the real FMUs with the fmpy master. The options are parameter sets of `systems/wmr_closed_loop.toml` "
        "(also in `wmr_closed_loop.ssp` and `--config`) or, for the path, of `systems/wmr_trajectory_loop.toml`; the "
        "paper's controller stays the default. Targets are checked "
        "on the option's worst run; the derivations are in `docs/paper-notes.md`.", "",
    ]
    for key, m in measured.items():
        p = m.problem
        if p.system == HIL:
            where = "The bench loop `systems/wmr_hil_loop.toml` with " + ", ".join(f"`{s}`" for s in p.sets)
        elif p.system:
            where = f"`systems/{p.system}.toml`, parameter set `{p.parameter_set}`"
        else:
            where = "The closed loop of section V"
        lines += [f"## {p.title}", "", f"{where}, {p.step * 1e3:g} ms; option `{p.option}`: "
                  + ", ".join(f"`{i}`" for i in _option_items(p)) + ".", "", *table(m), "", _paragraph(m), ""]
    lines += ["Figures: `beyond_bias.png` (the observer's bias over time), `beyond_voltages_10ms.png` (the voltages "
              "at 10 ms), `beyond_voltages_noise.png` (the voltages under 1 mm / 1 mrad of noise).", ""]
    if done:
        first = next(iter(done.values()))
        lines += ["## Monte Carlo over the plant", "",
                  f"The draws of `examples/sweep-monte-carlo.toml` ({len(first.rows)} plants: mass and inertia normal "
                  "+-10 %, viscous and Coulomb friction uniform), the same plants for both controllers of a problem, each "
                  "problem's loop and step (on the bench loop the sensor seed is drawn too). Each sweep's `summary.md` "
                  "and `runs.csv` are in `monte-carlo/<problem>-<controller>/`.", "", *monte_carlo_table(done), ""]
    lines += ["## On the bench", "",
              "`results/robustness/ROBUSTNESS.md` (`python -m wmrharness robustness`) runs every parameter set of the "
              "closed loop, the options included, beside the paper's three against noise, delay, resolution and "
              "voltage limits.", ""]
    return "\n".join(lines)


def write_csv(measured: dict, path):
    keys = sorted({k for m in measured.values() for run in m.runs.values() for k in run if not k.endswith("_range")})
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["problem", "controller", "seed", *keys])
        for key, m in measured.items():
            for (law, seed), run in m.runs.items():
                w.writerow([key, "paper" if law == "paper" else m.problem.option, "" if seed is None else seed,
                            *(run.get(k) for k in keys)])


def run_study(fmu_dir, out, stop=20.0, mc_runs=None, mc_stop=None, workers=None, with_plots=True) -> dict:
    """Measures every problem, runs the Monte-Carlo sweeps (mc_runs = 0: none) and writes `out`
    in full or not at all. Returns problem key -> Measured."""
    measured = {p.key: measure(p, fmu_dir, stop) for p in PROBLEMS}
    with Staged(out) as tmp:
        done = monte_carlo(fmu_dir, tmp, mc_runs, mc_stop, workers) if mc_runs != 0 else {}
        write_csv(measured, os.path.join(tmp, "beyond.csv"))
        if with_plots:
            figures(measured, tmp)
        with open(os.path.join(tmp, "BEYOND.md"), "w") as f:
            f.write(report(measured, done, stop))
    return measured
