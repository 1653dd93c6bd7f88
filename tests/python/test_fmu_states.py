"""Serialised FMU states over the built FMUs, both FMI versions, as an importer uses them: each
FMU runs until its discrete outputs and hidden flags have left their defaults (the plant and the
baseline clipping, the sensor losing samples behind a delay), its state is serialised and
deserialised into a fresh instance, and from there the copy gives every output of the original,
at the restored point and after every later step, bit for bit."""
import os

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import FMU_DIR

H = 1e-3


def _pose(k):
    """A measured pose that moves away from the start, for the FMUs with pose inputs."""
    return {"x": 0.1 + 0.4 * k * H, "y": 0.2 + 0.1 * np.sin(20 * k * H), "phi": 0.3 * k * H}


# Per FMU: the parameters, the inputs at step k, and what must have happened before the state is
# taken (a check on the outputs recorded so far).
CASES = {
    "wmr_plant": ({"saturate": True, "u_max": 2.0},
                  lambda k: {"u1": 5.0 * np.sin(40 * k * H), "u2": 1.0},
                  lambda rec: rec["saturated"][-1] and not all(rec["saturated"])),
    "wmr_baseline": ({"u_max": 0.5}, _pose, lambda rec: rec["saturated"][-1]),
    "wmr_controller": ({}, _pose, lambda rec: np.ptp(rec["u1"]) > 0),
    # A delay of 3 steps and 30 % losses: the delay line and the loss flag are in the state.
    "wmr_sensor": ({"delay": 3e-3, "dropout": 0.3, "sigma_xy": 1e-3, "seed": 7}, _pose,
                   lambda rec: any(np.diff(rec["x_meas"]) == 0)),
    "wmr_reference": ({"profile": 2, "omega_a": 0.5, "T_omega": 0.05}, lambda k: {},
                      lambda rec: np.ptp(rec["omega_r"]) > 0),
}


class Instance:
    """One Co-Simulation instance of either FMI version with typed access by name."""

    def __init__(self, name, version, tag):
        path = os.path.join(FMU_DIR, *(["fmi3"] if version == 3 else []), f"{name}.fmu")
        self.md = read_model_description(path)
        self.version = version
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        cls = FMU3Slave if version == 3 else FMU2Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=extract(path), modelIdentifier=name,
                       instanceName=tag)
        self.fmu.instantiate()
        if version == 2:
            self.fmu.setupExperiment(startTime=0.0)

    def _call(self, var, get):
        kind = var.type
        if self.version == 2:
            kind = {"Float64": "Real", "Int32": "Integer"}.get(kind, kind)
            return getattr(self.fmu, ("get" if get else "set") + kind)
        kind = {"Real": "Float64", "Integer": "Int32"}.get(kind, kind)
        return getattr(self.fmu, ("get" if get else "set") + kind)

    def set(self, values):
        for n, x in values.items():
            var = self.vars[n]
            self._call(var, False)([var.valueReference], [x])

    def get(self, n):
        var = self.vars[n]
        return self._call(var, True)([var.valueReference])[0]

    def start(self, params):
        self.set(params)
        if self.version == 3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def outputs_now(self):
        return {n: self.get(n) for n in self.outputs}

    def step(self, k, inputs):
        self.set(inputs(k))
        self.fmu.doStep(k * H, H)
        return self.outputs_now()

    def serialized_state(self):
        if self.version == 3:
            s = self.fmu.getFMUState()
            blob = self.fmu.serializeFMUState(s)
            self.fmu.freeFMUState(s)
        else:
            s = self.fmu.getFMUstate()
            blob = self.fmu.serializeFMUstate(s)
            self.fmu.freeFMUstate(s)
        return bytes(blob)

    def restore(self, blob):
        if self.version == 3:
            s = self.fmu.deserializeFMUState(blob)
            self.fmu.setFMUState(s)
            self.fmu.freeFMUState(s)
        else:
            s = self.fmu.deSerializeFMUstate(blob)
            self.fmu.setFMUstate(s)
            self.fmu.freeFMUstate(s)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _bits(outputs):
    """Outputs as exact values (floats by their bits, so -0.0 and NaN compare as they are)."""
    return {n: (np.float64(x).tobytes() if isinstance(x, float) else x) for n, x in outputs.items()}


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", sorted(CASES))
def test_a_deserialised_state_in_a_fresh_instance_goes_on_as_the_original(name, version):
    params, inputs, happened = CASES[name]
    a = Instance(name, version, f"{name}-original")
    b = Instance(name, version, f"{name}-copy")
    try:
        a.start(params)
        b.start(params)
        before = 200
        rec = {n: [] for n in a.outputs}
        for k in range(before):
            for n, x in a.step(k, inputs).items():
                rec[n].append(x)
        assert happened(rec), f"{name}: the run before the state did not reach what the test needs"
        # The copy is elsewhere (one step on other inputs) until the state arrives.
        b.step(0, lambda k: {n: -1.0 for n in inputs(0)})
        b.restore(a.serialized_state())
        assert _bits(b.outputs_now()) == _bits(a.outputs_now())
        for k in range(before, before + 150):
            assert _bits(b.step(k, inputs)) == _bits(a.step(k, inputs)), f"{name}: step {k}"
    finally:
        a.close()
        b.close()
