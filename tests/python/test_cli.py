"""The master's command line: good runs write everything, bad input writes nothing."""
import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT

ENV = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "scripts"))


def cli(*args):
    return subprocess.run([sys.executable, "-m", "wmrharness", *args], capture_output=True, text=True, env=ENV, cwd=ROOT)


def test_run_writes_csv_metrics_and_figures(tmp_path):
    out = tmp_path / "run"
    r = cli("run", "--stop", "1", "--config", "ism", "--set", "controller.k1=1.5", "--out", str(out))
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["samples"] == 1001 and m["all_finite"]
    header = (out / "signals.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["time", "x", "y", "phi"] and "controller.u1" in header
    assert (out / "fig08_trajectory.png").stat().st_size > 1000


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--set", "plant.mass=3"], "'mass'"),
        (["--set", "controller.k1=abc"], "'abc' is not a number"),
        (["--set", "controller.observer=1.5"], "not an integer"),
        (["--set", "robot.m=3"], "no component 'robot'"),
        (["--set", "plant.m=-40"], "`m` = -40 is outside its range (0, inf)"),
        (["--set", "controller.gamma1=1.5"], "`gamma1` = 1.5 is outside its range (0, 1]"),
        (["--set", "controller.gamma1=1"], "parameter `gamma1` = 1: must satisfy 0 < value < 1"),
        (["--step", "-0.001"], "positive"),
        (["--step", "1"], "--step 1.0 is longer than the run (0 to 0.5 s)"),
        (["--config", "fast"], "unknown parameter set 'fast' (one of proposed, ism, hgo, output_error, long_step, pose_noise)"),
    ],
)
def test_bad_input_is_named_exit_2_and_nothing_written(tmp_path, args, needle):
    out = tmp_path / "run"
    r = cli("run", "--stop", "0.5", "--out", str(out), *args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], r.stderr
    assert not out.exists()
    assert os.listdir(tmp_path) == []


def test_an_out_folder_that_cannot_be_written_is_named_before_the_run():
    r = cli("run", "--out", "/proc/wmr-run")
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stderr.strip() == "error: --out /proc/wmr-run: cannot write there (No such file or directory)", r.stderr
    assert r.stdout == ""


def test_the_interface_page_is_generated_from_the_built_fmus():
    from conftest import FMU_DIR
    from wmrharness.interface import tables

    page = open(os.path.join(ROOT, "docs", "interface.md")).read()
    assert tables(FMU_DIR) in page, "docs/interface.md is stale: paste `python -m wmrharness interface` into it"
