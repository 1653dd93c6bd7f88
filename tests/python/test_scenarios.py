"""Scenario files in the OSP/libcosim format (scenarios/), played by `wmr-cosim --scenario`:
each shipped scenario's numbers as measured (docs/bench.md), the same file in libcosim's
scenario manager over the SSP files and the OSP system structure, both schemes and a paced run
alike, and every refusal of a bad file before the run starts, one line naming the file, the
event and the reason."""
import csv
import json
import os
import subprocess

import numpy as np
import pytest

from conftest import FMU_DIR, ROOT
from wmrharness.studies.tools import libcosim_run

BIN = os.path.join(ROOT, "target", "release", "wmr-cosim")
SCENARIOS = os.path.join(ROOT, "scenarios")
HIL = os.path.join(ROOT, "systems", "wmr_hil_loop.toml")
# (file, system, parameter set, first event time)
SHIPPED = [
    ("payload.json", "wmr_closed_loop", None, 8.0),
    ("push.json", "wmr_closed_loop", None, 10.0),
    ("sensor_fault.yml", "wmr_hil_loop", "bench_ideal", 10.0),
]


def wmr_cosim(out, *args, check=True):
    r = subprocess.run([BIN, "--fmu-dir", FMU_DIR, "--out", str(out), *args], capture_output=True, text=True)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def system_args(system, parameter_set):
    if system == "wmr_closed_loop":
        return []
    return ["--system", os.path.join(ROOT, "systems", f"{system}.toml"), "--config", parameter_set]


def signals(out):
    with open(os.path.join(out, "signals.csv")) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def played(tmp_path, name, system, parameter_set, *args):
    out = tmp_path / name.split(".")[0]
    wmr_cosim(out, *system_args(system, parameter_set), "--scenario", os.path.join(SCENARIOS, name), *args)
    return out, json.loads((out / "scenario.json").read_text())


def test_each_shipped_scenario_measures_as_docs_bench_says(tmp_path):
    # (event time, peak max|e_i|, back within the paper's bound after [s], peak |u| [V]), as
    # docs/bench.md gives them (4 significant digits; 1 ms for the time back).
    expected = {
        "payload.json": [(8.0, 2.126e-2, 0.0, 1.56)],
        "push.json": [(10.0, 7.013e-2, None, 7.10), (10.2, 8.662e-2, 3.987, 7.11)],
        "sensor_fault.yml": [(10.0, 2.368e-2, 0.0, 4.76), (12.0, 2.393e-2, 0.0, 5.97), (14.0, 1.956e-2, 0.0, 4.82)],
    }
    for name, system, parameter_set, _ in SHIPPED:
        _, report = played(tmp_path, name, system, parameter_set)
        assert report["e_bound"] == 2.402e-2
        got = [(e["time"], e["peak_e"], e["back_in_bound_after"], e["peak_u"]) for e in report["events"]]
        assert len(got) == len(expected[name]), (name, got)
        for (t, pe, back, pu), (t0, pe0, back0, pu0) in zip(got, expected[name]):
            assert t == t0 and pe == pytest.approx(pe0, rel=5e-4), (name, got)
            assert pu == pytest.approx(pu0, abs=5e-3), (name, got)
            assert (back is None) == (back0 is None) and (back0 is None or abs(back - back0) < 1.5e-3), (name, got)


def test_a_scenario_plays_alike_in_both_schemes_and_paced(tmp_path):
    # Under the default output timing every master order gives the same bits: so does a
    # scenario, acting at the communication points, and so does a run paced in real time.
    name = os.path.join(SCENARIOS, "push.json")
    runs = {}
    for label, args in [("gs", []), ("jacobi", ["--scheme", "jacobi"]), ("paced", ["--realtime", "--speed", "50"])]:
        out = tmp_path / label
        wmr_cosim(out, "--stop", "11", "--scenario", name, *args)
        runs[label] = (out / "signals.csv").read_bytes()
    assert runs["gs"] == runs["jacobi"] == runs["paced"]
    plain = tmp_path / "plain"
    wmr_cosim(plain, "--stop", "11")
    pushed, calm = signals(tmp_path / "gs"), signals(plain)
    moved = np.flatnonzero(pushed["x"] != calm["x"])
    # The push acts on the step from 10 s: the pose of 10.001 s is the first it moves.
    assert pushed["time"][moved[0]] == pytest.approx(10.001)


@pytest.mark.parametrize("name,system,parameter_set,first", SHIPPED)
def test_libcosim_plays_the_same_file_alike(tmp_path, name, system, parameter_set, first):
    path = os.path.join(SCENARIOS, name)
    stop = 15.0
    theirs = libcosim_run(FMU_DIR, system=system, parameter_set=parameter_set, stop=stop, scenario=path)
    theirs0 = libcosim_run(FMU_DIR, system=system, parameter_set=parameter_set, stop=stop)
    args = system_args(system, parameter_set) + ["--stop", str(stop), "--scheme", "jacobi"]
    wmr_cosim(tmp_path / "s", *args, "--scenario", path)
    wmr_cosim(tmp_path / "n", *args)
    # libcosim records the points after the start.
    ours, ours0 = ({k: v[1:] for k, v in signals(tmp_path / d).items()} for d in ("s", "n"))
    t = theirs.t
    # The first point the scenario moves is the same in both masters.
    first_theirs = t[np.argmax(theirs.signals["x"] != theirs0.signals["x"])]
    first_ours = t[np.argmax(ours["x"] != ours0["x"])]
    assert first_theirs == first_ours and first < first_theirs < first + 0.005
    rel = lambda a, b, w: max(np.abs(a[k][w] - b[k][w]).max() / max(np.abs(b[k][w]).max(), 1e-12) for k in b)
    window = (t >= first) & (t < first + 0.1)
    assert rel(ours, theirs.signals, window) < 1e-9
    if system == "wmr_closed_loop":
        # The OSP system structure of the same loop plays it to the same bits as the SSP.
        osp = libcosim_run(FMU_DIR, system=system, source="osp", stop=stop, scenario=path)
        assert all(np.array_equal(osp.signals[k], theirs.signals[k]) for k in theirs.signals)
    everywhere = np.ones_like(t, dtype=bool)
    if name != "payload.json":
        # As close as without a scenario: the masters' clocks differ in the last bit (libcosim
        # counts integer nanoseconds), nothing else.
        assert rel(ours, theirs.signals, everywhere) < 1e-8
        assert rel(ours0, theirs0.signals, everywhere) < 1e-8


BAD = [
    # (file name, text, what the one line must contain)
    ("unknown_model.json", {"events": [{"time": 1, "model": "robot", "variable": "m", "action": "override", "value": 1}], "end": 2},
     'event 1 (time 1): unknown model "robot" (the system "wmr_closed_loop" has plant, controller)'),
    ("unknown_variable.json", {"events": [{"time": 1, "model": "plant", "variable": "mass", "action": "override", "value": 1}], "end": 2},
     'plant has no variable "mass"'),
    ("fixed.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": 1, "variable": "R", "value": 1}], "end": 2},
     "plant.R is a fixed parameter"),
    ("output.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": 1, "variable": "x", "value": 1}], "end": 2},
     "plant.x is an output"),
    ("range.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": 1, "variable": "u_max", "value": -3}], "end": 2},
     "plant.u_max = -3: below its minimum"),
    ("rule.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": 1, "variable": "I", "value": 1.0}], "end": 2},
     "event 1 (time 1): plant.I override 1"),
    ("after_end.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": 3, "variable": "m", "value": 40}], "end": 2},
     "event 1 (time 3): it is after the scenario's end, 2 s"),
    ("no_end.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": 1, "variable": "m", "value": 40}]},
     "no `end`"),
    ("action.json", {"defaults": {"model": "plant"}, "events": [{"time": 1, "variable": "m", "action": "scale", "value": 2}], "end": 2},
     'unknown action "scale" (override, bias or reset)'),
    ("no_value.json", {"defaults": {"model": "plant", "action": "bias"}, "events": [{"time": 1, "variable": "m"}], "end": 2},
     "`bias` needs a `value`"),
    ("bias_bool.json", {"defaults": {"model": "plant", "action": "bias"}, "events": [{"time": 1, "variable": "saturate", "value": 1}], "end": 2},
     "plant.saturate is a Boolean: `bias` adds to numbers"),
    ("type.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": 1, "variable": "saturate", "value": 3}], "end": 2},
     "plant.saturate takes true or false, not 3"),
    ("no_model.json", {"events": [{"time": 1, "variable": "m", "action": "override", "value": 40}], "end": 2},
     "no `model`, in the event or in `defaults`"),
    ("negative_time.json", {"defaults": {"model": "plant", "action": "override"}, "events": [{"time": -1, "variable": "m", "value": 40}], "end": 2},
     "the time must be a number of seconds after the start"),
    ("typo.json", {"defaults": {"model": "plant"}, "event": [], "end": 2}, "unknown field `event`"),
    ("broken.yml", "events: [time: 1\n", "broken.yml"),
]


@pytest.mark.parametrize("file,text,needle", BAD, ids=[b[0] for b in BAD])
def test_a_bad_scenario_is_one_error_naming_file_event_and_reason(tmp_path, file, text, needle):
    path = tmp_path / file
    path.write_text(text if isinstance(text, str) else json.dumps(text))
    out = tmp_path / "run"
    r = wmr_cosim(out, "--stop", "2", "--scenario", str(path), check=False)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}") and needle in lines[0], r.stderr
    assert not out.exists(), "nothing is run or written"


def test_a_value_the_fmu_refuses_is_named_with_the_fmus_reason(tmp_path):
    path = tmp_path / "light.json"
    # A quarter of the inertia: I < m d^2 (2.88), the plant's rule of eq. (2).
    path.write_text(json.dumps({"defaults": {"model": "plant", "action": "bias"},
                                "events": [{"time": 1, "variable": "I", "value": -17.0}], "end": 2}))
    r = wmr_cosim(tmp_path / "run", "--stop", "2", "--scenario", str(path), check=False)
    assert r.returncode == 2 and "plant.I bias -17" in r.stderr and "must exceed m*d^2" in r.stderr, r.stderr


def test_a_sensor_scenario_on_a_loop_without_a_sensor_names_the_models_there(tmp_path):
    r = wmr_cosim(tmp_path / "run", "--scenario", os.path.join(SCENARIOS, "sensor_fault.yml"), check=False)
    assert r.returncode == 2
    assert 'unknown model "sensor" (the system "wmr_closed_loop" has plant, controller)' in r.stderr, r.stderr
