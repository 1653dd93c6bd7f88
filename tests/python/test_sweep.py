"""Sweeps on Dask (`python -m wmrharness sweep`): the spec, the batch engine, and whole sweeps on
a LocalCluster and on a stock scheduler and workers started here as processes on 127.0.0.1 (in
a folder outside the checkout, `wmrharness` unimportable in them), one of them killed
mid-sweep."""
import os
import signal
import subprocess
import sys
import threading

import pytest

from cluster import ENV, Cluster
from conftest import FMU_DIR, ROOT
from wmrharness import master, metrics
from wmrharness.sweep import engine, spec as specs, sweep

SYSTEM = os.path.join(ROOT, "systems", "wmr_closed_loop.toml")
FMUS = [os.path.join(FMU_DIR, f"{n}.fmu") for n in ("wmr_plant", "wmr_controller")]

GRID = """
[sweep]
system = "wmr_closed_loop"
stop = {stop}
[grid]
"plant.m" = [32.0, -1.0, 40.0]
"controller.l2" = [20.0, 50.0]
"""

MONTE_CARLO = """
[sweep]
system = "wmr_hil_loop"
parameter_set = "bench_mocap"
stop = 2.0
[monte_carlo]
runs = 6
seed = 7
[monte_carlo.parameters]
"plant.m" = { dist = "normal", mean = 32.0, rel_sd = 0.1 }
"plant.c_v" = { dist = "uniform", low = 0.4, high = 1.2 }
"sensor.seed" = { dist = "integers", low = 1, high = 1000000 }
"""


def write(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


# -- the spec ---------------------------------------------------------------------------------

def test_a_grid_is_every_combination_in_the_spec_order(tmp_path):
    s = specs.load(write(tmp_path, GRID.format(stop=2.0)))
    runs = s.runs()
    assert [r.values for r in runs[:3]] == [{"plant.m": 32.0, "controller.l2": 20.0},
                                           {"plant.m": 32.0, "controller.l2": 50.0},
                                           {"plant.m": -1.0, "controller.l2": 20.0}]
    assert len(runs) == 6 and [r.index for r in runs] == list(range(6))
    assert s.request(runs[1])["set"] == ["plant.m=32.0", "controller.l2=50.0"]


def test_draws_depend_on_the_seed_and_each_parameter_has_a_stream_of_its_own(tmp_path):
    a = specs.load(write(tmp_path, MONTE_CARLO)).runs()
    assert a == specs.load(write(tmp_path, MONTE_CARLO, "again.toml")).runs()
    other = specs.load(write(tmp_path, MONTE_CARLO.replace("seed = 7", "seed = 8"), "b.toml")).runs()
    assert [r.values["plant.m"] for r in a] != [r.values["plant.m"] for r in other]
    fewer = specs.load(write(tmp_path, MONTE_CARLO.replace('"plant.c_v" = { dist = "uniform", low = 0.4, high = 1.2 }\n', ""), "c.toml")).runs()
    assert [r.values["plant.m"] for r in fewer] == [r.values["plant.m"] for r in a]
    assert all(isinstance(r.values["sensor.seed"], int) and 1 <= r.values["sensor.seed"] <= 10**6 for r in a)
    assert all(0.4 <= r.values["plant.c_v"] <= 1.2 for r in a)


@pytest.mark.parametrize("text, needle", [
    ("[sweep]\nstop = 1\n", "either a [grid] or a [monte_carlo]"),
    ('[sweep]\nsystem = "nope"\n[grid]\n"plant.m" = [1.0]\n', "nope.toml"),
    ('[sweep]\nstop = -1\n[grid]\n"plant.m" = [1.0]\n', "sweep.stop: must be positive"),
    ('[sweep]\n[grid]\n"plant.m" = 1.0\n', "expected a non-empty list"),
    ('[sweep]\n[grid]\n"plant.m" = [1.0, "heavy"]\n', "grid.'plant.m'[1]: expected a finite number"),
    ('[sweep]\n[grid]\n"plant.m" = [nan]\n', "expected a finite number, got nan"),
    ('[sweep]\nbogus = 1\n[grid]\n"plant.m" = [1.0]\n', "unknown key 'bogus'"),
    ('[sweep]\n[monte_carlo]\nruns = 3\n[monte_carlo.parameters]\n"plant.m" = { dist = "gamma" }\n', "unknown dist 'gamma'"),
    ('[sweep]\n[monte_carlo]\nruns = 3\n[monte_carlo.parameters]\n"plant.m" = { dist = "normal", mean = 1.0 }\n', "needs mean, rel_sd or sd"),
    ('[sweep]\n[monte_carlo]\nruns = 3\n[monte_carlo.parameters]\n"plant.m" = { dist = "uniform", low = 2.0, high = 1.0 }\n', "high (1.0) is below low (2.0)"),
    ('[sweep]\n[monte_carlo]\nruns = 0\n[monte_carlo.parameters]\n"plant.m" = { dist = "uniform", low = 1.0, high = 2.0 }\n', "monte_carlo.runs: expected a positive integer"),
    ("[sweep\n", "spec.toml"),
])
def test_a_bad_spec_is_one_error_naming_what_is_wrong(tmp_path, text, needle):
    with pytest.raises(master.MasterError, match=None) as e:
        specs.load(write(tmp_path, text))
    assert needle in str(e.value)


@pytest.mark.parametrize("text, needle", [
    ('[sweep]\n[grid]\n"plant.mass" = [30.0]\n', 'plant has no parameter named "mass"'),
    ('[sweep]\nparameter_set = "fast"\n[grid]\n"plant.m" = [1.0]\n', 'unknown parameter set "fast"'),
    ('[sweep]\n[grid]\n"wheel.m" = [1.0]\n', 'no component "wheel"'),
    ('[sweep]\nset = ["plant.m=heavy"]\n[grid]\n"plant.c_v" = [1.0]\n', '"heavy" is not a number'),
    ('[sweep]\n[monte_carlo]\nruns = 2\n[monte_carlo.parameters]\n"controller.nope" = { dist = "uniform", low = 1.0, high = 2.0 }\n',
     'controller has no parameter named "nope"'),
])
def test_a_misspelt_name_or_set_is_refused_before_any_run(tmp_path, text, needle):
    s = specs.load(write(tmp_path, text))
    with pytest.raises(master.MasterError) as e:
        specs.check_parameters(s, FMU_DIR)
    assert needle in str(e.value) and str(e.value).startswith(s.path), e.value


def test_the_sweep_command_reports_a_bad_spec_in_one_line_and_writes_nothing(tmp_path):
    bad = write(tmp_path, '[sweep]\n[grid]\n"plant.mass" = [30.0]\n')
    p = subprocess.run([sys.executable, "-m", "wmrharness", "--fmu-dir", FMU_DIR, "sweep", "--spec", bad,
                        "--out", str(tmp_path / "out")], capture_output=True, text=True, env=ENV, cwd=ROOT)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines()[-1].startswith("error: ") and "mass" in p.stderr
    assert not (tmp_path / "out").exists()


# -- the engine -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def package():
    return engine.Package.of(SYSTEM, FMUS)


def test_the_engine_gives_the_metrics_of_the_harness(tmp_path, package):
    e = engine.Engine(package.unpack(str(tmp_path)))
    try:
        a = e.run({"id": 1, "stop": 3.0, "set": ["plant.m=40"]})
        assert a["status"] == "ok" and a["t_end"] == 3.0
        want = metrics.compute(master.run(FMU_DIR, stop=3.0, sets=["plant.m=40"]))
        assert a["metrics"].keys() == want.keys()
        for k, v in want.items():
            # Means differ in the last bits (numpy sums pairwise); everything else is equal.
            assert a["metrics"][k] == (pytest.approx(v, rel=1e-12, abs=1e-15) if k.startswith("bias_") else v), k
    finally:
        e.close()


def test_a_refused_or_diverged_run_is_an_answer_and_the_next_run_starts_clean(tmp_path, package):
    e = engine.Engine(package.unpack(str(tmp_path)))
    try:
        first = e.run({"id": 0, "stop": 1.0})
        refused = e.run({"id": 1, "stop": 1.0, "set": ["plant.m=-1"]})
        assert refused["status"] == "refused" and "`m` = -1 is outside its range" in refused["message"]
        diverged = e.run({"id": 2, "stop": 1.0, "set": ["controller.k11=1e9"]})
        assert diverged["status"] == "discarded" and 0 < diverged["t_end"] < 1.0
        assert "diverged" in diverged["message"]
        bad = e.run({"id": 3, "stop": "long"})
        assert bad["status"] == "invalid" and '"stop" must be a number' in bad["message"]
        # fmi2Reset brought the instances back: the same run gives the same answer.
        again = e.run({"id": 0, "stop": 1.0})
        assert again == first
        # An engine that dies during a run is one crashed run; the next run gets a new engine.
        threading.Timer(0.05, e.proc.kill).start()
        crashed = e.run({"id": 4, "stop": 100.0})
        assert crashed["status"] == "crashed" and "exit status" in crashed["message"]
        assert e.run({"id": 0, "stop": 1.0}) == first
    finally:
        e.close()


def test_a_package_names_its_content():
    a = engine.Package.of(SYSTEM, FMUS)
    b = engine.Package.of(SYSTEM, list(reversed(FMUS)))
    assert a.digest == b.digest and len(a.digest) == 64
    assert engine.Package.of(os.path.join(ROOT, "systems", "wmr_hil_loop.toml"), FMUS).digest != a.digest


# -- whole sweeps -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The grid on a LocalCluster of two workers, batches of one run."""
    d = tmp_path_factory.mktemp("sweep")
    spec = write(d, GRID.format(stop=2.0))
    rows = sweep(spec, str(d / "local"), FMU_DIR, workers=2, batch=1, progress=False).rows
    return spec, rows, (d / "local" / "runs.csv").read_bytes(), d


def test_a_local_sweep_writes_a_row_per_run_failures_included(reference):
    spec, rows, text, d = reference
    assert [r["run"] for r in rows] == list(range(6))
    assert [r["status"] for r in rows] == ["ok", "ok", "refused", "refused", "ok", "ok"]
    assert "`m` = -1 is outside its range" in rows[2]["message"]
    assert rows[0]["max_e_last_5s"] > rows[1]["max_e_last_5s"]  # a larger l2, a smaller tail error
    lines = text.decode().splitlines()
    assert lines[0].startswith("run,plant.m,controller.l2,status,message,t_end,")
    assert len(lines) == 7
    assert (d / "local" / "heatmap.png").stat().st_size > 10_000
    summary = (d / "local" / "summary.md").read_text()
    assert "| ok | 4 |" in summary and "| refused | 2 |" in summary


def test_the_table_does_not_depend_on_workers_or_batch_size(reference, tmp_path):
    spec, _, text, _ = reference
    sweep(spec, str(tmp_path / "one"), FMU_DIR, workers=1, batch=4, progress=False)
    assert (tmp_path / "one" / "runs.csv").read_bytes() == text


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path)
    yield c
    c.close()


def test_a_scheduler_and_two_workers_give_the_same_table(reference, cluster, tmp_path):
    spec, _, text, _ = reference
    sweep(spec, str(tmp_path / "remote"), FMU_DIR, scheduler=cluster.address, batch=2, progress=False)
    assert (tmp_path / "remote" / "runs.csv").read_bytes() == text


def test_a_worker_killed_mid_sweep_loses_no_run(cluster, tmp_path):
    spec = write(tmp_path, GRID.format(stop=2.0).replace('"controller.l2" = [20.0, 50.0]',
                                                        '"controller.l2" = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0]'))
    local = sweep(spec, str(tmp_path / "local"), FMU_DIR, workers=2, batch=3, progress=False).rows
    killed = []

    def kill_one(done, total):
        if not killed and done >= 3:
            cluster.workers[0].send_signal(signal.SIGKILL)
            killed.append(done)

    rows = sweep(spec, str(tmp_path / "remote"), FMU_DIR, scheduler=cluster.address, batch=1, progress=kill_one).rows
    assert killed and killed[0] < len(rows), "the worker was not killed before the end"
    assert cluster.workers[0].wait(timeout=10) == -signal.SIGKILL
    assert len(rows) == 24 and rows == local
    assert (tmp_path / "remote" / "runs.csv").read_bytes() == (tmp_path / "local" / "runs.csv").read_bytes()
