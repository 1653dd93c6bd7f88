"""The simulation study of section V: three configurations, their figures, CSVs and metrics,
and results/REPRODUCTION.md with the paper's numbers beside the measured ones."""
from __future__ import annotations

import os
from string import Template

from .. import cosim, master, plots
from ..output import Staged, write_run

TEMPLATE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "templates", "REPRODUCTION.md")

# The configurations of section V, as the paper names them.
LABEL = {
    "proposed": "proposed (ITSM + adaptive fuzzy observer)",
    "ism": "comparison 1: conventional ISM",
    "hgo": "comparison 2: high-gain observer",
}


def _t(x):
    return "never" if x is None else f"{x:.3f} s"


def reproduce(fmu_dir, out="results", step=1e-3):
    results, rows = {}, []
    with Staged(out) as tmp:
        for name in LABEL:
            res = master.run(fmu_dir, stop=20.0, step=step, parameter_set=name, progress=True)
            d = os.path.join(tmp, name)
            os.makedirs(d)
            m = write_run(res, name, d, against=name)
            results[name] = res
            rows.append((name, m))
        plots.comparison(results, os.path.join(tmp, "comparison.png"))
        with open(os.path.join(tmp, "REPRODUCTION.md"), "w") as f:
            f.write(report(rows, step))
    print(open(os.path.join(out, "REPRODUCTION.md")).read())


def cell(text) -> str:
    """A Markdown table cell: a `|` in it would end the cell."""
    return str(text).replace("|", "\\|")


def table(header, rows) -> str:
    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def report(rows, step):
    header = [
        "configuration", "paper: |e_i| bound, from", "measured: |e_i| into that bound from",
        "measured max |e_i| after the paper's time", "paper: |e_theta| bound, from",
        "measured: |e_theta| into that bound from", "measured max |e_theta| after the paper's time",
        "u1 range [V]", "u2 range [V]", "largest u jump after 1 s [V]",
        "observer bias v_hat - v, omega_hat - omega (last 5 s)",
    ]
    cells = []
    paper = cosim.claims()
    for name, m in rows:
        p = paper[name]
        cells.append([
            LABEL[name], f"{p['e_bound']:.4g}, {p['e_from']} s", _t(m['settle_e_into_paper_bound_of_this_config']),
            f"{m['max_e_after_paper_time']:.3e}", f"{p['e_theta_bound']:.4g}, {p['e_theta_from']} s",
            _t(m['settle_e_theta_into_paper_bound_of_this_config']), f"{m['max_e_theta_after_paper_time']:.3e}",
            f"{m['u1_range'][0]:.2f} .. {m['u1_range'][1]:.2f}", f"{m['u2_range'][0]:.2f} .. {m['u2_range'][1]:.2f}",
            f"{m['max_u_jump_after_1s']:.2e}",
            f"{m['bias_v_hat_minus_v_last_5s']:+.4f}, {m['bias_omega_hat_minus_omega_last_5s']:+.4f}",
        ])
    by = dict(rows)
    pr, ism, hgo = by["proposed"], by["ism"], by["hgo"]
    lines = []
    lines.append(
        f"- Proposed: the position errors enter the paper's 2.402e-2 bound at "
        f"{_t(pr['settle_e_into_paper_bound_of_this_config'])} (paper 3.124 s), but |e_theta| stays at "
        f"{pr['max_e_theta_after_paper_time']:.2e} after 4.96 s, about "
        f"{pr['max_e_theta_after_paper_time'] / paper['proposed']['e_theta_bound']:.1f} times the paper's 5.909e-4, because the adaptation law (19) is driven by "
        f"v_hat rather than by an error and leaves a steady observer bias ({pr['bias_v_hat_minus_v_last_5s']:+.4f} m/s, "
        f"{pr['bias_omega_hat_minus_omega_last_5s']:+.4f} rad/s).")
    lines.append(
        f"- Conventional ISM: it enters the 2.402e-2 bound later than ITSM "
        f"({_t(ism['settle_e_paper_bound'])} against {_t(pr['settle_e_paper_bound'])}; paper 5.654 s against 3.124 s), "
        f"so the paper's ranking holds, with |e_theta| after 8.105 s at {ism['max_e_theta_after_paper_time']:.2e} (paper 1.889e-3).")
    lines.append(
        f"- High-gain observer: the paper's comparison 2 is under-specified; with the documented second-order high-gain "
        f"observer (eps = 0.01) the position errors stay below {hgo['max_e_after_paper_time']:.3f} after 5.409 s (paper 0.1722), i.e. "
        f"tighter than the proposed scheme's {pr['max_e_last_5s']:.3f} over the last 5 s, at the price of voltage peaks of "
        f"{hgo['u1_range'][0]:.1f} / {hgo['u2_range'][0]:.1f} V and jumps of {hgo['max_u_jump_after_1s']:.2f} V, so the paper's claim "
        f"that its observer beats a high-gain observer is not reproduced here.")
    with open(TEMPLATE) as f:
        template = Template(f.read())
    return template.substitute(step_ms=f"{step * 1e3:g}", table=table(header, cells), differences="\n".join(lines))
