"""What a sweep writes: runs.csv (one row per run, in run order), summary.md (counts,
percentiles, the worst runs) and plots (histograms for Monte Carlo, heat maps for a grid over
two parameters)."""
from __future__ import annotations

import csv
import math
import os

import numpy as np

from ..metrics import PAPER_E_BOUND, max_abs_u

FIXED = ["status", "message", "t_end"]
SETTLE = "settle_e_paper_bound"
TAIL = "max_e_last_5s"
AFTER = "max_e_after_3.124s"


U = "max_abs_u"
# What the plots show, per run.
SHOWN = [(SETTLE, "settling time into the paper's bound [s]"), (TAIL, "max |e_i| over the last 5 s"),
         (U, "max |u| [V]")]


def _flat(metrics: dict) -> dict:
    """Metrics as columns: a [min, max] pair becomes NAME_min and NAME_max, and max_abs_u is
    added after them."""
    if not metrics:
        return {}
    out = {}
    for k, v in metrics.items():
        if isinstance(v, list):
            base = k[: -len("_range")] if k.endswith("_range") else k
            out[f"{base}_min"], out[f"{base}_max"] = v
        else:
            out[k] = v
    out[U] = max_abs_u(metrics)
    return out


def row(spec, run, answer) -> dict:
    r = {"run": run.index, **run.values}
    r.update({k: answer.get(k) for k in FIXED})
    r.update(_flat(answer.get("metrics") or {}))
    return r


def columns(spec, rows) -> list:
    """run, the varied parameters, status, message, t_end, then the metrics in the engine's
    order (those of the first run that has them)."""
    head = ["run", *spec.varied, *FIXED]
    first = next((r for r in rows if r["status"] == "ok"), {})
    return head + [k for k in first if k not in head]


def cell(v) -> str:
    """A value as a CSV cell: empty for None, true/false, floats in full (repr)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv(spec, rows, path):
    cols = columns(spec, rows)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([cell(r.get(c)) for c in cols])


def values(rows, key):
    """The finite values of `key` over the runs that finished."""
    return np.array([r[key] for r in rows if r["status"] == "ok" and r.get(key) is not None
                     and math.isfinite(r[key])], dtype=float)


def bound_held(rows) -> tuple:
    """(runs where max |e_i| <= the paper's bound after 3.124 s, finished runs)."""
    ok = [r for r in rows if r["status"] == "ok"]
    return sum(1 for r in ok if r.get(AFTER) is not None and r[AFTER] <= PAPER_E_BOUND), len(ok)


def _pct_row(label, v, fmt):
    if v.size == 0:
        return f"| {label} | 0 | - | - | - | - | - |"
    p = np.percentile(v, [0, 5, 50, 95, 100])
    return f"| {label} | {v.size} | " + " | ".join(format(x, fmt) for x in p) + " |"


def _params(spec, r) -> str:
    """The run's values, floats to 4 significant digits (runs.csv has them in full)."""
    show = lambda v: format(v, ".4g") if isinstance(v, float) else cell(v)
    return ", ".join(f"{n} = {show(r[n])}" for n in spec.varied)


def summary(spec, rows, info) -> str:
    n = len(rows)
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    ok = [r for r in rows if r["status"] == "ok"]
    what = (f"a grid over {', '.join(f'`{k}` ({len(v)} values)' for k, v in spec.grid.items())}"
            if spec.kind == "grid" else
            f"{spec.runs_count} Monte-Carlo draws (seed {spec.seed}) of "
            + ", ".join(f"`{k}` ({d.kind} {', '.join(cell(a) for a in d.args)})" for k, d in spec.draws.items()))
    lines = [
        "# Sweep summary", "",
        f"`{os.path.basename(spec.path)}`: system `{spec.system.name}`, parameter set `{spec.parameter_set}`"
        + (f" with {', '.join(f'`{s}`' for s in spec.sets)}" if spec.sets else "")
        + f", {spec.stop:g} s at {spec.step * 1e3:g} ms ({spec.scheme}); {what}.", "",
        f"{n} runs on {info['workers']} worker(s) ({info['scheduler']}), batches of {info['batch']}: "
        f"{info['wall']:.1f} s of wall time, {n / info['wall']:.1f} runs/s.", "",
        "| status | runs |", "|---|---|",
        *[f"| {k} | {v} |" for k, v in sorted(counts.items())], "",
    ]
    settle = values(rows, SETTLE)
    never = sum(1 for r in ok if r.get(SETTLE) is None)
    held, _ = bound_held(rows)
    lines += [
        f"The paper's bound: max |e_i| <= {PAPER_E_BOUND} after 3.124 s holds in {held} of {len(ok)} finished runs"
        + (f" ({100 * held / len(ok):.1f} %)" if ok else "") + f"; {never} finished run(s) never stay within it.", "",
        "| over the finished runs | n | min | 5 % | median | 95 % | max |", "|---|---|---|---|---|---|---|",
        _pct_row("settling time into the paper's bound [s]", settle, ".3f"),
        _pct_row("max \\|e_i\\| over the last 5 s", values(rows, TAIL), ".3g"),
        _pct_row("max \\|e_i\\| after 3.124 s", values(rows, AFTER), ".3g"),
        _pct_row("largest voltage jump per step after 1 s [V]", values(rows, "max_u_jump_after_1s"), ".3g"),
        _pct_row("max \\|u\\| [V]", values(rows, U), ".3g"), "",
    ]
    worst = sorted(ok, key=lambda r: -(r[TAIL] if r.get(TAIL) is not None else math.inf))[:5]
    if worst:
        lines += ["The worst finished runs (max |e_i| over the last 5 s):", "",
                  "| run | parameters | max \\|e_i\\| last 5 s | settling time [s] |", "|---|---|---|---|"]
        for r in worst:
            s = "never" if r.get(SETTLE) is None else f"{r[SETTLE]:.3f}"
            lines.append(f"| {r['run']} | {_params(spec, r)} | {r[TAIL]:.3g} | {s} |")
        lines.append("")
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["Runs that did not finish (first 10):", "", "| run | parameters | status | t_end | message |",
                  "|---|---|---|---|---|"]
        for r in failed[:10]:
            msg = (r["message"] or "").replace("|", "\\|")
            lines.append(f"| {r['run']} | {_params(spec, r)} | {r['status']} | {cell(r['t_end'])} | {msg} |")
        lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"


def plots(spec, rows, out_dir) -> list:
    """Histograms (Monte Carlo) or heat maps (a grid over two parameters); the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    written = []
    if spec.kind == "monte_carlo":
        fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
        for ax, (key, label) in zip(axes, SHOWN):
            v = values(rows, key)
            if v.size:
                ax.hist(v, bins=min(40, max(5, v.size // 5)))
            ax.set(xlabel=label, ylabel="runs")
            ax.grid(alpha=0.3)
        axes[1].axvline(PAPER_E_BOUND, color="k", ls="--", lw=0.8, label="paper's bound")
        axes[1].legend(fontsize=8)
        fig.suptitle(f"{len(rows)} Monte-Carlo runs: {', '.join(spec.varied)}", fontsize=10)
        path = os.path.join(out_dir, "histograms.png")
    elif len(spec.grid) == 2:
        (xn, xs), (yn, ys) = list(spec.grid.items())
        fig, axes = plt.subplots(1, 3, figsize=(16, 4.4))
        for ax, (key, label) in zip(axes, SHOWN):
            z = np.full((len(ys), len(xs)), np.nan)
            for r in rows:
                if r["status"] == "ok" and r.get(key) is not None:
                    z[ys.index(r[yn]), xs.index(r[xn])] = r[key]
            # The tail error spans decades over a gain grid: a log scale keeps the good corner legible.
            norm = LogNorm() if key == TAIL and np.isfinite(z).any() and np.nanmin(z) > 0 else None
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis", norm=norm)
            ax.set_xticks(range(len(xs)), [format(x, "g") if isinstance(x, float) else cell(x) for x in xs],
                          rotation=90 if len(xs) > 8 else 0)
            ax.set_yticks(range(len(ys)), [format(y, "g") if isinstance(y, float) else cell(y) for y in ys])
            ax.set(xlabel=xn, ylabel=yn, title=label)
            for (i, j), val in np.ndenumerate(z if z.size <= 100 else np.empty((0, 0))):
                ax.text(j, i, "-" if np.isnan(val) else f"{val:.3g}", ha="center", va="center", fontsize=7, color="w")
            fig.colorbar(im, ax=ax)
        fig.suptitle("blank: the run did not finish, or never settled", fontsize=9)
        path = os.path.join(out_dir, "heatmap.png")
    else:
        return written
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    return written


def write(spec, rows, out_dir, info, with_plots=True):
    write_csv(spec, rows, os.path.join(out_dir, "runs.csv"))
    with open(os.path.join(out_dir, "summary.md"), "w") as f:
        f.write(summary(spec, rows, info))
    if with_plots:
        plots(spec, rows, out_dir)
