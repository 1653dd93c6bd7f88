"""Figures matching the paper's Figs. 2-13, and an overlay of the configurations."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from . import metrics  # noqa: E402

# The paper's figure numbers for each configuration: trajectory, e_theta, e (and for the
# proposed scheme also voltages, v, omega).
FIGURES = {
    "proposed": {"trajectory": 2, "voltages": 3, "v": 4, "omega": 5, "e_theta": 6, "e": 7},
    "ism": {"trajectory": 8, "e_theta": 9, "e": 10},
    "hgo": {"trajectory": 11, "e_theta": 12, "e": 13},
}


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figures(res, config: str, out_dir: str, errors: dict) -> list[str]:
    """Writes the figures of one run, whose error signals are `errors` (metrics.errors);
    returns their paths."""
    c = lambda n: res[f"controller.{n}"]
    t = res.t
    numbers = FIGURES.get(config, FIGURES["proposed"])
    written = []

    def path(kind, title):
        n = numbers.get(kind)
        name = f"fig{n:02d}_{kind}.png" if n else f"{kind}.png"
        return os.path.join(out_dir, name), (f"Fig. {n} ({config}): {title}" if n else f"{config}: {title}")

    p, title = path("trajectory", "reference (-) and actual (- -) trajectory")
    fig, ax = plt.subplots(figsize=(5.5, 5))
    # The reference robot's own pose where the system has one (wmr_trajectory_loop), else the
    # controller's reference (the same pose the metrics use).
    ref = "reference" if "reference.x_r" in res.signals else "controller"
    ax.plot(res[f"{ref}.x_r"], res[f"{ref}.y_r"], "-", label="reference")
    ax.plot(res["x"], res["y"], "--", label="robot")
    ax.set(xlabel="x [m]", ylabel="y [m]", title=title, aspect="equal")
    ax.legend()
    _save(fig, p)
    written.append(p)

    series = {
        "voltages": ([("u1", c("u1"), "-"), ("u2", c("u2"), "--")], "voltage [V]", "actuator voltages u1 (-), u2 (- -)"),
        "v": ([("v", res["v"], "-"), ("v_hat", c("v_hat"), "--")], "v [m/s]", "v (-) and observer v_hat (- -)"),
        "omega": ([("omega", res["omega"], "-"), ("omega_hat", c("omega_hat"), "--")], "omega [rad/s]", "omega (-) and observer omega_hat (- -)"),
        "e_theta": ([("e_theta1", c("e_v"), "-"), ("e_theta2", c("e_omega"), "--")], "e_theta", "auxiliary velocity tracking errors"),
        "e": ([(n, errors[n], style) for n, style in zip(["e1", "e2", "e3"], ["-", "--", ":"])], "e", "tracking position errors e1 (-), e2 (- -), e3 (...)"),
    }
    for kind, (lines, ylabel, what) in series.items():
        if kind not in numbers:
            continue
        p, title = path(kind, what)
        fig, ax = plt.subplots(figsize=(6.5, 3.6))
        for label, y, style in lines:
            ax.plot(t, y, style, label=label, lw=1)
        ax.set(xlabel="t [s]", ylabel=ylabel, title=title)
        ax.grid(alpha=0.3)
        ax.legend()
        _save(fig, p)
        written.append(p)
    return written


def comparison(results: dict, path: str):
    """max_i |e_i| and max_i |e_theta_i| of every configuration on a log scale."""
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for name, res in results.items():
        e, eth = metrics.error_norms(res)
        axes[0].semilogy(res.t, e, lw=1, label=name)
        axes[1].semilogy(res.t, eth, lw=1, label=name)
    e_bound, eth_bound = metrics.PAPER_E_BOUND, metrics.PAPER_E_THETA_BOUND
    axes[0].axhline(e_bound, color="k", ls=":", lw=1, label=f"paper bound {e_bound:g}")
    axes[1].axhline(eth_bound, color="k", ls=":", lw=1, label=f"paper bound {eth_bound:g}")
    axes[0].set(ylabel="max |e_i|", title="Section V configurations")
    axes[1].set(ylabel="max |e_theta_i|", xlabel="t [s]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    _save(fig, path)
