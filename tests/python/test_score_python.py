"""The scorecard with a controller written in Python and exported with PythonFMU (built here
from python_controller/kinctl.py with the pinned pythonfmu): its binary takes the Python
runtime's symbols from its host, so the engine runs it with this Python's runtime lent to it
(src/wmrharness/sweep/engine.py); the same suite, plants and metrics as every candidate, on a
local cluster and on a stock one, and the voltages of fmpy's own simulate_fmu on the same
inputs."""
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu

from cluster import Cluster
from conftest import FMU_DIR
from wmrharness import paths
from wmrharness.cosim import MasterError
from wmrharness.score import candidate as candidates, score, suite as suites
from wmrharness.sweep import engine
from wmrharness.system import System

SCRIPT = os.path.join(os.path.dirname(__file__), "python_controller", "kinctl.py")
BASELINE = os.path.join(FMU_DIR, "wmr_baseline.fmu")


@pytest.fixture(scope="module")
def kinctl(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pythonfmu")
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", SCRIPT, "-d", str(folder)], check=True,
                   capture_output=True)
    return str(folder / "kinctl.fmu")


@pytest.fixture(scope="module")
def local(kinctl, tmp_path_factory):
    out = tmp_path_factory.mktemp("score-python") / "local"
    card = score([kinctl, BASELINE], str(out), FMU_DIR, quick=True, workers=2, progress=False)
    return card, out


def _rows(out):
    with open(out / "score.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_a_pythonfmu_controller_is_recognised_as_needing_a_python_host(kinctl):
    c = candidates.check(kinctl, suites.load())
    assert c.python and c.model_identifier == "kinctl"
    assert not candidates.check(BASELINE, suites.load()).python


def test_a_pythonfmu_controller_is_scored_on_every_run_with_finite_numbers(local):
    card, out = local
    rows = [r for r in _rows(out) if r["controller"] == "kinctl"]
    assert len(rows) == len(card.runs) > 0
    for r in rows:
        assert r["outcome"] in ("tracks", "off track"), r
        for key in ("max_e_last_5s", "rms_e", "rms_u", "peak_u"):
            assert math.isfinite(float(r[key])), (key, r)
    # The baseline beside it scores as it does alone: the Python host changes nothing of it.
    assert any(r["controller"] == "wmr_baseline" and r["outcome"] == "tracks" for r in _rows(out))


def test_a_pythonfmu_controller_scores_the_same_on_a_stock_cluster(local, kinctl, tmp_path):
    card, out = local
    cluster = Cluster(tmp_path)
    try:
        stock = score([kinctl, BASELINE], str(tmp_path / "stock"), FMU_DIR, quick=True,
                      scheduler=cluster.address, batch=3, progress=False)
    finally:
        cluster.close()
    assert stock.rows == card.rows


def test_the_engines_voltages_are_fmpys_on_the_same_inputs(kinctl, tmp_path):
    """The candidate in the scorecard's loop (the engine, wmr-cosim, with the Python runtime
    lent to it), then alone in fmpy's simulate_fmu on the inputs it was given there: the same
    voltages to the bit."""
    suite = suites.load()
    c = candidates.check(kinctl, suite)
    system = tmp_path / "loop.toml"
    system.write_text(candidates.system_text(suite, c))
    for comp in suite.system.components:
        if comp.name != "controller":
            os.symlink(os.path.join(FMU_DIR, f"{comp.fmu}.fmu"), tmp_path / f"{comp.fmu}.fmu")
    os.symlink(kinctl, tmp_path / "kinctl.fmu")
    run = subprocess.run([paths.wmr_cosim(), "--system", str(system), "--fmu-dir", str(tmp_path), "--config",
                          "candidate", "--stop", "1.0", "--set", "reference.profile=2", "--set", "reference.omega_a=0.5",
                          "--out", str(tmp_path / "run")], env=engine.python_runtime(), capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    # A controller without the paper's diagnostics: the run is kept, measured by its score.
    with open(tmp_path / "run" / "metrics.json") as f:
        measured = json.load(f)
    assert measured["measured_by"].startswith("the scorecard's score") and math.isfinite(measured["rms_u"])
    with open(tmp_path / "run" / "signals.csv", newline="") as f:
        rows = list(csv.reader(f))
    names, values = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    col = {n: values[:, k] for k, n in enumerate(names)}
    loop = System.load(str(system))
    prefix = {comp.name: comp.signal_prefix for comp in loop.components}
    inputs = {}
    for a, b in loop.connections:
        if b.startswith("controller."):
            comp, var = a.split(".", 1)
            inputs[b.split(".", 1)[1]] = col[prefix[comp] + var]
    table = np.array(list(zip(col["time"], *inputs.values())),
                     dtype=[("time", np.float64)] + [(n, np.float64) for n in inputs])
    res = simulate_fmu(kinctl, start_time=0.0, stop_time=1.0, step_size=1e-3, output_interval=1e-3, input=table,
                       output=["u1", "u2"])
    assert res["time"].tolist() == col["time"].tolist()
    for u in ("u1", "u2"):
        assert res[u].view(np.uint64).tolist() == col[f"controller.{u}"].view(np.uint64).tolist(), u
    assert np.ptp(col["controller.u1"]) > 0


def test_without_a_shared_libpython_the_error_says_what_to_do(monkeypatch):
    import sysconfig

    real = sysconfig.get_config_var
    monkeypatch.setattr(sysconfig, "get_config_var", lambda k: 0 if k == "Py_ENABLE_SHARED" else real(k))
    with pytest.raises(MasterError, match=r"needs a Python host .* has no shared library libpython "
                                          r"\(it was built without --enable-shared\)"):
        engine.python_runtime()
