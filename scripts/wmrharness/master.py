"""A Gauss-Seidel co-simulation master for the two FMUs (the wiring of ARCHITECTURE.md).

Per communication step h: the controller's voltages are computed from the plant's pose at the
same communication point (direct feedthrough), then both FMUs step from t to t + h.
"""
from __future__ import annotations

import ctypes
import shutil
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

PLANT_OUTPUTS = ["x", "y", "phi", "v", "omega"]
CONFIGURATIONS = {
    "proposed": {},
    "ism": {"controller.sliding_surface": 2},
    "hgo": {"controller.observer": 2},
}


class MasterError(ValueError):
    """Bad input to the master: a one-line message naming what was wrong."""


class Fmu:
    """One FMU instance with name-based access."""

    def __init__(self, path: str, instance_name: str):
        self.path = path
        self.md = read_model_description(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.dir = extract(path)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.slave.instantiate()

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def outputs(self):
        return [v.name for v in self.md.modelVariables if v.causality == "output"]

    def set(self, name: str, value: float):
        var = self.vars[name]
        if var.type == "Integer":
            self.slave.setInteger([var.valueReference], [int(value)])
        else:
            self.slave.setReal([var.valueReference], [float(value)])

    def close(self):
        try:
            self.slave.terminate()
        except Exception:
            pass
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def parse_sets(items, plant_md, controller_md):
    """Parses `plant.NAME=VALUE` / `controller.NAME=VALUE` into {(fmu, name): value}."""
    mds = {"plant": plant_md, "controller": controller_md}
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        fmu, dot, name = key.partition(".")
        if not sep or not dot or fmu not in mds:
            raise MasterError(f"--set {item!r}: expected plant.NAME=VALUE or controller.NAME=VALUE")
        var = {v.name: v for v in mds[fmu].modelVariables}.get(name)
        if var is None or var.causality != "parameter":
            raise MasterError(f"--set {item!r}: {fmu} has no parameter named {name!r}")
        try:
            value = int(text) if var.type == "Integer" else float(text)
        except ValueError:
            kind = "an integer" if var.type == "Integer" else "a number"
            raise MasterError(f"--set {item!r}: {text!r} is not {kind}") from None
        if var.type != "Integer" and not np.isfinite(value):
            raise MasterError(f"--set {item!r}: {text!r} is not a finite number")
        out[(fmu, name)] = value
    return out


def configuration_sets(name: str):
    if name not in CONFIGURATIONS:
        raise MasterError(f"unknown configuration {name!r} (one of {', '.join(CONFIGURATIONS)})")
    return [f"{k}={v}" for k, v in CONFIGURATIONS[name].items()]


def initialize(plant: Fmu, ctrl: Fmu, stop: float, overrides: dict):
    """setupExperiment, parameter overrides, and initialisation mode with the pose and voltages
    exchanged once (the controller takes its initial observer state from that pose)."""
    for f in (plant, ctrl):
        f.slave.setupExperiment(startTime=0.0, stopTime=float(stop))
    for (fmu, name), value in overrides.items():
        (plant if fmu == "plant" else ctrl).set(name, value)
    for f in (plant, ctrl):
        f.slave.enterInitializationMode()
    exchange(plant, ctrl)
    for f in (plant, ctrl):
        f.slave.exitInitializationMode()


def exchange(plant: Fmu, ctrl: Fmu):
    """Plant pose -> controller; controller voltages (direct feedthrough) -> plant."""
    ctrl.slave.setReal(ctrl.vr(["x", "y", "phi"]), plant.slave.getReal(plant.vr(["x", "y", "phi"])))
    plant.slave.setReal(plant.vr(["u1", "u2"]), ctrl.slave.getReal(ctrl.vr(["u1", "u2"])))


def advance(plant: Fmu, ctrl: Fmu, t: float, h: float):
    """One communication step from t (inputs already exchanged), then the exchange at t + h."""
    ctrl.slave.doStep(t, h)
    plant.slave.doStep(t, h)
    exchange(plant, ctrl)


@dataclass
class Result:
    """All signals of both FMUs at every communication point."""

    t: np.ndarray
    signals: dict = field(default_factory=dict)

    def __getitem__(self, name):
        return self.signals[name]


def run(plant_fmu: str, controller_fmu: str, stop: float = 20.0, step: float = 1e-3,
        sets=(), steps=None, progress: bool = False, fmus=None) -> Result:
    """Runs the closed loop from 0 to `stop`.

    `step` is the uniform communication step; `steps` (a sequence of step sizes, repeated) makes
    it variable. `sets` are `plant.NAME=VALUE` strings applied before initialisation.
    """
    if not (np.isfinite(step) and step > 0):
        raise MasterError(f"--step {step}: the communication step must be a positive number")
    if not (np.isfinite(stop) and stop > 0):
        raise MasterError(f"--stop {stop}: the stop time must be a positive number")
    plant, ctrl = fmus if fmus else (Fmu(plant_fmu, "plant"), Fmu(controller_fmu, "controller"))
    try:
        overrides = parse_sets(sets, plant.md, ctrl.md)
        # Communication points and step sizes: uniform points are k*h and every step is exactly
        # h (no accumulated rounding); a variable pattern is repeated and accumulated.
        if steps is None:
            n = int(round(stop / step))
            times = (np.arange(n + 1) * step).tolist()
            hs = [float(step)] * n
        else:
            pattern = np.asarray(steps, dtype=float)
            reps = int(np.ceil(stop / pattern.sum())) + 1
            hs = np.tile(pattern, reps)
            times = np.concatenate([[0.0], np.cumsum(hs)])
            times = times[times <= stop + 1e-12]
            hs = hs[: len(times) - 1].tolist()
            times = times.tolist()
        ctrl_out = ctrl.outputs()
        vr_plant_out = plant.vr(PLANT_OUTPUTS)
        vr_u_p = plant.vr(["u1", "u2"])
        vr_pose_c = ctrl.vr(["x", "y", "phi"])
        vr_ctrl_out = ctrl.vr(ctrl_out)
        i_u1, i_u2 = ctrl_out.index("u1"), ctrl_out.index("u2")
        initialize(plant, ctrl, times[-1], overrides)

        n = len(times)
        plant_rec = np.empty((n, len(vr_plant_out)))
        ctrl_rec = np.empty((n, len(vr_ctrl_out)))
        # The loop calls the C functions with value-reference and value arrays made once: the
        # plant's pose is the first three of its outputs and the voltages are views into the
        # controller's outputs, so nothing is converted or copied per step but the recording.
        # (fmpy's getReal/setReal build new ctypes arrays from lists on every call.)
        c_vr = lambda vrs: (ctypes.c_uint * len(vrs))(*vrs)
        p_vr_out, c_vr_pose, c_vr_out, p_vr_u = c_vr(vr_plant_out), c_vr(vr_pose_c), c_vr(vr_ctrl_out), c_vr(vr_u_p)
        p_out = (ctypes.c_double * len(vr_plant_out))()
        c_out = (ctypes.c_double * len(vr_ctrl_out))()
        pose = (ctypes.c_double * 3).from_buffer(p_out)
        assert (i_u1, i_u2) == (0, 1), "u1, u2 are the controller's first outputs"
        u = (ctypes.c_double * 2).from_buffer(c_out)
        p_view, c_view = np.ctypeslib.as_array(p_out), np.ctypeslib.as_array(c_out)
        ps, cs = plant.slave, ctrl.slave
        p_get, p_set, p_step = ps.fmi2GetReal, ps.fmi2SetReal, ps.fmi2DoStep
        c_get, c_set, c_step = cs.fmi2GetReal, cs.fmi2SetReal, cs.fmi2DoStep
        pc, cc = ps.component, cs.component
        n_p, n_c = len(vr_plant_out), len(vr_ctrl_out)
        bar = None
        if progress and n > 5000:
            from tqdm import tqdm
            bar = tqdm(total=n, unit="step", mininterval=0.5, leave=False)
        for k in range(n):
            p_get(pc, p_vr_out, n_p, p_out)
            c_set(cc, c_vr_pose, 3, pose)
            c_get(cc, c_vr_out, n_c, c_out)
            plant_rec[k] = p_view
            ctrl_rec[k] = c_view
            if k == n - 1:
                break
            t, h = times[k], hs[k]
            p_set(pc, p_vr_u, 2, u)
            c_step(cc, t, h, 1)
            p_step(pc, t, h, 1)
            if bar is not None and k % 1000 == 0:
                bar.update(1000)
        if bar is not None:
            bar.close()
        signals = {name: plant_rec[:, i] for i, name in enumerate(PLANT_OUTPUTS)}
        signals.update({f"controller.{name}": ctrl_rec[:, i] for i, name in enumerate(ctrl_out)})
        return Result(t=np.asarray(times), signals=signals)
    finally:
        if not fmus:
            plant.close()
            ctrl.close()
