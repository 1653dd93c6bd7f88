"""The master's command line, the console script the package installs: good runs write
everything, bad input writes nothing, and it runs from any folder."""
import json
import os
import subprocess
import sys

import pytest

from conftest import FMU_DIR, ROOT

WMRHARNESS = os.path.join(os.path.dirname(sys.executable), "wmrharness")  # pip install -e .
# A user's environment: nothing of the project on the path, no folder given by a variable.
ENV = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "WMR_FMU_DIR", "WMR_SYSTEMS_DIR", "WMR_COSIM")}


def cli(*args, cwd=ROOT, **env):
    return subprocess.run([WMRHARNESS, *args], capture_output=True, text=True, env={**ENV, **env}, cwd=cwd)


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
        # The plan's checks (wmr-cosim --plan), in the Rust master's words.
        (["--set", "plant.mass=3"], 'plant has no parameter named "mass"'),
        (["--set", "controller.k1=abc"], '"abc" is not a number'),
        (["--set", "controller.observer=1.5"], "not an integer"),
        (["--set", "robot.m=3"], 'no component "robot" (components: plant, controller)'),
        (["--set", "plant.m=-40"], "`m` = -40 is outside its range (0, inf)"),
        (["--set", "controller.gamma1=1.5"], "`gamma1` = 1.5 is outside its range (0, 1]"),
        (["--set", "controller.gamma1=1"], "parameter `gamma1` = 1: must satisfy 0 < value < 1"),
        (["--step", "-0.001"], "positive"),
        (["--step", "1"], "--step 1 is longer than the run (0 to 0.5 s)"),
        (["--config", "fast"], 'unknown parameter set "fast" (one of proposed, ism, hgo, output_error, long_step, pose_noise, recommended)'),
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


def test_the_console_script_runs_from_a_folder_outside_the_checkout(tmp_path):
    system = os.path.join(ROOT, "systems", "wmr_closed_loop.toml")
    r = cli("--fmu-dir", FMU_DIR, "run", "--system", system, "--stop", "0.2", "--no-figures", "--out", "run",
            cwd=tmp_path, WMR_COSIM=os.path.join(ROOT, "target", "release", "wmr-cosim"))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["samples"] == 201
    assert (tmp_path / "run" / "signals.csv").is_file()
    # Without them it says where it looked: the working folder, which has no build.
    r = cli("run", "--stop", "0.2", "--out", "run2", cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip() == f"error: {tmp_path}/target/release/wmr-cosim: no wmr-cosim here (build it with " \
        "cargo build --release -p wmr-cosim, or set WMR_COSIM)", r.stderr
    r = cli("run", "--stop", "0.2", "--out", "run2", cwd=tmp_path, WMR_COSIM=os.path.join(ROOT, "target", "release", "wmr-cosim"))
    assert r.returncode == 2
    assert r.stderr.strip() == f"error: {tmp_path}/systems/wmr_closed_loop.toml: No such file or directory (os error 2)", r.stderr
    assert not (tmp_path / "run2").exists()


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
