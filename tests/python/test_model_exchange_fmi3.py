"""Model Exchange of the plant and the controller in FMI 3.0 (target/fmu/fmi3/), over the built
FMUs: their descriptions, fmpy's solvers against the Co-Simulation build and against the FMI 2.0
build, and the calls where FMI 3.0 says something of its own, through fmpy's FMU3Model."""
import ctypes
import os

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model
from fmpy.validation import validate_fmu

from conftest import CONTROLLER, FMU_DIR, PLANT

PLANT3 = os.path.join(FMU_DIR, "fmi3", "wmr_plant.fmu")
CONTROLLER3 = os.path.join(FMU_DIR, "fmi3", "wmr_controller.fmu")
STATES = ["x", "y", "phi", "v", "omega"]
INPUT = np.array([(0.0, 3.0, 2.0), (2.5, 3.0, 2.0), (2.5, 1.0, 4.0), (5.0, 1.0, 4.0)],
                 dtype=[("time", float), ("u1", float), ("u2", float)])
DISCARD, ERROR = 2, 3


@pytest.mark.parametrize("fmu3, fmu2", [(PLANT3, PLANT), (CONTROLLER3, CONTROLLER)])
def test_both_describe_model_exchange_with_the_states_of_the_fmi2_build(fmu3, fmu2):
    assert validate_fmu(fmu3) == []
    md3, md2 = read_model_description(fmu3), read_model_description(fmu2)
    assert md3.modelExchange.modelIdentifier == md3.coSimulation.modelIdentifier
    assert md3.modelExchange.needsCompletedIntegratorStep is False
    assert md3.numberOfEventIndicators == 0
    # The same state vector, in the same order, as the FMI 2.0 build's.
    assert [d.variable.name for d in md3.derivatives] == [d.variable.name for d in md2.derivatives]
    assert [d.variable.derivative.name for d in md3.derivatives] == \
           [d.variable.derivative.name for d in md2.derivatives]
    initial = {u.variable.name for u in md3.initialUnknowns}
    assert {d.variable.name for d in md3.derivatives} <= initial
    assert {d.variable.derivative.name for d in md3.derivatives} <= initial


def run(fmu, fmi_type, **kw):
    r = simulate_fmu(fmu, fmi_type=fmi_type, input=INPUT, stop_time=5.0, output_interval=1e-2, output=STATES, **kw)
    _, last = np.unique(r["time"][::-1], return_index=True)
    keep = len(r) - 1 - last
    return np.column_stack([r[s][keep] for s in STATES])


def test_cvode_on_the_fmi3_plant_is_the_co_simulation_build_and_the_fmi2_builds_bits():
    cs = run(PLANT3, "CoSimulation", start_values={"c_c": 0.0, "internal_step": 1e-5})
    me3 = run(PLANT3, "ModelExchange", relative_tolerance=1e-12, start_values={"c_c": 0.0})
    me2 = run(PLANT, "ModelExchange", relative_tolerance=1e-12, start_values={"c_c": 0.0})
    assert np.max(np.abs(me3 - cs)) / np.max(np.abs(cs)) < 1e-9
    # One core under both versions: the same solver sees the same right-hand side.
    assert np.array_equal(me3, me2)


def test_the_fmi3_controller_under_cvode_and_the_fmi3_plant_under_euler_are_the_fmi2_builds_bits():
    pose = {"x": 0.1, "y": 0.2, "phi": 0.0}
    states = [d.variable.derivative.name for d in read_model_description(CONTROLLER).derivatives]

    def controller(fmu):
        r = simulate_fmu(fmu, fmi_type="ModelExchange", relative_tolerance=1e-4, stop_time=0.5, output_interval=0.05,
                         output=states, start_values=pose)
        return np.array([r[s][-1] for s in states])

    assert np.array_equal(controller(CONTROLLER3), controller(CONTROLLER))
    euler = dict(solver="Euler", step_size=1e-3)
    assert np.array_equal(run(PLANT3, "ModelExchange", **euler), run(PLANT, "ModelExchange", **euler))


def test_fmpy_euler_on_the_fmi3_controller_is_the_sampled_controller():
    pose = {"x": 0.1, "y": 0.2, "phi": 0.0}
    md = read_model_description(CONTROLLER3)
    states = [d.variable.derivative.name for d in md.derivatives]
    h = 1e-3

    def final(fmi_type, **kw):
        r = simulate_fmu(CONTROLLER3, fmi_type=fmi_type, stop_time=0.5, output_interval=h, output=states, **kw)
        return np.array([r[s][-1] for s in states])

    me = final("ModelExchange", solver="Euler", step_size=h, start_values=pose)
    cs = final("CoSimulation", start_values=dict(pose, output_timing=1))
    assert np.max(np.abs(me - cs) / np.maximum(np.abs(cs), 1e-3)) < 1e-9


def vec(n=5, fill=0.0):
    return (ctypes.c_double * n)(*([fill] * n))


@pytest.fixture
def plant(tmp_path):
    """An FMI 3.0 Model Exchange instance of the plant in Event Mode after initialisation, its
    log lines in `plant.log`."""
    md = read_model_description(PLANT3)
    fmu = FMU3Model(guid=md.guid, unzipDirectory=extract(PLANT3, str(tmp_path)),
                    modelIdentifier="wmr_plant", instanceName="me3")
    fmu.log = []
    fmu.instantiate(loggingOn=True, logMessage=lambda env, status, category, message: fmu.log.append(message.decode()))
    fmu.vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    yield fmu
    fmu.freeInstance()


def refused(call, status=ERROR):
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == status, e.value


def test_the_event_iteration_and_the_counts_of_fmi3(plant):
    assert plant.getNumberOfContinuousStates() == 5
    assert plant.updateDiscreteStates() == (False, False, False, False, False, 0.0)
    plant.enterContinuousTimeMode()
    x, dx = vec(), vec()
    plant.getContinuousStates(x, 5)
    assert list(x) == [0.1, 0.2, 0.0, 0.0, 0.0]
    plant.setTime(0.5)
    plant.getContinuousStateDerivatives(dx, 5)
    assert plant.getFloat64([plant.vr[f"der({s})"] for s in STATES]) == list(dx)
    assert plant.completedIntegratorStep() == (False, False)
    plant.enterEventMode()
    assert plant.getNumberOfContinuousStates() == 5
    plant.terminate()


def test_fmi3_set_float64_sets_continuous_states_as_the_vector_does(plant):
    plant.updateDiscreteStates()
    plant.enterContinuousTimeMode()
    plant.setFloat64([plant.vr["v"], plant.vr["phi"], plant.vr["u1"]], [0.5, 0.3, 1.0])
    x, dx = vec(), vec()
    plant.getContinuousStates(x, 5)
    assert list(x) == [0.1, 0.2, 0.3, 0.5, 0.0]
    plant.getContinuousStateDerivatives(dx, 5)
    assert dx[0] == pytest.approx(0.5 * np.cos(0.3), rel=1e-12)  # eq. (1) with omega = 0
    assert plant.getFloat64([plant.vr["v"], plant.vr["phi"], plant.vr["u1"]]) == [0.5, 0.3, 1.0]
    # A rejected value (the plant's bound of 1e9) is fmi3Discard: nothing changes, the instance
    # stays in Continuous-Time Mode and the solver may try again.
    refused(lambda: plant.setFloat64([plant.vr["u1"], plant.vr["x"]], [2.0, 2e9]), DISCARD)
    refused(lambda: plant.setContinuousStates(vec(fill=2e9), 5), DISCARD)
    assert plant.getFloat64([plant.vr["u1"], plant.vr["x"]]) == [1.0, 0.1]
    assert any("fmi3SetFloat64: the states are refused" in m for m in plant.log), plant.log
    # In Event Mode too; a parameter still only where FMI 3.0 allows it.
    plant.enterEventMode()
    plant.setFloat64([plant.vr["omega"]], [0.2])
    assert plant.getFloat64([plant.vr["omega"]]) == [0.2]
    refused(lambda: plant.setFloat64([plant.vr["der(x)"]], [1.0]))
    assert any("`der(x)` is a local variable" in m for m in plant.log), plant.log


def refused_then_restored(fmu, call):
    """`call` returns fmi3Error, which leaves the instance in Terminated (FMI 3.0 section
    2.3.1); the FMU state saved before brings it back."""
    state = fmu.getFMUState()
    refused(call)
    fmu.setFMUState(state)
    fmu.freeFMUState(state)


def test_fmi3_set_time_does_not_go_back_past_what_fmi3_forbids(plant):
    plant.updateDiscreteStates()
    refused_then_restored(plant, lambda: plant.setTime(0.1))  # FMI 3.0 lists fmi3SetTime in Continuous-Time Mode only
    assert any("fmi3SetTime: illegal call sequence: not allowed in state EventMode" in m for m in plant.log)
    plant.reset()
    plant.enterInitializationMode(startTime=1.0)
    plant.exitInitializationMode()
    plant.enterContinuousTimeMode()
    refused_then_restored(plant, lambda: plant.setTime(0.5))  # before the start time
    assert any("fmi3SetTime: time = 0.5 is before 1," in m for m in plant.log), plant.log
    for t in (1.2, 1.4):  # two completed steps: back to the second-last one, not before
        plant.setTime(t)
        plant.completedIntegratorStep()
    plant.setTime(1.2)
    refused_then_restored(plant, lambda: plant.setTime(1.19))
    plant.setTime(1.5)
    plant.enterEventMode()
    plant.enterContinuousTimeMode()
    plant.setTime(1.5)
    refused_then_restored(plant, lambda: plant.setTime(1.45))  # before the last event
    assert any("fmi3SetTime: time = 1.45 is before 1.5," in m for m in plant.log), plant.log
