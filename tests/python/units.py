"""One FMU instance of either FMI version behind the calls a test master makes (fmpy's
FMU2Slave or FMU3Slave), by variable name, and the deterministic inputs the tests drive each
FMU alone with."""
import functools
import math
import os

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import FMU_DIR
from wmrharness import master

H = 1e-3
VERSIONS = {"2.0": FMU_DIR, "3.0": os.path.join(FMU_DIR, "fmi3")}


def path(version, name):
    return os.path.join(VERSIONS[version], f"{name}.fmu")


def inputs(name, k):
    """Deterministic inputs at point k: voltages for the plant, a pose near the reference
    circle for the controllers and the sensor, and for the controllers (the paper's and the
    baseline) also a reference robot on a wavy path (its inputs act with reference = 2); the
    reference robot has no inputs."""
    t = k * H
    if name == "wmr_plant":
        return {"u1": 1.0 + math.sin(3 * t), "u2": 0.5 * math.cos(2 * t)}
    if name == "wmr_reference":
        return {}
    pose = {"x": 0.1 + 0.5 * math.sin(t), "y": 0.2 + 0.5 * (1 - math.cos(t)), "phi": 0.9 * t}
    if name in ("wmr_controller", "wmr_baseline"):
        omega = 1.0 + 0.3 * math.sin(2 * t)
        pose.update({"x_ref": 0.5 * math.sin(t), "y_ref": 0.5 * (1 - math.cos(t)), "phi_ref": t,
                     "v_ref": 0.5 + 0.1 * math.cos(t), "omega_ref": omega})
    return pose


@functools.lru_cache(maxsize=None)
def _unpacked(path):
    """The archive's contents and its model description, read once per session."""
    return extract(path), read_model_description(path)


class Unit:
    """One FMU of either version behind the calls a master needs, in initialisation mode. With
    `messages` (a list), logging is on and the FMU's (status, message) pairs are appended to
    it."""

    def __init__(self, path, tag, messages=None):
        unzipped, md = _unpacked(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.causality = {v.name: v.causality for v in md.modelVariables}
        cls = FMU3Slave if md.fmiVersion == "3.0" else FMU2Slave
        self.v3 = md.fmiVersion == "3.0"
        name = f"{md.coSimulation.modelIdentifier}-{tag}"
        self.fmu = cls(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                       instanceName=name)
        if messages is None:
            self.fmu.instantiate()
        elif self.v3:
            def log(env, status, category, message):
                messages.append((status, message.decode()))
            self.fmu.instantiate(loggingOn=True, logMessage=log)
        else:
            self.fmu.instantiate(loggingOn=True, callbacks=master._callbacks(name, messages))
        if not self.v3:
            self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode() if not self.v3 else self.fmu.enterInitializationMode(startTime=0.0)

    def set(self, name, value):
        vr, ty = [self.vr[name]], self.types[name]
        if ty in ("Real", "Float64"):
            (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vr, [float(value)])
        elif ty == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        elif ty == "String":
            self.fmu.setString(vr, [str(value)])
        else:
            (self.fmu.setInt32 if self.v3 else self.fmu.setInteger)(vr, [int(value)])

    def get(self, names):
        vrs = [self.vr[n] for n in names]
        return (self.fmu.getFloat64 if self.v3 else self.fmu.getReal)(vrs)

    def step(self, t, h):
        self.fmu.doStep(t, h)

    def outputs(self):
        """The names of every Real (Float64) output."""
        return [n for n, c in self.causality.items() if c == "output" and self.types[n] in ("Real", "Float64")]

    def get_state(self):
        return self.fmu.getFMUState() if self.v3 else self.fmu.getFMUstate()

    def set_state(self, s):
        (self.fmu.setFMUState if self.v3 else self.fmu.setFMUstate)(s)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def initialised(version, name, params, tag):
    """FMU `name` of FMI `version` with `params` and the inputs of point 0 set, out of
    initialisation mode."""
    u = Unit(path(version, name), tag)
    for n, v in {**params, **inputs(name, 0)}.items():
        u.set(n, v)
    u.fmu.exitInitializationMode()
    return u
