"""Model Exchange of the controller (FMI 2.0), over the built FMU: its 995 continuous states,
fmpy's solvers against the Co-Simulation build on the same measured pose, the calls of the
interface through fmpy's FMU2Model with refusals, and the continuous-time closed loop of
section V from the two Model Exchange FMUs (`wmr-cosim --interface me`)."""
import ctypes
import json
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from conftest import CONTROLLER, ROOT
from wmrharness import master

MD = read_model_description(CONTROLLER)
STATES = [d.variable.derivative.name for d in MD.derivatives]
NX = len(STATES)
# The robot held at its start pose while the reference robot drives off: the controller's
# states all move (the sign terms of (32)-(33) switch on the way), its input stays the same
# in both interfaces (fmpy hands a Model Exchange FMU a changing input only at output points).
POSE = {"x": 0.1, "y": 0.2, "phi": 0.0}
STOP = 0.5


def test_the_controller_describes_its_continuous_states_and_their_derivatives():
    assert validate_fmu(CONTROLLER) == []
    assert MD.modelExchange.modelIdentifier == MD.coSimulation.modelIdentifier == "wmr_controller"
    assert MD.numberOfEventIndicators == 0
    assert NX == 23 + 729 + 243
    assert STATES[:5] == ["observer.x_hat", "observer.y_hat", "observer.phi_hat", "observer.z1", "observer.z2"]
    assert STATES[23] == "fuzzy.theta1[1]" and STATES[-1] == "fuzzy.theta2[243]"
    assert [d.variable.name for d in MD.derivatives] == [f"der({s})" for s in STATES]
    initial = {u.variable.name for u in MD.initialUnknowns}
    assert set(STATES) <= initial and {"u1", "der(fuzzy.theta2[243])"} <= initial


def final_states(fmi_type, **kw):
    r = simulate_fmu(CONTROLLER, fmi_type=fmi_type, stop_time=STOP, output=STATES, **kw)
    return np.array([r[s][-1] for s in STATES])


def rel(a, b):
    """Largest error relative to each state's size (at least 1e-3)."""
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-3))


def test_fmpy_euler_on_the_model_exchange_build_is_the_sampled_controller():
    # One explicit Euler step of the derivatives is one sample of the Co-Simulation build with
    # direct feedthrough: every state after 500 samples, to rounding.
    h = 1e-3
    me = final_states("ModelExchange", solver="Euler", step_size=h, output_interval=h, start_values=POSE)
    cs = final_states("CoSimulation", output_interval=h, start_values=dict(POSE, output_timing=1))
    assert rel(me, cs) < 1e-9


def test_cvode_on_the_model_exchange_build_is_the_limit_of_the_co_simulation_build():
    # The sampled controller's Euler update converges to CVODE's solution to first order.
    cvode = final_states("ModelExchange", solver="CVode", relative_tolerance=1e-9, output_interval=0.05,
                         start_values=POSE)
    errors = [rel(final_states("CoSimulation", output_interval=h, start_values=dict(POSE, output_timing=1)), cvode)
              for h in (1e-4, 1e-5)]
    assert errors[1] < 1e-4 and 5 < errors[0] / errors[1] < 20, errors


def logged_instance(tmp_path, log):
    """A Model Exchange instance of the controller whose log lines go to `log` (through the
    harness's logger: fmpy's default one is redirected once any callbacks get its proxy)."""
    fmu = FMU2Model(guid=MD.guid, unzipDirectory=extract(CONTROLLER, str(tmp_path)),
                    modelIdentifier="wmr_controller", instanceName="me")
    fmu.instantiate(callbacks=master._callbacks("me", log), loggingOn=True)
    return fmu


@pytest.fixture
def model(tmp_path):
    fmu = logged_instance(tmp_path, [])
    fmu.vr = {v.name: v.valueReference for v in MD.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([fmu.vr[k] for k in POSE], list(POSE.values()))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    yield fmu
    fmu.freeInstance()


def vec(n=NX, fill=0.0):
    return (ctypes.c_double * n)(*([fill] * n))


def test_the_state_variables_and_derivatives_read_what_the_vectors_hold(model):
    x, dx = vec(), vec()
    model.getContinuousStates(x, NX)
    assert model.getReal([model.vr[s] for s in STATES]) == list(x)
    assert x[STATES.index("fuzzy.theta1[1]")] == model.getReal([model.vr["theta0"]])[0]
    x[STATES.index("observer.z1")] += 0.25
    model.setContinuousStates(x, NX)
    model.setTime(0.01)
    model.getDerivatives(dx, NX)
    assert model.getReal([model.vr[f"der({s})"] for s in STATES]) == list(dx)
    assert model.getReal([model.vr["observer.z1"]]) == [x[3]]
    # The unused high-gain observer and the prefilter (off) stand still.
    hgo = [STATES.index(s) for s in STATES if s.startswith(("hgo.", "prefilter."))]
    assert [dx[i] for i in hgo] == [0.0] * 12
    # v_hat = z1 + l2 x_tilde follows the state just set (feedthrough of the state, eq. 10).
    assert model.getReal([model.vr["v_hat"]])[0] == pytest.approx(0.25, abs=1e-12)
    assert model.completedIntegratorStep() == (False, False)


def test_refused_states_name_the_state_and_change_nothing(tmp_path):
    log = []
    model = logged_instance(tmp_path, log)
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()
    model.enterContinuousTimeMode()
    x = vec()
    model.getContinuousStates(x, NX)
    bad = vec()
    ctypes.memmove(bad, x, ctypes.sizeof(x))
    bad[STATES.index("fuzzy.theta2[7]")] = float("nan")
    with pytest.raises(FMICallException):
        model.setContinuousStates(bad, NX)
    bad[STATES.index("fuzzy.theta2[7]")] = 2e9  # beyond any physical range: the loop diverged
    with pytest.raises(FMICallException):
        model.setContinuousStates(bad, NX)
    with pytest.raises(FMICallException):
        model.getDerivatives(vec(5), 5)
    after = vec()
    model.getContinuousStates(after, NX)
    assert list(after) == list(x)
    text = "\n".join(m for _, m in log)
    assert "`fuzzy.theta2[7]`) = NaN is not finite" in text and "exceeds 1e9" in text, text
    model.freeInstance()


def test_the_boundary_layer_of_remark_4_is_refused_under_model_exchange(tmp_path):
    log = []
    fmu = logged_instance(tmp_path, log)
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([next(v.valueReference for v in MD.modelVariables if v.name == "robust_term")], [2])
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    fmu.freeInstance()
    assert any("robust_term" in m for _, m in log), log


def me_run(*args):
    out = subprocess.run([f"{ROOT}/target/release/wmr-cosim", "--interface", "me", *args], capture_output=True,
                         text=True, cwd=ROOT)
    return out


def test_the_continuous_time_loop_of_section_v_runs_from_the_two_model_exchange_fmus(tmp_path):
    r = me_run("--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    # An independent simulation of the continuous-time loop: 0.01948, 1.8925e-3, 3.123 s.
    assert abs(m["max_e_last_5s"] / 0.01948 - 1) < 0.02, m
    assert abs(m["max_e_theta_after_4.96s"] / 1.8925e-3 - 1) < 0.02, m
    assert abs(m["settle_e_paper_bound"] - 3.123) < 1.5e-3, m
    assert (tmp_path / "signals.csv").is_file()
    # What Model Exchange has no use for is refused, naming the option.
    r = me_run("--realtime")
    assert r.returncode == 2 and "--realtime is for Co-Simulation" in r.stderr
    r = me_run("--interface", "xy")
    assert r.returncode == 2 and "cs (Co-Simulation), me (Model Exchange) or se (Scheduled Execution)" in r.stderr
