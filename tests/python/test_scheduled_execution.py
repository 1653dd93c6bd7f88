"""FMI 3.0 Scheduled Execution of the sampled controllers (target/fmu/fmi3/) as fmpy and the
Rust master import it: the description validates and declares the clock; fmpy's
FMU3ScheduledExecution drives the controller alone on the poses of a recorded Co-Simulation
run and gives that run's voltages bit for bit; `wmr-cosim --interface se` gives the
Co-Simulation loop's signals bit for bit (both output timings, the trajectory loop, paced in
real time); and fmpy sees the refusals of a scheduler's wrong calls."""
import ctypes
import os
import subprocess
import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3ScheduledExecution
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, FMUS, ROOT
from wmrharness import master
from wmrharness.system import System

FMI3_DIR = os.path.join(FMU_DIR, "fmi3")
BIN = os.path.join(ROOT, "target", "release", "wmr-cosim")
SAMPLED = ("wmr_controller", "wmr_baseline")


def fmi3(name):
    return os.path.join(FMI3_DIR, f"{name}.fmu")


@pytest.mark.parametrize("name", tuple(FMUS))
def test_the_sampled_controllers_declare_scheduled_execution_and_their_clock(name):
    assert validate_fmu(fmi3(name)) == []
    md = read_model_description(fmi3(name))
    clocks = [v for v in md.modelVariables if v.type == "Clock"]
    if name not in SAMPLED:
        assert md.scheduledExecution is None and clocks == []
        return
    assert md.scheduledExecution.modelIdentifier == name
    assert md.coSimulation is not None  # the three interfaces in one archive (two for the baseline)
    assert [c.name for c in clocks] == ["sample"]
    c = clocks[0]
    assert (c.causality, c.variability, c.intervalVariability) == ("input", "discrete", "fixed")
    # fmpy 0.3.32 reads neither intervalDecimal nor priority: from the XML.
    with zipfile.ZipFile(fmi3(name)) as z:
        xml = ElementTree.fromstring(z.read("modelDescription.xml"))
    (clock,) = xml.iter("Clock")
    assert float(clock.get("intervalDecimal")) == float(md.defaultExperiment.stepSize) == 1e-3
    assert clock.get("priority") == "0"
    # No variable is clocked: Co-Simulation reads them in Step Mode, Model Exchange's are
    # continuous-time (docs/design.md, "Scheduled Execution").
    assert all(not v.clocks for v in md.modelVariables)


def scheduled(name, tag):
    md = read_model_description(fmi3(name))
    fmu = FMU3ScheduledExecution(guid=md.guid, unzipDirectory=extract(fmi3(name)),
                                 modelIdentifier=name, instanceName=tag)
    fmu.instantiate(loggingOn=True)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, vr


@pytest.mark.parametrize("parameter_set,sets", [("proposed", ()), ("proposed", ("controller.output_timing=1",)), ("hgo", ())])
def test_fmpy_schedules_the_controller_alone_on_recorded_poses_and_gives_the_recorded_voltages(parameter_set, sets):
    h, stop = 1e-3, 2.0
    run = master.run(FMU_DIR, stop=stop, step=h, parameter_set=parameter_set, sets=sets)
    values = dict(System.load().parameter_sets[parameter_set]["values"])
    values.update(s.split("=", 1) for s in sets)
    fmu, vr = scheduled("wmr_controller", "task")
    types = {v.name: v.type for v in read_model_description(fmi3("wmr_controller")).modelVariables}
    for key, value in values.items():
        comp, _, var = key.partition(".")
        assert comp == "controller", key
        if types[var] == "Int32":
            fmu.setInt32([vr[var]], [int(value)])
        else:
            fmu.setFloat64([vr[var]], [float(value)])
    fmu.enterInitializationMode(startTime=0.0, stopTime=stop)
    pose = np.column_stack([run["x"], run["y"], run["phi"]])
    fmu.setFloat64([vr["x"], vr["y"], vr["phi"]], list(pose[0]))
    fmu.exitInitializationMode()
    u = np.empty((len(run.t), 2))
    for k, t in enumerate(run.t):
        fmu.setFloat64([vr["x"], vr["y"], vr["phi"]], list(pose[k]))
        fmu.activateModelPartition(vr["sample"], float(t))
        u[k] = fmu.getFloat64([vr["u1"], vr["u2"]])
    fmu.terminate()
    fmu.freeInstance()
    want = np.column_stack([run["controller.u1"], run["controller.u2"]])
    assert np.array_equal(u.view(np.uint64), want.view(np.uint64))


def wmr_cosim(*args, fmu_dir=FMI3_DIR):
    r = subprocess.run([BIN, "--fmu-dir", fmu_dir, *args], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return r


@pytest.mark.parametrize("extra", [(), ("--set", "controller.output_timing=1"), ("--config", "ism"),
                                   ("--system", "systems/wmr_trajectory_loop.toml", "--config", "snake")])
def test_the_closed_loop_with_the_controller_as_a_scheduled_task_is_the_co_simulation_loop(tmp_path, extra):
    wmr_cosim("--stop", "5", "--out", str(tmp_path / "cs"), *extra)
    wmr_cosim("--stop", "5", "--out", str(tmp_path / "se"), "--interface", "se", *extra)
    a = (tmp_path / "cs" / "signals.csv").read_bytes()
    b = (tmp_path / "se" / "signals.csv").read_bytes()
    assert len(a) > 1000 and a == b


def test_a_scheduled_run_paced_in_real_time_is_the_same_run(tmp_path):
    wmr_cosim("--stop", "1", "--out", str(tmp_path / "free"), "--interface", "se")
    r = wmr_cosim("--stop", "1", "--out", str(tmp_path / "paced"), "--interface", "se",
                  "--realtime", "--speed", "10")
    assert "deadline" in r.stderr
    assert (tmp_path / "free" / "signals.csv").read_bytes() == (tmp_path / "paced" / "signals.csv").read_bytes()


def test_a_scheduled_run_refuses_what_a_scheduler_cannot_do(tmp_path):
    for args, want in [
        (("--interface", "se", "--scheme", "jacobi"), "runs Gauss-Seidel only"),
        (("--interface", "se", "--fmu-dir", FMU_DIR), "no FMU of system \"wmr_closed_loop\" has Scheduled Execution"),
        (("--interface", "se", "--batch"), "--batch is for Co-Simulation runs"),
    ]:
        r = subprocess.run([BIN, *args, "--stop", "1", "--out", str(tmp_path)], capture_output=True, text=True,
                           cwd=ROOT, stdin=subprocess.DEVNULL)
        assert r.returncode == 2 and want in r.stderr, (args, r.stderr)


def set_interval(fmu, clock, interval):
    """fmi3SetIntervalDecimal (fmpy 0.3.32's setIntervalDecimal hands ctypes plain lists)."""
    fmu.fmi3SetIntervalDecimal(fmu.component, (ctypes.c_uint32 * 1)(clock), 1, (ctypes.c_double * 1)(interval))


def test_fmpy_sees_a_schedulers_wrong_calls_refused_with_the_reason():
    seen = []
    md = read_model_description(fmi3("wmr_controller"))
    fmu = FMU3ScheduledExecution(guid=md.guid, unzipDirectory=extract(fmi3("wmr_controller")),
                                 modelIdentifier="wmr_controller", instanceName="task")
    fmu.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: seen.append(msg.decode()))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.enterInitializationMode(startTime=0.0)
    set_interval(fmu, vr["sample"], 5e-3)
    fmu.exitInitializationMode()
    fmu.activateModelPartition(vr["sample"], 0.0)
    fmu.setFloat64([vr["x"]], [0.2])
    with pytest.raises(Exception):
        fmu.getFloat64([vr["u1"]])
    assert any("a get after a set without fmi3ActivateModelPartition" in m for m in seen), seen
    fmu.reset()
    fmu.enterInitializationMode(startTime=0.0)
    set_interval(fmu, vr["sample"], 5e-3)
    fmu.exitInitializationMode()
    fmu.activateModelPartition(vr["sample"], 0.0)
    with pytest.raises(Exception):
        fmu.activateModelPartition(vr["sample"], 1e-3)  # the next tick is at 5 ms
    assert any("is not the next tick of clock `sample` at 0.005" in m for m in seen), seen
    fmu.freeInstance()
