"""What the scorecard writes: score.csv (one row per candidate and run, in a fixed order, the
same bits for the same candidates on any cluster), score.json (the candidates, the suite and
the rows; no timing), SCORECARD.md (the headline table, each scenario's numbers, the Monte
Carlo's summary, the wall time) and the figures score.png and monte_carlo.png."""
from __future__ import annotations

import csv
import json
import math
import os

import numpy as np

from ..sweep.report import cell

TAIL = "max_e_last_5s"
SETTLE = "settle_e_paper_bound"
# The Score's numbers (the engine's "measure": "score"), with their headings and formats.
METRICS = [(TAIL, "max \\|e_i\\| last 5 s [m]", ".3g"), (SETTLE, "into the bound [s]", ".2f"),
           ("rms_e", "RMS error [m]", ".3g"), ("rms_u", "RMS u [V]", ".3g"), ("peak_u", "peak \\|u\\| [V]", ".3g"),
           ("max_u_jump_after_1s", "largest jump after 1 s [V]", ".3g")]
COLUMNS = ["controller", "scenario", "draw", "status", "outcome", "t_end", *[k for k, _, _ in METRICS],
           "all_finite", "message"]


def row(candidate, run, answer, outcome) -> dict:
    m = answer.get("metrics") or {}
    r = {"controller": candidate.label, "scenario": run.scenario.name, "draw": run.draw,
         "status": answer["status"], "outcome": outcome, "t_end": answer.get("t_end")}
    r.update({k: m.get(k) for k, _, _ in METRICS})
    r["all_finite"] = m.get("all_finite")
    r["message"] = answer.get("message")
    return r


def write_csv(rows, path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([cell(r[c]) for c in COLUMNS])


def document(card) -> dict:
    """score.json: what was scored, on what, and every row."""
    s = card.suite
    return {
        "suite": os.path.basename(s.path), "system": s.system.name, "quick": card.quick, "e_bound": card.e_bound,
        "set": list(card.sets),
        "candidates": [{"label": c.label, "file": os.path.basename(c.path), "sha256": c.sha256,
                        "model_identifier": c.model_identifier, "items": list(c.items)} for c in card.candidates],
        "scenarios": [{"name": sc.name, "description": sc.description, "set": list(sc.items),
                       "controller_set": list(sc.controller_items), "step": sc.step or s.step}
                      for sc in s.scenarios + ([s.monte_carlo] if s.monte_carlo else [])],
        "monte_carlo": None if s.monte_carlo is None else {
            "scenario": s.monte_carlo.name, "runs": sum(1 for r in card.runs if r.draw is not None), "seed": s.mc_seed,
            "parameters": {n: {"dist": d.kind, "args": list(d.args)} for n, d in s.mc_draws.items()}},
        "rows": card.rows,
    }


def _of(card, label, scenario):
    return [r for r in card.rows if r["controller"] == label and r["scenario"] == scenario]


def _cell_md(r) -> str:
    """A run in the headline table: its tail error, marked unless it tracks."""
    if r["outcome"] == "refused":
        return "refused"
    if r["outcome"] == "diverged":
        return "diverged" if r["t_end"] is None else f"diverged at {r['t_end']:.3g} s"
    tail = "-" if r[TAIL] is None else format(r[TAIL], ".2e")
    return tail if r["outcome"] == "tracks" else f"{tail} (off)"


def _values(rows, key):
    return np.array([r[key] for r in rows if r["outcome"] in ("tracks", "off track") and r[key] is not None
                     and math.isfinite(r[key])], dtype=float)


def _best(card, scenario, key):
    """The label of the candidate with the least `key` among those that finished `scenario`'s
    single run, or None."""
    done = [(r[key], r["controller"]) for c in card.candidates for r in _of(card, c.label, scenario)
            if r["outcome"] in ("tracks", "off track") and r[key] is not None]
    return min(done)[1] if done else None


def markdown(card) -> str:
    s, info = card.suite, card.info
    names = [sc.name for sc in s.scenarios]
    mc = s.monte_carlo.name if s.monte_carlo else None
    n_mc = sum(1 for r in card.runs if r.draw is not None)
    stop = card.runs[0].stop
    lines = [
        "# Scorecard", "",
        f"Written by `python -m wmrharness score{' --quick' if card.quick else ''}`: suite "
        f"`{os.path.basename(s.path)}`, the bench loop `{s.system.name}` with each candidate as its controller, "
        f"{stop:g} s per run at {s.step * 1e3:g} ms unless the scenario says otherwise"
        + (f", with {', '.join(f'`{i}`' for i in card.sets)} in every run" if card.sets else "") + ". A run tracks when "
        f"max |e_i| over its last 5 s stays within the paper's bound, {card.e_bound} m (section V, the proposed "
        "controller); \"(off)\" marks a run outside it.", "",
        "| controller | " + " | ".join(names) + (f" | {mc} (tracks of {n_mc}) |" if mc else " |"),
        "|---" * (1 + len(names) + (1 if mc else 0)) + "|",
    ]
    for c in card.candidates:
        cells = [_cell_md(_of(card, c.label, n)[0]) for n in names]
        if mc:
            draws = _of(card, c.label, mc)
            cells.append(str(sum(1 for r in draws if r["outcome"] == "tracks")))
        lines.append(f"| {c.label} | " + " | ".join(cells) + " |")
    lines += ["", "Per scenario, the least tail error and the least RMS voltage among the runs that finished:", "",
              "| scenario | least max \\|e_i\\| last 5 s | least RMS u |", "|---|---|---|"]
    for n in names:
        lines.append(f"| {n} | {_best(card, n, TAIL) or '-'} | {_best(card, n, 'rms_u') or '-'} |")
    lines += ["", "## The candidates", "", "| label | file | SHA-256 | values |", "|---|---|---|---|"]
    for c in card.candidates:
        lines.append(f"| {c.label} | `{os.path.basename(c.path)}` | `{c.sha256[:16]}` | "
                     + (", ".join(f"`{i}`" for i in c.items) or "its defaults") + " |")
    lines += ["", "## The scenarios", ""]
    for sc in s.scenarios:
        lines += [f"### {sc.name}", "", sc.description + ".", "",
                  "| controller | outcome | " + " | ".join(h for _, h, _ in METRICS) + " | message |",
                  "|---" * (3 + len(METRICS)) + "|"]
        for c in card.candidates:
            r = _of(card, c.label, sc.name)[0]
            vals = ["-" if r[k] is None else format(r[k], f) for k, _, f in METRICS]
            msg = (r["message"] or "").replace("|", "\\|")
            lines.append(f"| {c.label} | {r['outcome']} | " + " | ".join(vals) + f" | {msg} |")
        lines.append("")
    if mc:
        lines += [f"### {mc}", "", s.monte_carlo.description + f" (seed {s.mc_seed}; {n_mc} draws here).", "",
                  "| controller | tracks | off track | diverged | refused | median max \\|e_i\\| last 5 s | "
                  "95 % | max | median into the bound [s] | max peak \\|u\\| [V] |", "|---" * 11 + "|"]
        for c in card.candidates:
            draws = _of(card, c.label, mc)
            counts = [sum(1 for r in draws if r["outcome"] == o) for o in ("tracks", "off track", "diverged", "refused")]
            tail, settle, peak = _values(draws, TAIL), _values(draws, SETTLE), _values(draws, "peak_u")
            pct = np.percentile(tail, [50, 95, 100]) if tail.size else [math.nan] * 3
            fmt = lambda v, f=".3g": "-" if not math.isfinite(v) else format(v, f)
            lines.append(f"| {c.label} | " + " | ".join(map(str, counts)) + " | "
                         + " | ".join(fmt(v) for v in pct) + " | "
                         + (fmt(float(np.median(settle)), ".2f") if settle.size else "-") + " | "
                         + (fmt(float(peak.max())) if peak.size else "-") + " |")
        lines.append("")
    lines += [f"{info['runs']} runs on {info['workers']} worker(s) ({info['scheduler']}), batches of {info['batch']}: "
              f"{info['wall']:.1f} s of wall time.", ""]
    return "\n".join(lines)


def figures(card, out_dir) -> list:
    """score.png (each scenario's tail error per candidate) and, with a Monte Carlo,
    monte_carlo.png (the distribution of the tail error over the draws); the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = card.suite
    names = [sc.name for sc in s.scenarios]
    n = len(card.candidates)
    width = 0.8 / n
    fig, ax = plt.subplots(figsize=(max(8, 0.9 * len(names) * max(1, n / 3)), 4.5))
    for k, c in enumerate(card.candidates):
        x, y = [], []
        for j, name in enumerate(names):
            r = _of(card, c.label, name)[0]
            if r["outcome"] in ("tracks", "off track") and r[TAIL] is not None and r[TAIL] > 0:
                x.append(j - 0.4 + (k + 0.5) * width)
                y.append(r[TAIL])
        ax.bar(x, y, width=width, label=c.label)
    ax.axhline(card.e_bound, color="k", ls="--", lw=0.8, label="paper's bound")
    ax.set_yscale("log")
    ax.set_xticks(range(len(names)), names, rotation=30, ha="right")
    ax.set(ylabel="max |e_i| over the last 5 s [m]", title="no bar: the run diverged or was refused")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=7, ncol=min(4, n + 1))
    fig.tight_layout()
    written = [os.path.join(out_dir, "score.png")]
    fig.savefig(written[0], dpi=110)
    plt.close(fig)
    if s.monte_carlo is not None:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        for c in card.candidates:
            v = np.sort(_values(_of(card, c.label, s.monte_carlo.name), TAIL))
            if v.size:
                ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=c.label)
        ax.axvline(card.e_bound, color="k", ls="--", lw=0.8, label="paper's bound")
        ax.set_xscale("log")
        ax.set(xlabel="max |e_i| over the last 5 s [m]", ylabel="fraction of the plants",
               title=f"{s.monte_carlo.name}: the runs that finished")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        written.append(os.path.join(out_dir, "monte_carlo.png"))
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    return written


def write(card, out_dir):
    write_csv(card.rows, os.path.join(out_dir, "score.csv"))
    with open(os.path.join(out_dir, "score.json"), "w") as f:
        json.dump(document(card), f, indent=1)
        f.write("\n")
    with open(os.path.join(out_dir, "SCORECARD.md"), "w") as f:
        f.write(markdown(card))
    figures(card, out_dir)
