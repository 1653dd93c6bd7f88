"""Model Exchange of the plant (FMI 2.0), over the built FMU: its description, fmpy's solvers
against the Co-Simulation build on the same inputs, and the calls of the interface through
fmpy's FMU2Model, refusals included."""
import ctypes

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from conftest import PLANT

STATES = ["x", "y", "phi", "v", "omega"]
# Constant voltages, then a change at 2.5 s (fmpy holds an input between the table's rows).
INPUT = np.array([(0.0, 3.0, 2.0), (2.5, 3.0, 2.0), (2.5, 1.0, 4.0), (5.0, 1.0, 4.0)],
                 dtype=[("time", float), ("u1", float), ("u2", float)])


def test_the_plant_describes_both_interfaces_and_its_states():
    assert validate_fmu(PLANT) == []
    md = read_model_description(PLANT)
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "wmr_plant"
    assert md.numberOfEventIndicators == 0
    assert [d.variable.name for d in md.derivatives] == [f"der({s})" for s in STATES]
    assert [d.variable.derivative.name for d in md.derivatives] == STATES
    assert all(d.variable.causality == "local" for d in md.derivatives)
    initial = {u.variable.name for u in md.initialUnknowns}
    assert {f"der({s})" for s in STATES} <= initial and set(STATES) <= initial


def run(fmi_type, **kw):
    """The states every 10 ms (at the input's change, Model Exchange records the event's two
    sides: the states are the same, one row is kept)."""
    r = simulate_fmu(PLANT, fmi_type=fmi_type, input=INPUT, stop_time=5.0, output_interval=1e-2, output=STATES, **kw)
    _, last = np.unique(r["time"][::-1], return_index=True)
    keep = len(r) - 1 - last
    assert len(keep) == 501
    return np.column_stack([r[s][keep] for s in STATES])


def rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize("c_c", [0.0, 0.5])
def test_cvode_on_the_model_exchange_build_matches_the_co_simulation_build(c_c):
    # With Coulomb friction (section V's c_c = 0.5) the right-hand side jumps where a velocity
    # leaves 0 (the start from rest): the Co-Simulation build's RK4 then errs to first order in
    # its sub-step, so it is compared at a fine one.
    cs = run("CoSimulation", start_values={"c_c": c_c, "internal_step": 1e-5})
    me = run("ModelExchange", solver="CVode", relative_tolerance=1e-12, start_values={"c_c": c_c})
    assert rel(me, cs) < (1e-9 if c_c == 0.0 else 1e-6)


def test_fmpy_euler_on_the_model_exchange_build_converges_to_first_order():
    cs = run("CoSimulation", start_values={"internal_step": 1e-5})[-1]

    def euler(h):  # fmpy takes one Euler step per output interval
        r = simulate_fmu(PLANT, fmi_type="ModelExchange", solver="Euler", input=INPUT, stop_time=5.0,
                         step_size=h, output_interval=h, output=STATES)
        return rel(np.array([r[s][-1] for s in STATES]), cs)

    errors = [euler(h) for h in (1e-3, 1e-4)]
    assert errors[1] < 2e-4 and 5 < errors[0] / errors[1] < 20, errors


@pytest.fixture
def model(tmp_path):
    md = read_model_description(PLANT)
    fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(PLANT, str(tmp_path)),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    fmu.vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    yield fmu
    fmu.freeInstance()


def vec(n=5, fill=0.0):
    return (ctypes.c_double * n)(*([fill] * n))


def test_a_solver_sets_states_and_time_and_reads_the_derivatives_of_eq_4(model):
    assert model.newDiscreteStates()[0] is False
    model.enterContinuousTimeMode()
    model.setReal([model.vr["u1"], model.vr["u2"]], [3.0, 2.0])
    x = vec()
    model.getContinuousStates(x, 5)
    assert list(x) == [0.1, 0.2, 0.0, 0.0, 0.0]  # section V's initial state
    x[3], x[4], x[2] = 0.5, 0.2, 0.3
    model.setContinuousStates(x, 5)
    model.setTime(1.0)
    dx, again = vec(), vec()
    model.getDerivatives(dx, 5)
    model.getDerivatives(again, 5)  # a read changes nothing
    assert list(dx) == list(again)
    d = 0.3  # eq. (1): x' = v cos(phi) - omega d sin(phi)
    assert dx[0] == pytest.approx(0.5 * np.cos(0.3) - 0.2 * d * np.sin(0.3), rel=1e-12)
    assert dx[2] == 0.2
    # The same bits through fmi2GetReal of the declared derivatives, and the outputs follow the states.
    assert model.getReal([model.vr[f"der({s})"] for s in STATES]) == list(dx)
    assert model.getReal([model.vr["v"], model.vr["phi"]]) == [0.5, 0.3]
    assert model.completedIntegratorStep() == (False, False)
    n = vec(fill=-1.0)
    model.getNominalsOfContinuousStates(n, 5)
    assert list(n) == [1.0] * 5


def test_refused_calls_name_what_is_wrong_and_change_nothing(model):
    model.enterContinuousTimeMode()
    x = vec()
    model.getContinuousStates(x, 5)
    with pytest.raises(FMICallException):
        model.setContinuousStates(vec(4), 4)  # nx is 5
    bad = vec()
    bad[3] = float("nan")
    with pytest.raises(FMICallException):
        model.setContinuousStates(bad, 5)
    with pytest.raises(FMICallException):
        model.setTime(float("inf"))
    with pytest.raises(FMICallException):  # a parameter: only in Event Mode, and m is fixed
        model.setReal([model.vr["c_v"]], [1.0])
    with pytest.raises(FMICallException):
        model.newDiscreteStates()  # Event Mode only
    with pytest.raises(FMICallException):
        model.getEventIndicators(vec(1), 1)  # there are none
    after = vec()
    model.getContinuousStates(after, 5)
    assert list(after) == list(x)
    # A saved state comes back after the states moved on.
    state = model.getFMUstate()
    x[0] = 7.0
    model.setContinuousStates(x, 5)
    model.setFMUstate(state)
    model.getContinuousStates(after, 5)
    assert after[0] == 0.1
    model.freeFMUstate(state)
    model.enterEventMode()
    model.terminate()
