"""The parameter set `recommended` against its targets (docs/results.md, "Which setting to use";
the derivations in docs/paper-notes.md, "The recommended setting"): one test per target
(section V's claims, calm voltages on the paths, calm under pose noise, the scorecard). Each of
the four fails with the values of `output_error` or `calm` in the set's place (checked by hand
once, the numbers in the docstrings). Where a target is not met together with the others, the
test holds the trade-off as measured: the setting on each side and its numbers."""
import json
import os
import subprocess

import numpy as np
import pytest

from conftest import FMU_DIR, ROOT, TRAJECTORY, section_v
from wmrharness import cosim, metrics
from wmrharness.score import paper_candidates, score
from wmrharness.studies.trajectories import OPTIONS, TARGET_JUMP
from wmrharness.system import System

BIN = os.path.join(ROOT, "target", "release", "wmr-cosim")
CLAIM = cosim.claims()["proposed"]
PATHS = [n for n in System.load(TRAJECTORY).parameter_sets if n not in OPTIONS]
# The best setting for calm voltages (docs/paper-notes.md, "The recommended setting"): the
# options of `calm` with the prefilter at 10 rad/s; on the circle without the reference inputs.
CALM_SIDE = System.load(TRAJECTORY).items("calm") + ["controller.prefilter=10"]
CALM_SIDE_CIRCLE = [i for i in CALM_SIDE if i.split("=", 1)[0] != "controller.reference"]


def items(name):
    """The values of set `name` of the trajectory loop on the controller, as --set items."""
    return System.load(TRAJECTORY).items(name)


def rust(tmp_path, label, *args, sets=()):
    out = tmp_path / label
    r = subprocess.run([BIN, "--fmu-dir", FMU_DIR, *args, *[a for s in sets for a in ("--set", s)], "--out", str(out)],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return json.loads((out / "metrics.json").read_text()), out


def bias_last_10s(res):
    """mean(v_hat - v) and mean(omega_hat - omega) over the last 10 s."""
    late = res.t >= res.t[-1] - 10.0 - 1e-9
    return (float(np.mean(res["controller.v_hat"][late] - res["v"][late])),
            float(np.mean(res["controller.omega_hat"][late] - res["omega"][late])))


def test_recommended_meets_section_v_claims_in_any_master(tmp_path):
    """Section V's circle, 20 s at 1 ms: |e_i| within 2.402e-2 from 2.758 s (claim: 3.124 s), max
    |e_theta| after 4.96 s 3.45e-4 (claim: 5.909e-4), observer bias over the last 10 s below
    1e-3 m/s and 5e-3 rad/s. output_error misses the e_theta claim (1.24e-3), calm too (3.13e-3).
    The held voltages give these in every master order: the Rust master's Jacobi run has the
    fmpy Gauss-Seidel run's metrics to the bit."""
    res = section_v("recommended")
    m = metrics.compute(res)
    assert m["all_finite"]
    assert m["settle_e_paper_bound"] <= CLAIM["e_from"], m
    assert m["max_e_theta_after_4.96s"] <= CLAIM["e_theta_bound"], m
    bv, bw = bias_last_10s(res)
    assert abs(bv) < 1e-3 and abs(bw) < 5e-3, (bv, bw)
    jacobi, _ = rust(tmp_path, "jacobi", "--config", "recommended", "--scheme", "jacobi")
    for key in ("settle_e_paper_bound", "max_e_theta_after_4.96s", "max_e_last_5s", "max_u_jump_after_1s"):
        assert jacobi[key] == m[key], key


def test_recommended_calms_the_smooth_paths_and_trades_the_steps_of_acceleration(tmp_path):
    """The calm target (largest voltage jump per step after 1 s at most 0.05 V on every path) is
    met on the five paths whose reference accelerates smoothly and missed on the two that step
    their acceleration: the speed table (0.219 V) and the waypoints (0.118 V). The linear-zone
    gain the e_theta claim needs answers a step of the reference's acceleration within a few
    samples (docs/paper-notes.md). The calm side: `calm` with the prefilter at 10 rad/s meets
    the target on every path and misses the e_theta claim by 5 times."""
    jumps = {p: rust(tmp_path, p, "--system", TRAJECTORY, "--config", p, sets=items("recommended"))[0]
             ["max_u_jump_after_1s"] for p in PATHS}
    stepped = {"speed_table": 0.219, "waypoints_example": 0.118}
    for p, jump in jumps.items():
        if p in stepped:
            assert jump == pytest.approx(stepped[p], rel=0.03), (p, jump)
        else:
            assert jump <= TARGET_JUMP, (p, jump)
    calm = {p: rust(tmp_path, f"calm-{p}", "--system", TRAJECTORY, "--config", p, sets=CALM_SIDE)[0] for p in PATHS}
    assert all(m["max_u_jump_after_1s"] <= TARGET_JUMP for m in calm.values()), calm
    circle = rust(tmp_path, "calm-circle", sets=CALM_SIDE_CIRCLE)[0]
    assert circle["max_e_theta_after_4.96s"] > 5 * CLAIM["e_theta_bound"], circle


@pytest.fixture(scope="module")
def card(tmp_path_factory):
    """The full scorecard of `recommended`, the calm side and the baseline (20 s runs, 200
    plants: the targets are about the full runs; about 45 s on 2 cores)."""
    texts = paper_candidates(FMU_DIR, ["recommended", "baseline"])
    calm_side = ",".join([f"calm_side={os.path.join(FMU_DIR, 'wmr_controller.fmu')}",
                          *(i.split(".", 1)[1] for i in CALM_SIDE_CIRCLE)])
    out = tmp_path_factory.mktemp("score")
    c = score(texts + [calm_side], str(out), FMU_DIR, progress=False)
    rows = {}
    for r in c.rows:
        rows.setdefault((r["controller"], r["scenario"]), []).append(r)
    return c, rows


def test_recommended_beats_the_baseline_on_every_scenario_of_the_scorecard(card):
    """max |e_i| over the last 5 s at most the baseline's on each of the eleven scenarios, and all
    200 plants of the Monte Carlo within the paper's bound. output_error and calm lose the
    circle (1.38e-3 and 1.41e-3 against 1.11e-3)."""
    c, rows = card
    for sc in c.suite.scenarios:
        [mine], [theirs] = rows["recommended", sc.name], rows["baseline", sc.name]
        assert mine["max_e_last_5s"] <= theirs["max_e_last_5s"], (sc.name, mine, theirs)
    plants = rows["recommended", c.suite.monte_carlo.name]
    assert len(plants) == 200 and all(r["outcome"] == "tracks" for r in plants)


def test_under_pose_noise_the_voltages_trade_against_the_tail_error(card):
    """The calm target under 1 mm of pose noise (largest jump no larger than the baseline's,
    0.293 V) is not met by `recommended` (2.5 V): the gain and the prefilter's bandwidth that keep
    its tail error below the baseline's pass the noise on. The calm side meets it and loses the
    tail error to the baseline by about 4 times."""
    _, rows = card
    [mine], [theirs], [calm] = (rows[c, "pose_noise"] for c in ("recommended", "baseline", "calm_side"))
    assert mine["max_u_jump_after_1s"] == pytest.approx(2.53, rel=0.03), mine
    assert calm["max_u_jump_after_1s"] <= theirs["max_u_jump_after_1s"], (calm, theirs)
    assert calm["max_e_last_5s"] > 3 * theirs["max_e_last_5s"], (calm, theirs)


def test_the_outside_suite_runs_and_names_what_it_changes(tmp_path):
    """examples/outside-suite.toml (the demo scores `recommended` and the baseline on it): a
    suite of the scorecard's form whose scenarios are not the suite's. Quick mode here; the full
    numbers are in docs/results.md."""
    from wmrharness.score import suite as suites

    outside, inside = suites.load(os.path.join(ROOT, "examples", "outside-suite.toml")), suites.load()
    assert not {s.name for s in outside.scenarios} & {s.name for s in inside.scenarios}
    assert not {s.items for s in outside.scenarios} & {s.items for s in inside.scenarios}
    c = score(paper_candidates(FMU_DIR, ["recommended", "baseline"]), str(tmp_path / "out"), FMU_DIR,
              suite_path=outside.path, quick=True, workers=1, progress=False)
    assert {r["controller"] for r in c.rows} == {"recommended", "baseline"}
    assert all(r["status"] == "ok" for r in c.rows), [r for r in c.rows if r["status"] != "ok"]


def test_an_unknown_paper_set_is_refused_with_the_candidates(tmp_path):
    r = subprocess.run([os.path.join(ROOT, ".venv", "bin", "python"), "-m", "wmrharness", "--fmu-dir", FMU_DIR, "score",
                        "--paper-set", "recomended", "--out", str(tmp_path / "x")], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "--paper-set recomended: no such candidate (one of proposed, " in r.stderr, r.stderr
    assert "recommended, calm, baseline)" in r.stderr and not (tmp_path / "x").exists()


def test_at_long_steps_the_recommended_gain_chatters_and_s0_002_calms_it(tmp_path):
    """docs/paper-notes.md, item 3 of "The recommended setting": at 5 ms the linear zone's gain
    (h G = 1.5) makes the voltages jump by 2.25 V; s0 = 0.02 (h G = 0.41) by 0.003 V, with the
    tail error kept (1.65e-3)."""
    as_is, _ = rust(tmp_path, "5ms", "--config", "recommended", "--step", "5e-3")
    wider, _ = rust(tmp_path, "5ms-s0", "--config", "recommended", "--step", "5e-3", sets=["controller.s0=0.02"])
    assert as_is["max_u_jump_after_1s"] > 1.0 and wider["max_u_jump_after_1s"] < 0.01, (as_is, wider)
    assert wider["max_e_last_5s"] < 2e-3, wider
