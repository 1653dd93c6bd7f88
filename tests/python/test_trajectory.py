"""The controller on any path: wmr_reference.fmu feeding the controller's reference inputs
(reference = 2) in systems/wmr_trajectory_loop.toml, through the fmpy master, the Rust master,
libcosim and fmpy alone."""
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
from fmpy.fmi1 import FMICallException
import pytest
from fmpy import simulate_fmu

from conftest import FMU_DIR, REFERENCE, ROOT, TRAJECTORY
from wmrharness import master, metrics
from wmrharness.studies.tools import libcosim_run
from wmrharness.studies.trajectories import OPTIONS
from wmrharness.system import System

BIN = os.path.join(ROOT, "target", "release", "wmr-cosim")
SETS = list(System.load(TRAJECTORY).parameter_sets)
PATHS = [n for n in SETS if n not in OPTIONS]  # the paths; the options are on the circle


def bits(a):
    return np.asarray(a, dtype=float).view(np.uint64)


def rust(tmp_path, *args):
    out = tmp_path / "run"
    r = subprocess.run([BIN, "--fmu-dir", FMU_DIR, "--system", TRAJECTORY, "--out", str(out), *args],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    with open(out / "signals.csv", newline="") as f:
        rows = list(csv.reader(f))
    cols = np.array([[float(x) for x in r] for r in rows[1:]]).T
    return dict(zip(rows[0], cols)), (out / "signals.csv").read_bytes()


def test_the_circle_through_the_reference_fmu_is_section_v_to_the_bit():
    loop = master.run(FMU_DIR, stop=4.0, parameter_set="circle", system=TRAJECTORY)
    paper = master.run(FMU_DIR, stop=4.0, parameter_set="proposed")
    assert set(loop.signals) - set(paper.signals) == {f"reference.{n}" for n in ["x_r", "y_r", "phi_r", "v_r", "omega_r"]}
    for name, values in paper.signals.items():
        assert np.array_equal(bits(loop[name]), bits(values)), name
    # The reference robot shows the controller's own reference.
    assert np.array_equal(bits(loop["reference.x_r"]), bits(paper["controller.x_r"]))


def test_both_masters_give_the_same_bits_on_a_snake(tmp_path):
    _, text = rust(tmp_path, "--config", "snake", "--stop", "3")
    py = tmp_path / "py"
    r = subprocess.run([sys.executable, "-m", "wmrharness", "--fmu-dir", FMU_DIR, "run", "--system", TRAJECTORY, "--config", "snake",
                        "--stop", "3", "--no-figures", "--out", str(py)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert (py / "signals.csv").read_bytes() == text


def test_a_jacobi_master_changes_only_the_controllers_echo_of_its_reference(tmp_path):
    gs, _ = rust(tmp_path, "--config", "figure_eight", "--stop", "6")
    jac, _ = rust(tmp_path, "--config", "figure_eight", "--stop", "6", "--scheme", "jacobi")
    differ = sorted(n for n in gs if not np.array_equal(bits(gs[n]), bits(jac[n])))
    assert differ == ["controller.phi_r", "controller.x_r", "controller.y_r"], differ
    # The echo shows, in Jacobi order, the reference inputs of the point before.
    assert np.array_equal(bits(jac["controller.x_r"][1:]), bits(gs["reference.x_r"][:-1]))


@pytest.mark.parametrize("profile, extra", [(2, {"omega_0": 0.2, "omega_a": 0.8, "T_omega": 12.0}),
                                            (3, {"v_0": 0.25, "v_a": 0.3, "T_v": 8.0, "omega_0": 0.6})])
def test_the_reference_robot_satisfies_13_whatever_the_step(profile, extra):
    params = {"profile": profile, **extra}
    runs = {h: simulate_fmu(REFERENCE, stop_time=6.3, step_size=h, output_interval=h, start_values=params,
                            output=["x_r", "y_r", "phi_r", "v_r", "omega_r"]) for h in (1e-3, 7e-3)}
    fine, coarse = runs[1e-3], runs[7e-3]
    # The same bits at the common instants, whatever the communication step.
    for name in ["x_r", "y_r", "phi_r"]:
        assert np.array_equal(bits(fine[name][::7][: len(coarse)]), bits(coarse[name])), name
    # (13): central differences of the pose against v_r, omega_r, to O(h^2).
    t, h, d = fine["time"], 1e-3, 0.3
    x, y, phi, v, w = (fine[n] for n in ["x_r", "y_r", "phi_r", "v_r", "omega_r"])
    dx, dy, dphi = ((a[2:] - a[:-2]) / (2 * h) for a in (x, y, phi))
    s, c = np.sin(phi[1:-1]), np.cos(phi[1:-1])
    assert np.max(np.abs(dx - (v[1:-1] * c - w[1:-1] * d * s))) < 1e-6
    assert np.max(np.abs(dy - (v[1:-1] * s + w[1:-1] * d * c))) < 1e-6
    assert np.max(np.abs(dphi - w[1:-1])) < 1e-6
    assert len(t) == 6301


def test_the_paths_are_tracked_as_measured(tmp_path):
    """20 s at 1 ms with the paper's gains (the table of docs/trajectories.md): every path but
    the snake ends inside the paper's bound; the snake's turn rate changes too fast for it."""
    results = {}
    for name in PATHS:
        r = subprocess.run([BIN, "--fmu-dir", FMU_DIR, "--system", TRAJECTORY, "--config", name,
                            "--out", str(tmp_path / name)], capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 0, r.stderr
        results[name] = json.loads((tmp_path / name / "metrics.json").read_text())
    bound = metrics.PAPER_E_BOUND
    for name, m in results.items():
        assert m["all_finite"], name
        assert (m["max_e_last_5s"] > bound) == (name == "snake"), (name, m["max_e_last_5s"])
    assert abs(results["snake"]["max_e_last_5s"] / 0.0281 - 1) < 0.02
    assert abs(results["figure_eight"]["max_e_last_5s"] / 0.0163 - 1) < 0.02
    # Off the circle the voltages jump by most of a volt in one step (the sign terms of (32)).
    assert all(results[n]["max_u_jump_after_1s"] > 0.5 for n in PATHS if n != "circle")
    assert results["circle"]["max_u_jump_after_1s"] < 1e-3


def test_the_calm_option_tracks_every_path_and_calms_the_voltages(tmp_path):
    """docs/paper-notes.md, 'Calm voltages on any path': with the items of the set `calm`, every
    path ends inside the paper's bound with no voltage jump over 0.05 V per step after 1 s."""
    calm = System.load(TRAJECTORY).items("calm")
    for name in PATHS:
        r = subprocess.run([BIN, "--fmu-dir", FMU_DIR, "--system", TRAJECTORY, "--config", name,
                            *[a for item in calm for a in ("--set", item)], "--out", str(tmp_path / name)],
                           capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 0, r.stderr
        m = json.loads((tmp_path / name / "metrics.json").read_text())
        assert m["max_e_last_5s"] < 0.01, (name, m["max_e_last_5s"])
        assert m["max_u_jump_after_1s"] <= 0.05, (name, m["max_u_jump_after_1s"])


def test_the_voltages_jump_where_a_sliding_variable_crosses_zero(tmp_path):
    """The bursts of the voltages off the circle are the sign term of (32): on the snake, while
    omega_r passes through 0 (4.5 to 5.5 s), s2 flips sign again and again and s1 never does,
    and the jumps over 0.1 V fall within a step of one where s2 flipped (422 jumps, all but one
    here)."""
    run, _ = rust(tmp_path, "--config", "snake", "--stop", "6")
    t, s1, s2 = run["time"], run["controller.s1"], run["controller.s2"]
    jump = np.maximum(np.abs(np.diff(run["controller.u1"])), np.abs(np.diff(run["controller.u2"])))
    window = (t[1:] >= 4.5) & (t[1:] < 5.5)
    flip1, flip2 = np.diff(np.sign(s1)) != 0, np.diff(np.sign(s2)) != 0
    assert flip2[window].sum() > 100 and flip1[window].sum() == 0
    big = window & (jump > 0.1)
    near = flip2 | np.roll(flip2, 1) | np.roll(flip2, -1)
    assert big.sum() > 100 and near[big].mean() > 0.99, (big.sum(), near[big].mean())


def test_libcosim_runs_the_trajectory_ssp_as_the_masters_do():
    res = libcosim_run(FMU_DIR, system="wmr_trajectory_loop", parameter_set="stop_and_go", stop=20.0)
    m = metrics.compute(res)
    want = metrics.compute(master.run(FMU_DIR, stop=20.0, parameter_set="stop_and_go", system=TRAJECTORY))
    # libcosim steps every FMU, then exchanges (Jacobi): the same loop, measured from 1 ms on.
    # Its clock counts integer nanoseconds: at 9 ms its time differs from 9 x 1e-3 in the last
    # bit, the reference pose by 2e-19 m, and the switching terms of (32) grow that to 2e-3 m/s
    # in v and 1e-5 (relative) in the metric.
    assert abs(m["max_e_last_5s"] / want["max_e_last_5s"] - 1) < 1e-3, (m, want)
    assert "reference.v_r" in res.signals and np.min(res["reference.v_r"]) < 1e-3


def test_a_non_finite_reference_input_is_refused_and_changes_nothing():
    from units import Unit

    u = Unit(os.path.join(FMU_DIR, "wmr_controller.fmu"), "nan-reference")
    u.set("reference", 2)
    u.fmu.exitInitializationMode()
    before = u.get(u.outputs())
    for bad in (math.nan, math.inf):
        with pytest.raises(FMICallException):
            u.set("x_ref", bad)
        assert np.array_equal(bits(u.get(u.outputs())), bits(before))
        assert u.get(["x_ref"]) == [0.0]
    u.close()


def test_the_trajectories_study_runs_in_its_quick_mode(tmp_path):
    from wmrharness.studies import trajectories

    measured = trajectories.run_study(FMU_DIR, str(tmp_path / "tr"), stop=3.0, sets=["circle", "snake"])
    assert sorted(measured) == [(p, law) for p in ("circle", "snake") for law in ("calm", "paper", "recommended")]
    text = (tmp_path / "tr" / "TRAJECTORIES.md").read_text()
    assert text.count("\n| `") == 6 and "3 s at a communication step of 1 ms" in text
    assert (tmp_path / "tr" / "snake-calm.png").stat().st_size > 10_000


def test_a_table_from_the_fmus_resources_runs_in_both_masters_and_both_versions(tmp_path):
    _, text = rust(tmp_path, "--config", "speed_table", "--stop", "8")
    shipped = os.path.join(ROOT, "fmu-reference", "resources", "speed_table.csv")
    py = tmp_path / "py"
    r = subprocess.run([sys.executable, "-m", "wmrharness", "--fmu-dir", FMU_DIR, "run", "--reference", shipped,
                        "--stop", "8", "--no-figures", "--out", str(py)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert (py / "signals.csv").read_bytes() == text
    # FMI 3.0 finds the table through resourcePath as FMI 2.0 does through the file: URI.
    outs = ["x_r", "y_r", "phi_r", "v_r", "omega_r"]
    runs = [simulate_fmu(p, stop_time=8.0, step_size=1e-3, output_interval=1e-3, start_values={"profile": 4},
                         output=outs) for p in (REFERENCE, os.path.join(FMU_DIR, "fmi3", "wmr_reference.fmu"))]
    for n in outs:
        assert np.array_equal(bits(runs[0][n]), bits(runs[1][n])), n
    assert np.max(runs[0]["v_r"]) == 0.4 and np.max(runs[0]["omega_r"]) == 0.8


def test_the_waypoint_lap_passes_every_waypoint_with_a_continuous_turn_rate():
    res = master.run(FMU_DIR, stop=20.0, parameter_set="waypoints_example", system=TRAJECTORY)
    d = 0.3
    phi = res["reference.phi_r"]
    px = res["reference.x_r"] - d * np.cos(phi)
    py = res["reference.y_r"] - d * np.sin(phi)
    with open(os.path.join(ROOT, "fmu-reference", "resources", "aisle_lap.csv")) as f:
        points = [tuple(map(float, r)) for r in csv.reader(line for line in f if line[0] not in "#x")]
    for x, y in points:
        assert np.min(np.hypot(px - x, py - y)) < 1e-3, (x, y)
    # From rest to rest within the 20 s, once around (2 pi of heading), omega_r without jumps.
    v, w = res["reference.v_r"], res["reference.omega_r"]
    assert v[0] == 0.0 and v[-1] == 0.0 and np.max(v) == 0.5
    assert abs(phi[-1] - phi[0] - 2 * math.pi) < 1e-9
    assert np.max(np.abs(np.diff(w))) < 2e-3
    m = metrics.compute(res)
    assert m["max_e_last_5s"] < metrics.PAPER_E_BOUND, m


# How each file of the reference robot is given: its parameter set, its parameter, and settings
# that let the path's own checks speak (the waypoints' turn rate check needs a fast robot).
FILES = {
    "table": ("speed_table", []),
    "waypoints": ("waypoints_example", ["reference.v_cruise=2.0", "reference.a_max=5.0", "reference.omega_max=1.0"]),
}


@pytest.mark.parametrize("kind, text, words", [
    ("table", None, "cannot read"),
    ("table", "t, v_r, omega_r\n0, 0, 0\n", "1 rows, a table needs at least two"),
    ("table", "0, 0, 0\n1, nan, 0\n", "line 2: NaN is not a finite number"),
    ("table", "0, 0, 0\n2, 0.1, 0\n1, 0.2, 0\n", "line 3: t = 1 does not increase"),
    ("table", "0, 0, 0\n1, 0.1, 9\n", "line 2: |omega_r| = 9 rad/s exceeds omega_max = 5 rad/s"),
    ("waypoints", None, "cannot read"),
    ("waypoints", "x, y\n0, 0\n", "1 waypoints, a path needs at least two"),
    ("waypoints", "0, 0\n0, 0.0005\n", "line 2: the waypoint is 0.0005 m from the one before, less than 1 mm"),
    ("waypoints", "0, 0\n1, nan\n", "line 2: NaN is not a finite number"),
    ("waypoints", "0, 0\n1, 0\n1.05, 0.05\n1.05, 1\n", "beyond omega_max = 1 rad/s (spread the waypoints or lower v_cruise)"),
])
def test_a_bad_file_is_refused_at_initialisation_naming_file_line_and_rule(tmp_path, kind, text, words):
    path = tmp_path / "bad.csv"
    if text is not None:
        path.write_text(text)
    parameter_set, extra = FILES[kind]
    with pytest.raises(master.MasterError) as e:
        master.run(FMU_DIR, stop=0.1, parameter_set=parameter_set, system=TRAJECTORY,
                   sets=[f"reference.{kind}={path}", *extra])
    assert "reference:" in str(e.value) and words in str(e.value) and str(path) in str(e.value), e.value


def test_the_reference_option_runs_waypoints_and_tables_and_names_a_file_of_neither(tmp_path):
    def cli(reference, out):
        return subprocess.run([sys.executable, "-m", "wmrharness", "--fmu-dir", FMU_DIR, "run", "--reference", reference,
                               "--stop", "2", "--no-figures", "--out", str(tmp_path / out)],
                              capture_output=True, text=True, cwd=ROOT)
    lap = os.path.join(ROOT, "fmu-reference", "resources", "aisle_lap.csv")
    assert cli(lap, "lap").returncode == 0
    _, text = rust(tmp_path, "--config", "waypoints_example", "--stop", "2")
    assert (tmp_path / "lap" / "signals.csv").read_bytes() == text
    odd = tmp_path / "odd.csv"
    odd.write_text("a, b, c, d\n1, 2, 3, 4\n")
    r = cli(str(odd), "odd")
    assert r.returncode == 2 and "no row of two numbers (waypoints x, y) or three" in r.stderr, r.stderr


def test_the_trajectory_system_files_are_valid_and_libcosim_runs_the_osp_structure():
    import zipfile

    import fmpy.ssp
    from lxml import etree

    schema = etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.ssp.__file__), "schema", "SystemStructureDescription.xsd"))
    for name, fmus in (("wmr_trajectory_loop", 3), ("wmr_trajectory_hil_loop", 4)):
        z = zipfile.ZipFile(os.path.join(FMU_DIR, f"{name}.ssp"))
        assert schema.validate(etree.fromstring(z.read("SystemStructure.ssd"))), (name, schema.error_log)
        names = z.namelist()
        assert "resources/wmr_reference.fmu" in names and sum(n.endswith(".fmu") for n in names) == fmus, names
    assert "resources/waypoints_example.ssv" in zipfile.ZipFile(os.path.join(FMU_DIR, "wmr_trajectory_loop.ssp")).namelist()
    # The OSP structure carries the first set (circle): section V through the reference FMU.
    m = metrics.compute(libcosim_run(FMU_DIR, system="wmr_trajectory_loop", source="osp", stop=20.0))
    assert abs(m["max_e_last_5s"] / 0.0194 - 1) < 0.02, m


@pytest.mark.parametrize("name", ["snake", "speed_table", "waypoints_example"])
def test_fmpy_simulate_ssp_runs_the_trajectory_loop_with_the_fmus_resources(tmp_path, name):
    import zipfile

    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv

    ssp = os.path.join(FMU_DIR, "wmr_trajectory_loop.ssp")
    with zipfile.ZipFile(ssp) as z:
        (tmp_path / "set.ssv").write_bytes(z.read(f"resources/{name}.ssv"))
    res = simulate_ssp(ssp, stop_time=1.0, step_size=1e-3, parameter_set=read_ssv(str(tmp_path / "set.ssv")))
    assert len(res) >= 999 and all(np.all(np.isfinite(res[c].astype(float))) for c in res.dtype.names)
    # The table and the waypoints are read from the reference FMU's resources: both start from rest
    # (fmpy records from the first step on).
    v = res["reference.v_r"]
    assert (v[0] < 1e-3 and v[-1] > 0.1) if name != "snake" else np.all(v == 0.5), v[[0, -1]]
