"""The Rust master wmr-cosim (target/release, built by scripts/test) against the fmpy master."""
import json
import os
import subprocess
import sys

import pytest

from conftest import FMU_DIR, ROOT

BIN = os.path.join(ROOT, "target", "release", "wmr-cosim")
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


@pytest.fixture(scope="module", autouse=True)
def built():
    if not os.path.isfile(BIN):
        pytest.fail(f"{BIN} is missing: cargo build --release -p wmr-cosim (scripts/test does)")


def rust(*args):
    return subprocess.run([BIN, "--fmu-dir", FMU_DIR, *args], capture_output=True, text=True, cwd=ROOT)


def fmpy_master(*args):
    return subprocess.run([sys.executable, "-m", "wmrharness", "--fmu-dir", FMU_DIR, "run", "--no-figures", *args], capture_output=True, text=True, env=ENV, cwd=ROOT)


def test_both_masters_start_at_the_systems_start_time(tmp_path):
    """A system whose experiment starts at 2 s: the same points from 2 s, the same bits."""
    text = open(os.path.join(ROOT, "systems", "wmr_closed_loop.toml")).read()
    assert "\nstart = 0.0\n" in text
    system = tmp_path / "late.toml"
    system.write_text(text.replace("\nstart = 0.0\n", "\nstart = 2.0\n"))
    r, p = tmp_path / "rust", tmp_path / "py"
    args = ["--system", str(system), "--stop", "3", "--config", "ism"]
    a = rust(*args, "--out", str(r))
    assert a.returncode == 0, a.stderr
    b = fmpy_master(*args, "--out", str(p))
    assert b.returncode == 0, b.stderr
    rows = (r / "signals.csv").read_text().splitlines()
    assert rows[1].startswith("2.0,") and rows[-1].startswith("3.0,") and len(rows) == 1002, rows[-1]
    assert (r / "signals.csv").read_bytes() == (p / "signals.csv").read_bytes()
    # A stop time before the start is refused by both, in the same words.
    for run in (rust, fmpy_master):
        bad = run("--system", str(system), "--stop", "1", "--out", str(tmp_path / "bad"))
        assert bad.returncode == 2 and "the stop time must be a number after the start time 2" in bad.stderr, bad.stderr


@pytest.mark.parametrize("args", [["--stop", "20"], ["--stop", "4", "--config", "ism", "--set", "plant.m=40", "--set", "controller.k1=1.5"], ["--stop", "3", "--config", "hgo", "--step", "5e-4"]])
def test_rust_master_equals_fmpy_master_to_the_last_bit(tmp_path, args):
    r, p = tmp_path / "rust", tmp_path / "py"
    a = rust(*args, "--out", str(r))
    assert a.returncode == 0, a.stderr
    b = fmpy_master(*args, "--out", str(p))
    assert b.returncode == 0, b.stderr
    # The same signals, written as the same text.
    assert (r / "signals.csv").read_bytes() == (p / "signals.csv").read_bytes()
    mr, mp = json.loads((r / "metrics.json").read_text()), json.loads((p / "metrics.json").read_text())
    assert mr.keys() == mp.keys()
    for k in mr:
        if k.startswith("bias_"):
            # Means: numpy sums pairwise, Rust in order; they differ in the last bits only.
            assert mr[k] == pytest.approx(mp[k], rel=1e-12, abs=1e-15), k
        else:
            assert mr[k] == mp[k], k


@pytest.mark.parametrize("args, needle", [(["--set", "plant.mass=3"], '"mass"'), (["--step", "-1"], "positive"), (["--config", "fast"], "unknown parameter set"), (["--bogus"], "unknown option"), (["--set", "plant.m=-40"], "`m` = -40 is outside its range (0, inf)"), (["--set", "controller.gamma1=1"], "parameter `gamma1` = 1: must satisfy 0 < value < 1"), (["--set", "controller.gamma1=1.5"], "`gamma1` = 1.5 is outside its range (0, 1]"), (["--step", "1", "--stop", "0.5"], "--step 1 is longer than the run (0 to 0.5 s)")])
def test_rust_master_bad_input_is_named_exit_2_and_nothing_written(tmp_path, args, needle):
    out = tmp_path / "run"
    r = rust("--stop", "0.5", "--out", str(out), *args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], r.stderr
    assert not out.exists() and os.listdir(tmp_path) == []


@pytest.mark.parametrize("parameter_set", ["proposed", "ism", "hgo"])
def test_rust_master_runs_the_ssp_as_it_runs_the_system_description(tmp_path, parameter_set):
    ssp = os.path.join(FMU_DIR, "wmr_closed_loop.ssp")
    a = rust("--stop", "2", "--config", parameter_set, "--out", str(tmp_path / "toml"))
    b = rust("--stop", "2", "--ssp", ssp, "--parameter-set", parameter_set, "--out", str(tmp_path / "ssp"))
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    assert (tmp_path / "toml" / "signals.csv").read_bytes() == (tmp_path / "ssp" / "signals.csv").read_bytes()


def test_rust_master_applies_component_level_bindings_of_an_ssp(tmp_path):
    # SSP 1.0 binds a parameter set at system level (names COMPONENT.VARIABLE, as shipped) or
    # inside a Component (the component's own names); the same values either way.
    import zipfile

    src, dst = os.path.join(FMU_DIR, "wmr_closed_loop.ssp"), tmp_path / "component-level.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                text = data.decode()
                tag = '<ssd:Component name="controller" type="application/x-fmu-sharedlibrary" source="resources/wmr_controller.fmu">'
                assert tag in text
                text = text.replace(tag, tag + '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/ism_of_controller.ssv"/></ssd:ParameterBindings>')
                data = text.encode()
            zout.writestr(item.filename, data, zipfile.ZIP_DEFLATED)
        ism = zin.read("resources/ism.ssv").decode()
        zout.writestr("resources/ism_of_controller.ssv",
                      ism.replace('name="ism"', 'name="ism_at_component_level"').replace('"controller.sliding_surface"', '"sliding_surface"'))
    a = rust("--stop", "2", "--config", "ism", "--out", str(tmp_path / "toml"))
    b = rust("--stop", "2", "--ssp", str(dst), "--parameter-set", "ism_at_component_level", "--out", str(tmp_path / "ssp"))
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    assert (tmp_path / "toml" / "signals.csv").read_bytes() == (tmp_path / "ssp" / "signals.csv").read_bytes()


@pytest.mark.parametrize("parameter_set", ["proposed", "hgo"])
def test_the_baseline_and_the_avx2_rule_pass_give_the_same_signals(tmp_path, parameter_set):
    # WMR_SIMD=baseline makes the controller take its baseline (SSE2) path; without it, an AVX2
    # host takes the AVX2 path. The FMUs' signals must not depend on the host.
    runs = {}
    for path, env in (("detected", {}), ("baseline", {"WMR_SIMD": "baseline"})):
        out = tmp_path / path
        r = subprocess.run([BIN, "--fmu-dir", FMU_DIR, "--stop", "5", "--config", parameter_set, "--out", str(out)],
                           capture_output=True, text=True, cwd=ROOT, env=dict(os.environ, **env))
        assert r.returncode == 0, r.stderr
        runs[path] = (out / "signals.csv").read_bytes()
    assert runs["detected"] == runs["baseline"]


@pytest.mark.parametrize("step", ["5e-3", "1e-2"])
def test_the_long_step_set_does_not_chatter_at_5_and_10_ms(tmp_path, step):
    # Parameter set long_step (s0 = 0.05, not in the paper): the largest voltage jump per step
    # after 1 s below 0.01 V and max |e_i| over the last 5 s at most 0.03, where the paper's
    # law jumps by volts (1.35 V at 5 ms, 2.0 V at 10 ms).
    runs = {}
    for config in ("proposed", "long_step"):
        r = rust("--stop", "20", "--step", step, "--config", config, "--out", str(tmp_path / config))
        assert r.returncode == 0, r.stderr
        runs[config] = json.loads((tmp_path / config / "metrics.json").read_text())
    m = runs["long_step"]
    assert m["max_u_jump_after_1s"] < 0.01 and m["max_e_last_5s"] <= 0.03, m
    assert runs["proposed"]["max_u_jump_after_1s"] > 1.0, runs["proposed"]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_pose_noise_set_keeps_the_voltages_calm_under_1_mm_noise(tmp_path, seed):
    # The bench loop (plant -> sensor -> controller) with 1 mm / 1 mrad white noise at 1 ms, the
    # controller settings of parameter set pose_noise (prefilter, s0; not in the paper) against
    # the paper's: the largest voltage jump per step after 1 s at most 0.5 V and max |e_i| over
    # the last 5 s at most 0.03, where the paper's controller jumps by volts (9.3 V).
    from wmrharness.system import System

    hil = os.path.join(ROOT, "systems", "wmr_hil_loop.toml")
    noise = ["--set", "sensor.sigma_xy=1e-3", "--set", "sensor.sigma_phi=1e-3", "--set", f"sensor.seed={seed}"]
    runs = {}
    for config, items in (("paper", []), ("pose_noise", System.load().items("pose_noise"))):
        sets = [a for item in items for a in ("--set", item)]
        r = rust("--system", hil, "--config", "bench_ideal", *noise, *sets, "--out", str(tmp_path / config))
        assert r.returncode == 0, r.stderr
        runs[config] = json.loads((tmp_path / config / "metrics.json").read_text())
    m = runs["pose_noise"]
    assert m["max_u_jump_after_1s"] <= 0.5 and m["max_e_last_5s"] <= 0.03, m
    assert runs["paper"]["max_u_jump_after_1s"] > 5.0, runs["paper"]


def test_rust_master_refuses_an_unknown_parameter_set_of_an_ssp(tmp_path):
    ssp = os.path.join(FMU_DIR, "wmr_closed_loop.ssp")
    r = rust("--ssp", ssp, "--parameter-set", "fast", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "unknown parameter set \"fast\" (one of hgo, ism, long_step, output_error, pose_noise, proposed, recommended)" in r.stderr, r.stderr


def test_realtime_pacing_keeps_to_the_wall_clock_without_drift(tmp_path):
    # A benchmark would time it; the test checks only that the deadlines are absolute: 2 s of
    # simulated time take 2 s of wall time within 2 %, whatever the machine's load.
    import re

    r = rust("--stop", "2", "--realtime", "--out", str(tmp_path / "rt"))
    assert r.returncode == 0, r.stderr
    m = re.search(r"real time x1: (\d+) points, (\d+) deadline misses.*?([0-9.]+) s simulated in ([0-9.]+) s of wall time", r.stderr)
    assert m, r.stderr
    points, simulated, wall = int(m.group(1)), float(m.group(3)), float(m.group(4))
    assert points == 2001 and simulated == pytest.approx(2.0)
    assert abs(wall - simulated) < 0.02 * simulated, r.stderr
