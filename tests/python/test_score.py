"""The scorecard (`python -m wmrharness score`): its suite, the check of a candidate's interface,
and whole scorecards of the baseline and of a controller from outside the project (a C FMU
built here whose voltages are always zero) on a LocalCluster and on a stock scheduler and two
workers started as processes on 127.0.0.1."""
import os
import subprocess
import sys
import zipfile

import pytest

from cluster import ENV, Cluster
from conftest import FMU_DIR, ROOT
from wmrharness.cosim import MasterError
from wmrharness.score import OUTCOMES, bound, outcome, score, suite as suites
from wmrharness.sweep import spec as specs

BASELINE = os.path.join(FMU_DIR, "wmr_baseline.fmu")
INPUTS = ("x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref")
SOURCE = os.path.join(os.path.dirname(__file__), "zero_controller.c")


def _description(outputs):
    """The zero controller's modelDescription.xml with the outputs `outputs` (of u1, u2)."""
    scalar = ('<ScalarVariable name="{0}" valueReference="{1}" causality="{2}" variability="continuous"{3}>'
              '<Real start="0"/></ScalarVariable>')
    rows = [scalar.format(n, k + 1, "input", "") for k, n in enumerate(INPUTS)]
    vrs = {"u1": 9, "u2": 10}
    rows += [scalar.format(n, vrs[n], "output", ' initial="exact"') for n in outputs]
    unknowns = "".join(f'<Unknown index="{len(INPUTS) + k + 1}" dependencies=""/>' for k in range(len(outputs)))
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ZeroController" guid="{{5c0e6f1e-0000-4000-8000-000000000000}}"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ZeroController" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.001"/>
  <ModelVariables>
    {chr(10).join('    ' + r for r in rows).strip()}
  </ModelVariables>
  <ModelStructure>
    <Outputs>{unknowns}</Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    """(zero_controller.fmu, no_u1.fmu, no_binary.fmu): the C controller, the same binary
    described without its output u1, and the controller's description without a binary."""
    import fmpy

    folder = tmp_path_factory.mktemp("foreign")
    so = folder / "ZeroController.so"
    headers = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
    subprocess.run(["cc", "-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-I", headers, "-o", str(so), SOURCE],
                   check=True)
    made = []
    for name, outputs in (("zero_controller", ("u1", "u2")), ("no_u1", ("u2",)), ("no_binary", ("u1", "u2"))):
        path = folder / f"{name}.fmu"
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("modelDescription.xml", _description(outputs))
            if name != "no_binary":
                z.write(so, "binaries/linux64/ZeroController.so")
        made.append(str(path))
    return made


def test_the_monte_carlo_draws_the_plants_of_the_example():
    suite = suites.load()
    example = specs.load(os.path.join(ROOT, "examples", "sweep-monte-carlo.toml"))
    assert suite.mc_draws == example.draws and suite.mc_seed == example.seed and suite.mc_runs == 200
    drawn = [r.items[-len(suite.mc_draws):] for r in suite.runs() if r.draw is not None]
    assert len(drawn) == 200
    # The first 200 of the example's 500 plants: each parameter has its own stream.
    first = example.runs()[:200]
    assert [tuple(f"{k}={specs.literal(v)}" for k, v in r.values.items()) for r in first] == drawn


def test_quick_runs_keep_every_scenario_and_shorten_them():
    suite = suites.load()
    full, quick = suite.runs(), suite.runs(quick=True)
    assert {r.scenario.name for r in quick} == {r.scenario.name for r in full} == set(suite.names())
    assert {r.stop for r in quick} == {suite.quick_stop} < {r.stop for r in full} | {suite.quick_stop}
    assert sum(r.draw is not None for r in quick) == suite.quick_runs
    assert {r.step for r in full if r.scenario.name == "step_10ms"} == {1e-2}


@pytest.mark.parametrize("edit,needle", [
    (("[suite]", "[suite]\nsteps = 2"), "unknown key(s) steps"),
    (('path = "snake"', 'path = "snakes"'), "no parameter set 'snakes'"),
    (('set = ["plant.saturate=true", "plant.u_max=12.0"]', 'set = ["controller.u_max=12.0"]'), "controller_set"),
    (('"plant.m" = {', '"controller.l2" = {'), "the draws are of the loop"),
    (('name = "snake"', 'name = "circle"'), "'circle' is given twice"),
    (("runs = 200", "runs = 0"), "monte_carlo.runs: expected a positive integer"),
])
def test_a_bad_suite_is_one_error_naming_the_key(tmp_path, edit, needle):
    text = open(suites.DEFAULT).read()
    assert edit[0] in text
    path = tmp_path / "suite.toml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(suites.SuiteError, match=r"suite\.toml") as e:
        suites.load(str(path))
    assert needle in str(e.value)


def test_outcomes_of_the_engine_answers():
    b = bound()
    ok = lambda tail, finite=True: {"status": "ok", "metrics": {"max_e_last_5s": tail, "all_finite": finite}}
    assert outcome(ok(b), b) == "tracks" and outcome(ok(b * 1.01), b) == "off track"
    assert outcome(ok(0.0, finite=False), b) == "diverged"
    assert [outcome({"status": s}, b) for s in ("error", "discarded", "crashed", "refused")] == \
        ["diverged"] * 3 + ["refused"]
    with pytest.raises(MasterError, match="invalid"):
        outcome({"status": "invalid", "message": "bad request"}, b)
    assert set(OUTCOMES) == {"tracks", "off track", "diverged", "refused"}


def test_an_fmu_without_u1_is_refused_with_the_missing_name(foreign, tmp_path):
    with pytest.raises(MasterError, match=r"no_u1\.fmu: not a controller the scorecard can run: no output u1 \("):
        score([foreign[1]], str(tmp_path / "out"), FMU_DIR, quick=True, workers=1, progress=False)
    assert not (tmp_path / "out").exists()


def test_an_fmu_without_a_linux_binary_is_refused_naming_the_file_it_lacks(foreign, tmp_path):
    with pytest.raises(MasterError, match=r"no_binary\.fmu: no binary for Linux x86-64 "
                                          r"\(binaries/linux64/ZeroController\.so\), .* the archive has no binaries"):
        score([foreign[2]], str(tmp_path / "out"), FMU_DIR, quick=True, workers=1, progress=False)
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def unloadable(tmp_path_factory):
    """The zero controller as two binaries the engine cannot load: one that needs a symbol no
    library defines, one linked against a library that is not installed."""
    import fmpy

    folder = tmp_path_factory.mktemp("unloadable")
    headers = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
    cc = ["cc", "-shared", "-fPIC", "-O1", "-Wall", "-I", headers]
    gone = folder / "libwmrgone.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(gone), "-x", "c", "-"], input=b"int wmr_gone;", check=True)
    made = {}
    for name, extra in (("needs_symbol", ["-DWMR_TEST_UNDEFINED=wmr_missing_data"]),
                        ("needs_library", ["-L", str(folder), "-Wl,--no-as-needed", "-lwmrgone"]),
                        # A binary that needs the Python runtime without being PythonFMU's.
                        ("needs_python", ["-DWMR_TEST_UNDEFINED=_Py_NoneStruct"])):
        so = folder / f"{name}.so"
        subprocess.run(cc + ["-o", str(so), SOURCE] + extra, check=True)
        path = folder / f"{name}.fmu"
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("modelDescription.xml", _description(("u1", "u2")))
            z.write(so, "binaries/linux64/ZeroController.so")
        made[name] = str(path)
    # The FMI 3.0 baseline's archive with the first binary in its place: the engine's FMI 3.0
    # loader reports the same loader error.
    path = folder / "needs_symbol_fmi3.fmu"
    with zipfile.ZipFile(os.path.join(FMU_DIR, "fmi3", "wmr_baseline.fmu")) as src, zipfile.ZipFile(path, "w") as z:
        for item in src.infolist():
            if item.filename == "binaries/x86_64-linux/wmr_baseline.so":
                z.write(folder / "needs_symbol.so", item.filename)
            else:
                z.writestr(item, src.read(item))
    made["needs_symbol_fmi3"] = str(path)
    gone.unlink()  # the library the second binary needs is not on this machine any more
    return made


def test_a_binary_that_asks_for_python_symbols_is_run_again_with_the_python_runtime(unloadable, tmp_path):
    """No PythonFMU marker: the first run's "undefined symbol: _Py_NoneStruct" makes the
    scorecard lend this Python's runtime, and the candidate (the zero controller) is scored."""
    card = score([unloadable["needs_python"]], str(tmp_path / "out"), FMU_DIR, quick=True, workers=1,
                 progress=False)
    assert card.candidates[0].python
    assert {r["status"] for r in card.rows} == {"ok"} and {r["peak_u"] for r in card.rows} == {0.0}


@pytest.mark.parametrize("name, needle", [
    ("needs_symbol", "its binary binaries/linux64/ZeroController.so needs the symbol wmr_missing_data, which no "
                     "library loaded with it provides"),
    ("needs_library", "its binary binaries/linux64/ZeroController.so needs the library libwmrgone.so, which is not "
                      "installed on this machine"),
    ("needs_symbol_fmi3", "its binary binaries/x86_64-linux/wmr_baseline.so needs the symbol wmr_missing_data, which "
                          "no library loaded with it provides"),
])
def test_a_binary_the_engine_cannot_load_is_refused_in_the_users_terms(unloadable, tmp_path, name, needle):
    with pytest.raises(MasterError) as e:
        score([unloadable[name]], str(tmp_path / "out"), FMU_DIR, quick=True, workers=1, progress=False)
    assert needle in str(e.value) and unloadable[name] in str(e.value)
    assert "fmi2Instantiate returned" not in str(e.value)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("controller,sets,needle", [
    ("{baseline},no_such=1", [], "has no parameter 'no_such'"),
    ("{baseline},k1=-1", [], "k1"),
    ("{baseline}", ["controller.k1=2"], "--controller PATH,NAME=VALUE"),
    ("{baseline}", ["plant.no_such=2"], "no_such"),
    ("{fmu_dir}/wmr_plant.fmu", [], "no input x_ref"),
    ("missing.fmu", [], "no such file"),
])
def test_a_bad_candidate_or_value_is_refused_before_any_run(tmp_path, controller, sets, needle):
    text = controller.format(baseline=BASELINE, fmu_dir=FMU_DIR)
    with pytest.raises(MasterError) as e:
        score([text], str(tmp_path / "out"), FMU_DIR, sets=sets, quick=True, workers=1, progress=False)
    assert needle in str(e.value)
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def local(foreign, tmp_path_factory):
    out = tmp_path_factory.mktemp("score") / "local"
    card = score([BASELINE, f"zero={foreign[0]}"], str(out), FMU_DIR, quick=True, workers=2, progress=False)
    return card, out


def test_a_controller_whose_voltages_are_zero_fails_every_tracking_scenario(local):
    card, _ = local
    zero = [r for r in card.rows if r["controller"] == "zero"]
    assert len(zero) == len(card.runs) > 10
    assert {r["outcome"] for r in zero} == {"off track"}
    assert {r["peak_u"] for r in zero} == {0.0} and all(r["status"] == "ok" for r in zero)


def test_the_fmi3_build_of_the_baseline_scores_the_fmi2_builds_rows_bit_for_bit(local, tmp_path):
    """The engine loads the FMI 3.0 archive with its own FMI 3.0 loader (wmr-cosim/src/fmi3.rs):
    the same suite, plants and metrics, and the same numbers as the FMI 2.0 build's."""
    card, out = local
    fmi3 = os.path.join(FMU_DIR, "fmi3", "wmr_baseline.fmu")
    three = score([f"baseline3={fmi3}"], str(tmp_path / "out"), FMU_DIR, quick=True, workers=2, progress=False)
    assert three.candidates[0].platform == "x86_64-linux"
    ours = [{k: v for k, v in r.items() if k != "controller"} for r in three.rows]
    theirs = [{k: v for k, v in r.items() if k != "controller"} for r in card.rows if r["controller"] == "wmr_baseline"]
    assert ours == theirs and len(ours) == len(card.runs)
    with open(tmp_path / "out" / "score.csv") as f3, open(out / "score.csv") as f2:
        rows3 = [line.split(",", 1)[1] for line in f3.read().splitlines()[1:]]
        rows2 = [line.split(",", 1)[1] for line in f2.read().splitlines()[1:] if line.startswith("wmr_baseline,")]
    assert rows3 == rows2


def test_an_fmi3_candidate_without_the_interface_names_the_fmi3_types(tmp_path):
    plant3 = os.path.join(FMU_DIR, "fmi3", "wmr_plant.fmu")
    with pytest.raises(MasterError, match=r"no input x_ref.*\(Real; FMI 3\.0: Float64\), FMI 2\.0 or 3\.0 Co-Simulation"):
        score([plant3], str(tmp_path / "out"), FMU_DIR, quick=True, workers=1, progress=False)


def test_the_baseline_tracks_section_v_circle_within_the_paper_bound(local):
    card, _ = local
    [circle] = [r for r in card.rows if r["controller"] == "wmr_baseline" and r["scenario"] == "circle"]
    assert circle["outcome"] == "tracks" and circle["max_e_last_5s"] < card.e_bound / 5


def test_the_scorecard_writes_its_files(local):
    card, out = local
    assert sorted(os.listdir(out)) == ["SCORECARD.md", "monte_carlo.png", "score.csv", "score.json", "score.png"]
    text = (out / "SCORECARD.md").read_text()
    assert "| wmr_baseline |" in text and "| zero |" in text and "### plant_monte_carlo" in text
    import json

    doc = json.loads((out / "score.json").read_text())
    assert [c["label"] for c in doc["candidates"]] == ["wmr_baseline", "zero"]
    assert doc["rows"] == card.rows and doc["quick"] is True
    assert len((out / "score.csv").read_text().splitlines()) == 1 + 2 * len(card.runs)


def test_a_set_reaches_every_run_of_every_candidate_and_is_recorded(local, tmp_path):
    first, _ = local
    card = score([BASELINE], str(tmp_path / "heavy"), FMU_DIR, sets=["plant.m=40"], quick=True, workers=1,
                 progress=False)
    import json

    assert json.loads((tmp_path / "heavy" / "score.json").read_text())["set"] == ["plant.m=40"]
    assert "`plant.m=40` in every run" in (tmp_path / "heavy" / "SCORECARD.md").read_text()
    before = {(r["scenario"], r["draw"]): r for r in first.rows if r["controller"] == "wmr_baseline"}
    # Every run changed: the --set comes after the scenario's values and the draws.
    assert all(r["rms_u"] != before[(r["scenario"], r["draw"])]["rms_u"] for r in card.rows)
    assert len({r["rms_u"] for r in card.rows if r["draw"] is not None}) == 4  # I, c_v, c_c still drawn


def test_the_same_candidates_give_the_same_table_on_a_stock_cluster(local, tmp_path):
    first, out = local
    cluster = Cluster(tmp_path)
    try:
        card = score([BASELINE, f"zero={first.candidates[1].path}"], str(tmp_path / "remote"), FMU_DIR, quick=True,
                     scheduler=cluster.address, batch=3, progress=False)
    finally:
        cluster.close()
    assert card.info["workers"] == 2
    assert (tmp_path / "remote" / "score.csv").read_bytes() == (out / "score.csv").read_bytes()


def test_the_score_command_reports_a_refused_candidate_in_one_line(foreign, tmp_path):
    p = subprocess.run([sys.executable, "-m", "wmrharness", "--fmu-dir", FMU_DIR, "score", "--controller", foreign[1],
                        "--quick", "--out", str(tmp_path / "out")], capture_output=True, text=True, env=ENV, cwd=ROOT)
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "no output u1" in p.stderr
    assert not (tmp_path / "out").exists()
