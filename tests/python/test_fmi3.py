"""The FMI 3.0 builds (target/fmu/fmi3/) through fmpy: validation, each FMU alone, the closed
loop of section V against the FMI 2.0 pair bit for bit (and a mixed pair), FMU states, and the
refusals of bad input an importer can provoke."""
import os

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, FMUS
from units import Unit
from wmrharness.system import System

FMI3_DIR = os.path.join(FMU_DIR, "fmi3")
NAMES = tuple(FMUS)


def fmi3(name):
    return os.path.join(FMI3_DIR, f"{name}.fmu")


def fmi2(name):
    return os.path.join(FMU_DIR, f"{name}.fmu")


@pytest.mark.parametrize("name", NAMES)
def test_each_fmi3_fmu_validates_and_declares_the_same_variables(name):
    assert validate_fmu(fmi3(name)) == []
    md3, md2 = read_model_description(fmi3(name)), read_model_description(fmi2(name))
    assert md3.fmiVersion == "3.0" and md3.coSimulation.modelIdentifier == name
    v3 = {v.name: v for v in md3.modelVariables}
    # The same names, value references, causalities and starts as the FMI 2.0 build, plus time
    # and, for a sampled controller with Scheduled Execution, its clock.
    clock = {"sample"} if md3.scheduledExecution is not None else set()
    assert set(v3) == {v.name for v in md2.modelVariables} | {"time"} | clock
    assert v3["time"].causality == "independent"
    for v in md2.modelVariables:
        w = v3[v.name]
        assert (w.valueReference, w.causality, w.variability) == (v.valueReference, v.causality, v.variability), v.name
        kind = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}[v.type]
        assert w.type == kind, v.name
    assert md3.guid != md2.guid  # the instantiation token is not the FMI 2.0 GUID
    cs = md3.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.hasEventMode and cs.fixedInternalStepSize is None


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_simulates_each_fmi3_fmu_alone_as_its_fmi2_build(name):
    a = simulate_fmu(fmi3(name), stop_time=0.5, output_interval=1e-3)
    b = simulate_fmu(fmi2(name), stop_time=0.5, output_interval=1e-3)
    for col in b.dtype.names:
        assert np.array_equal(a[col], b[col]), col


def closed_loop(plant_path, controller_path, parameter_set, stop=3.0, h=1e-3):
    """The Gauss-Seidel loop of systems/wmr_closed_loop.toml: every plant and controller output
    at every communication point."""
    system = System.load()
    plant, ctrl = Unit(plant_path, "p"), Unit(controller_path, "c")
    units = {"plant": plant, "controller": ctrl}
    for key, value in system.parameter_sets[parameter_set]["values"].items():
        comp, _, name = key.partition(".")
        units[comp].set(name, value)
    pose, volts = ["x", "y", "phi"], ["u1", "u2"]
    p_out = ["x", "y", "phi", "v", "omega"]
    c_out = ["u1", "u2", "e1", "e2", "e3", "v_hat", "omega_hat", "s1", "s2"]
    for name, value in zip(pose, plant.get(pose)):
        ctrl.set(name, value)
    plant.fmu.exitInitializationMode()
    ctrl.fmu.exitInitializationMode()
    rows = []
    n = int(round(stop / h))
    for k in range(n + 1):
        for name, value in zip(pose, plant.get(pose)):
            ctrl.set(name, value)
        for name, value in zip(volts, ctrl.get(volts)):
            plant.set(name, value)
        rows.append(plant.get(p_out) + ctrl.get(c_out))
        if k < n:
            plant.step(k * h, h)
            ctrl.step(k * h, h)
    plant.close()
    ctrl.close()
    return np.array(rows)


@pytest.mark.parametrize("parameter_set", ["proposed", "ism", "hgo"])
def test_the_fmi3_pair_gives_the_fmi2_pair_signals_bit_for_bit(parameter_set):
    a = closed_loop(fmi3("wmr_plant"), fmi3("wmr_controller"), parameter_set)
    b = closed_loop(fmi2("wmr_plant"), fmi2("wmr_controller"), parameter_set)
    assert a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def test_a_mixed_pair_fmi3_plant_with_fmi2_controller_gives_the_same_signals():
    a = closed_loop(fmi3("wmr_plant"), fmi2("wmr_controller"), "proposed", stop=2.0)
    b = closed_loop(fmi2("wmr_plant"), fmi2("wmr_controller"), "proposed", stop=2.0)
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


def _running(name, tag, log=None, logging_on=True):
    """An instance with loggingOn (fmpy's default is off, and FMI 3.0 then calls no logMessage)."""
    md = read_model_description(fmi3(name))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmi3(name)), modelIdentifier=name, instanceName=tag)
    fmu.instantiate(logMessage=log, loggingOn=logging_on)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, vr


def _messages():
    seen = []

    def log(env, status, category, message):
        seen.append((status, message.decode()))
    return seen, log


def test_fmi3_states_round_trip_and_an_fmi2_state_is_refused_by_its_token():
    fmu, vr = _running("wmr_plant", "state")
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.setFloat64([vr["u1"], vr["u2"]], [1.0, 0.5])
    for k in range(100):
        fmu.doStep(k * 1e-3, 1e-3)
    state = fmu.getFMUState()
    blob = fmu.serializeFMUState(state)
    at = fmu.getFloat64([vr["x"], vr["y"], vr["phi"], vr["time"]])
    for k in range(100, 200):
        fmu.doStep(k * 1e-3, 1e-3)
    assert fmu.getFloat64([vr["time"]])[0] == pytest.approx(0.2)
    fmu.setFMUState(state)
    assert fmu.getFloat64([vr["x"], vr["y"], vr["phi"], vr["time"]]) == at
    again = fmu.deserializeFMUState(blob)
    fmu.setFMUState(again)
    assert fmu.getFloat64([vr["x"], vr["y"], vr["phi"], vr["time"]]) == at
    fmu.freeFMUState(state)
    fmu.freeFMUState(again)
    fmu.terminate()
    fmu.freeInstance()

    # A state serialized by the FMI 2.0 build of the same model: refused, naming the token.
    md2 = read_model_description(fmi2("wmr_plant"))
    f2 = FMU2Slave(guid=md2.guid, unzipDirectory=extract(fmi2("wmr_plant")), modelIdentifier="wmr_plant", instanceName="s2")
    f2.instantiate()
    f2.setupExperiment(startTime=0.0)
    f2.enterInitializationMode()
    f2.exitInitializationMode()
    s2 = f2.getFMUstate()
    blob2 = f2.serializeFMUstate(s2)
    f2.freeFMUstate(s2)
    f2.terminate()
    f2.freeInstance()
    seen, log = _messages()
    fmu, _ = _running("wmr_plant", "refuse", log)
    with pytest.raises(Exception):
        fmu.deserializeFMUState(blob2)
    assert any("fmi3DeserializeFMUState" in m and f"instantiation token (FMI 3.0) {md2.guid}" in m for _, m in seen), seen
    fmu.freeInstance()


def test_fmi3_refuses_bad_calls_with_a_message_naming_the_fmi3_function():
    seen, log = _messages()
    fmu, vr = _running("wmr_controller", "bad", log)
    instantiated = fmu.getFMUState()

    def last_error():
        return next(m for status, m in reversed(seen) if status == 3)
    # Illegal call sequence: a step before initialisation.
    with pytest.raises(Exception):
        fmu.doStep(0.0, 1e-3)
    assert "fmi3DoStep: illegal call sequence: not allowed in state Instantiated (allowed in: StepMode)" in last_error()
    # FMI 3.0 section 2.3.1: after fmi3Error the instance is in Terminated, and says so.
    assert "now in state Terminated" in seen[-1][1]
    with pytest.raises(Exception):
        fmu.enterInitializationMode(startTime=0.0)
    assert "not allowed in state Terminated" in last_error() and "when a call returns fmi3Error" in last_error()

    def refused(call, *words):
        """`call` fails with a message holding `words`; the state saved before goes on."""
        with pytest.raises(Exception):
            call()
        assert all(w in last_error() for w in words), last_error()
        fmu.setFMUState(instantiated)

    fmu.setFMUState(instantiated)
    # A NaN and an out-of-range parameter, refused by name.
    refused(lambda: fmu.setFloat64([vr["l1"]], [float("nan")]), "fmi3SetFloat64", "`l1`")
    refused(lambda: fmu.setInt32([vr["observer"]], [7]), "fmi3SetInt32", "`observer`")
    # The independent variable cannot be set, nor read before it has a value.
    refused(lambda: fmu.setFloat64([vr["time"]], [1.0]), "independent variable")
    refused(lambda: fmu.getFloat64([vr["time"]]), "`time` has no start value")
    # Start values are read in Instantiated (section 2.3.2).
    start = {v.name: v.start for v in read_model_description(fmi3("wmr_controller")).modelVariables}
    assert fmu.getFloat64([vr["l1"]]) == [float(start["l1"])]
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    running = fmu.getFMUState()
    # A step that does not start at the FMU's time, and a negative step.
    with pytest.raises(Exception):
        fmu.doStep(0.5, 1e-3)
    assert "fmi3DoStep" in last_error() and "use fmi3SetFMUState to go back" in last_error()
    fmu.setFMUState(running)
    with pytest.raises(Exception):
        fmu.doStep(0.0, -1e-3)
    fmu.setFMUState(running)
    # Functions this FMU does not provide say why.
    with pytest.raises(Exception):
        fmu.enterEventMode()
    assert "fmi3EnterEventMode: this FMU has no event mode" in last_error()
    # Setting in Terminated is refused (section 2.3.8 allows getters only there).
    with pytest.raises(Exception):
        fmu.setFloat64([vr["x"]], [0.1])
    # The saved state goes on as if no call had failed.
    fmu.setFMUState(running)
    fmu.setFloat64([vr["x"], vr["y"], vr["phi"]], [0.1, 0.2, 0.0])
    _, terminate, early, last = fmu.doStep(0.0, 1e-3)
    assert (terminate, early, last) == (False, False, pytest.approx(1e-3))
    fmu.terminate()
    with pytest.raises(Exception):
        fmu.setFloat64([vr["x"]], [0.1])
    fmu.freeFMUState(instantiated)
    fmu.freeFMUState(running)
    fmu.freeInstance()


def test_fmi3_with_logging_off_calls_no_log_message_and_the_status_still_tells():
    """fmpy's default loggingOn = False: FMI 3.0 section 2.3.1 forbids any logMessage call, so
    a refusal shows as its status alone (fmpy raises), and logging switched on shows why."""
    seen, log = _messages()
    fmu, vr = _running("wmr_plant", "quiet", log, logging_on=False)
    with pytest.raises(Exception, match="fmi3DoStep failed with status 3"):
        fmu.doStep(0.0, 1e-3)
    assert seen == []
    fmu.reset()
    fmu.setDebugLogging(True, [])
    with pytest.raises(Exception):
        fmu.doStep(0.0, 1e-3)
    assert any("fmi3DoStep: illegal call sequence" in m for _, m in seen), seen
    fmu.freeInstance()


def test_fmi3_refuses_an_instantiation_token_from_another_build_or_version():
    seen, log = _messages()
    md2 = read_model_description(fmi2("wmr_plant"))
    fmu = FMU3Slave(guid=md2.guid, unzipDirectory=extract(fmi3("wmr_plant")), modelIdentifier="wmr_plant", instanceName="tok")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(logMessage=log, loggingOn=True)
    assert "instantiationToken" in seen[-1][1] and "another build, version or FMI version" in seen[-1][1]
    fmu = FMU3Slave(guid=read_model_description(fmi3("wmr_plant")).guid, unzipDirectory=extract(fmi3("wmr_plant")),
                    modelIdentifier="wmr_plant", instanceName="ev")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(logMessage=log, loggingOn=True, eventModeUsed=True)
    assert "eventModeUsed = true" in seen[-1][1]
