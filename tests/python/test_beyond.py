"""The beyond-the-paper study (`python -m wmrharness beyond`) in its quick form: 6 s runs and
three plants per Monte-Carlo sweep on a real LocalCluster. The options' targets themselves are
asserted at 20 s in test_closed_loop.py and test_rust_master.py; here, that the report says
what its runs measured."""
import csv
import os

import pytest

from conftest import FMU_DIR
from wmrharness.studies import beyond


def test_a_target_is_met_only_by_a_value_that_satisfies_it():
    t = beyond.Target(beyond.JUMP, "<=", 0.5)
    assert t.met(0.5) and not t.met(0.51) and not t.met(None)
    b = beyond.Target("bias_v_hat_minus_v_last_5s", "abs<", 1e-3)
    assert b.met(-9e-4) and not b.met(-1e-3) and not b.met(2e-3)
    assert b.text() == "|x| < 0.001" and t.text() == "x <= 0.5"


def test_the_monte_carlo_specs_draw_the_same_plants_for_both_controllers():
    specs = beyond.monte_carlo_specs(runs=5)
    by = {(k, law): s for k, law, s in specs}
    assert sorted({k for k, _ in by}) == ["bias", "long_step_10ms", "noise"]
    for key in ("bias", "long_step_10ms", "noise"):
        paper, option = by[(key, "paper")], by[(key, "option")]
        assert [r.values for r in paper.runs()] == [r.values for r in option.runs()]
        assert paper.step == option.step and paper.system_path == option.system_path
    # The option's settings are those of its parameter set; the bench loop also draws the seed.
    assert by[("noise", "option")].sets == beyond.NOISE + ["controller.prefilter=10.0", "controller.s0=0.05"]
    assert by[("noise", "paper")].sets == beyond.NOISE
    assert "sensor.seed" in by[("noise", "paper")].varied
    assert by[("long_step_10ms", "option")].step == 1e-2


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("beyond") / "out"
    measured = beyond.run_study(FMU_DIR, str(out), stop=6.0, mc_runs=3, mc_stop=6.0, workers=2)
    return out, measured


def test_the_study_writes_its_report_figures_and_sweeps(quick):
    out, measured = quick
    names = set(os.listdir(out))
    assert {"BEYOND.md", "beyond.csv", "beyond_bias.png", "beyond_voltages_10ms.png",
            "beyond_voltages_noise.png", "monte-carlo"} <= names
    for key in ("bias", "long_step_10ms", "noise"):
        for law in beyond.LAWS:
            with open(out / "monte-carlo" / f"{key}-{law}" / "runs.csv") as f:
                rows = list(csv.DictReader(f))
            assert len(rows) == 3 and all(r["status"] == "ok" for r in rows), rows
    with open(out / "beyond.csv") as f:
        rows = list(csv.DictReader(f))
    # Two runs per problem, six on the bench loop (three seeds); the path problem has no sweep.
    assert [r["problem"] for r in rows].count("noise") == 6 and len(rows) == 14
    assert not (out / "monte-carlo" / "path-paper").exists()


def test_the_report_shows_the_worst_measured_value_and_its_verdict(quick):
    out, measured = quick
    text = (out / "BEYOND.md").read_text()
    noise = measured["noise"]
    jumps = [m[beyond.JUMP] for (law, _), m in noise.runs.items() if law == "option"]
    assert len(jumps) == 3 and noise.worst("option", beyond.JUMP) == max(jumps)
    for m in measured.values():
        assert f"## {m.problem.title}" in text
        for t in m.problem.targets:
            v = m.worst("option", t.metric)
            bound = t.text().replace("|", "\\|")  # a table cell
            row = f"| {t.label} | {beyond._fmt(m.worst('paper', t.metric))} | {beyond._fmt(v)} | {bound} | "
            assert row + ("yes |" if t.met(v) else "**no** |") in text, row
    # In 6 s the tail (last 5 s) still holds the start-up: the report must say so, not pass it.
    assert "**Not met: max \\|e_i\\| over the last 5 s.**" in text
