"""A co-simulation master on fmpy for the systems of `systems/*.toml`: an importer of the FMUs
of its own, which makes every FMI call of a run from a plan the Rust master resolves
(`wmr-cosim --plan`, [`plan`]): the components and the outputs recorded, the bindings with value
reference and type, the calls of the exchange in initialisation mode and at every point in the
order of the scheme (Gauss-Seidel by default), the communication points and the signal names.
The system file is read, checked and wired in one place (the wmr-system crate); both masters
then make the same calls in the same order and give the same signals, bit for bit.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import sys
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from . import cosim, paths
from .system import MasterError, System  # noqa: F401 (re-exported)


class Fmu:
    """One FMU instance with name-based access; the FMU's log messages are kept in `messages`
    (status, text) so a refusal can be reported with the FMU's own reason."""

    def __init__(self, path: str, instance_name: str):
        if not os.path.isfile(path):
            raise MasterError(f"{path} does not exist: run scripts/build-fmus first")
        self.path = path
        self.name = instance_name
        self.md = read_model_description(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.dir = extract(path)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.callbacks = _callbacks(instance_name, self.messages)
        self.slave.instantiate(callbacks=self.callbacks)
        # Instantiated, initialised (StepComplete or later), freed.
        self.running = False

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def set(self, name: str, value):
        var = self.vars[name]
        if var.type == "Integer":
            self.slave.setInteger([var.valueReference], [int(value)])
        elif var.type == "Boolean":
            self.slave.setBoolean([var.valueReference], [bool(value)])
        elif var.type == "String":
            self.slave.setString([var.valueReference], [str(value)])
        else:
            self.slave.setReal([var.valueReference], [float(value)])

    def refusal(self, what: str) -> MasterError:
        """The error after a refused call: the FMU's last error message, if it logged one."""
        errors = [m for s, m in self.messages if s >= 2]
        return MasterError(f"{self.name}: {errors[-1] if errors else what}")

    def close(self):
        """Terminates an initialised instance (never an illegal call) and frees it."""
        if self.running:
            try:
                self.slave.terminate()
            except FMICallException:
                pass
        self.running = False
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


# fmpy's native logger proxy (which formats the FMU's variadic arguments) keeps one Python
# logger per process, so there is one callbacks structure, and messages are routed to their
# instance by name (instance names of live instances should differ).
_SINKS: dict[str, list] = {}
_CALLBACKS = None


def _log(env, instance, status, category, message):
    name = instance.decode("utf-8", "replace") if instance else ""
    text = message.decode("utf-8", "replace") if message else ""
    _SINKS.setdefault(name, []).append((status, text))
    if status == 1:
        print(f"warning: {name}: {text}", file=sys.stderr, flush=True)


def _callbacks(name: str, sink: list):
    """The callbacks with the logger that appends (status, message) to `sink` for instance
    `name` and prints warnings to stderr."""
    global _CALLBACKS
    _SINKS[name] = sink
    if _CALLBACKS is None:
        from fmpy import calloc, free
        from fmpy.logging import addLoggerProxy

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(cb))
        _CALLBACKS = cb
    return _CALLBACKS


# How the exchange is ordered, as wmr-cosim's --scheme: Gauss-Seidel (components in order, each
# reading the inputs fed by those before it), Jacobi (every output read, then every input set:
# masters that step every FMU at once), and Jacobi with every output read again after the
# inputs were set.
SCHEMES = ("gauss-seidel", "jacobi", "jacobi-reread")


def plan(system=None, parameter_set: str = "proposed", sets=(), stop: float = 20.0, step: float = 1e-3,
         scheme: str = "gauss-seidel", fmu_dir=None) -> dict:
    """The run of `system` (a path or a System; default: the closed loop of section V) from its
    start to `stop` with step `step`, parameter set `parameter_set` and the
    `component.NAME=VALUE` overrides `sets`, under `scheme`, resolved by `wmr-cosim --plan`
    against the FMUs of `fmu_dir`. Bad input is a MasterError with the Rust master's message."""
    if scheme not in SCHEMES:
        raise MasterError(f"unknown scheme {scheme!r} ({', '.join(SCHEMES)})")
    system = system.origin if isinstance(system, System) else system
    args = ["--plan", "--fmu-dir", fmu_dir or paths.fmu_dir(), "--stop", repr(float(stop)),
            "--step", repr(float(step)), "--config", parameter_set, "--scheme", scheme,
            "--system", system or os.path.join(paths.systems_dir(), "wmr_closed_loop.toml")]
    for item in sets:
        args += ["--set", item]
    return cosim.call(args)


class Session:
    """A run's FMUs initialised and wired from a [`plan`]: `exchange()` at a communication point,
    `step(t, h)` over a step, `close()` at the end. FMUs handed in (`fmus`, in the plan's
    component order) are used as they are and left open; otherwise they are instantiated from
    `fmu_dir` and freed by `close()`. `stop` overrides the plan's stop time given to
    fmi2SetupExperiment (a run of other steps than the plan's)."""

    def __init__(self, plan: dict, fmu_dir=None, fmus=None, stop=None):
        self.plan = plan
        self.owned = fmus is None
        if fmus is None:
            fmus = []
            try:
                for c in plan["components"]:
                    fmus.append(Fmu(os.path.join(fmu_dir or paths.fmu_dir(), f"{c['fmu']}.fmu"), c["name"]))
            except Exception:
                for f in fmus:
                    f.close()
                raise
        self.fmus = list(fmus)
        try:
            self._wire()
            self._initialize(plan["stop"] if stop is None else stop)
        except Exception:
            self.close()
            raise

    def _wire(self):
        self.read = [c["outputs"] for c in self.plan["components"]]
        # Every component's outputs are a slice of one buffer, so a row is recorded in one copy.
        widths = [len(r) for r in self.read]
        self.buffer = (ctypes.c_double * max(1, sum(widths)))()
        self.row = np.ctypeslib.as_array(self.buffer)[: sum(widths)]
        offsets = np.cumsum([0] + widths)
        self.outputs = [(ctypes.c_double * w).from_buffer(self.buffer, 8 * int(o)) for w, o in zip(widths, offsets)]
        self._init_calls = self._compile(self.plan["initialization"])
        self._calls = self._compile(self.plan["exchange"])
        self._steps = [(i, f.slave.fmi2DoStep, f.slave.component) for i, f in enumerate(self.fmus)]

    def _compile(self, calls):
        """The plan's calls as (component, C function, arguments, copies before it); the fmpy
        wrappers raise FMICallException on a refusal."""
        compiled = []
        for call in calls:
            i = call["get"] if "get" in call else call["set"]
            s, n = self.fmus[i].slave, len(call["vrs"])
            c_vrs = (ctypes.c_uint * n)(*call["vrs"])
            if "get" in call:
                compiled.append((i, s.fmi2GetReal, (s.component, c_vrs, n, self.outputs[i]), ()))
            else:
                values = (ctypes.c_double * n)()
                copies = [(values, j, self.outputs[c], k) for j, (c, k) in enumerate(call["from"])]
                compiled.append((i, s.fmi2SetReal, (s.component, c_vrs, n, values), copies))
        return compiled

    def _call(self, i, f, *args):
        try:
            f(*args)
        except FMICallException as e:
            raise self.fmus[i].refusal(str(e)) from None

    def _initialize(self, stop):
        for i, f in enumerate(self.fmus):
            self._call(i, f.slave.setupExperiment, None, float(self.plan["start"]), float(stop))
        setters = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean", "String": "setString"}
        for b in self.plan["bindings"]:
            i = b["component"]
            self._call(i, getattr(self.fmus[i].slave, setters[b["type"]]), [b["vr"]], [b["value"]])
        for i, f in enumerate(self.fmus):
            self._call(i, f.slave.enterInitializationMode)
        self._run(self._init_calls)
        for i, f in enumerate(self.fmus):
            self._call(i, f.slave.exitInitializationMode)
            f.running = True

    def _run(self, calls):
        i = 0
        try:
            for i, fn, args, copies in calls:
                for dst, j, src, k in copies:
                    dst[j] = src[k]
                fn(*args)
        except FMICallException as e:
            raise self.fmus[i].refusal(str(e)) from None

    def exchange(self):
        """Sets and reads every connected variable at the present communication point."""
        self._run(self._calls)

    def step(self, t, h):
        i = 0
        try:
            for i, fn, comp in self._steps:
                fn(comp, t, h, 1)
        except FMICallException as e:
            raise self.fmus[i].refusal(str(e)) from None

    def advance(self, t, h):
        """One communication step from t, then the exchange at t + h."""
        self.step(t, h)
        self.exchange()

    def signal_names(self):
        return list(self.plan["signals"])

    def close(self):
        if self.owned:
            for f in self.fmus:
                f.close()
            self.fmus = []


@dataclass
class Result:
    """All signals of every component at every communication point."""

    t: np.ndarray
    signals: dict = field(default_factory=dict)

    def __getitem__(self, name):
        return self.signals[name]


def pattern_points(start, stop, steps):
    """Times and step sizes from `start` to `stop` for a pattern of steps repeated and
    accumulated (a test of variable communication steps; uniform runs take the plan's points)."""
    pattern = np.asarray(steps, dtype=float)
    if not (pattern.size and np.all(np.isfinite(pattern)) and np.all(pattern > 0)):
        raise MasterError(f"steps {list(steps)}: every step must be a positive number")
    reps = int(np.ceil((stop - start) / pattern.sum())) + 1
    hs = np.tile(pattern, reps)
    times = start + np.concatenate([[0.0], np.cumsum(hs)])
    times = times[times <= stop + 1e-9 * (1.0 + abs(stop))]  # the FMUs' own: fmu_core time_tolerance
    return times.tolist(), hs[: len(times) - 1].tolist()


def run(fmu_dir=None, stop: float = 20.0, step: float = 1e-3, parameter_set: str = "proposed",
        sets=(), steps=None, progress: bool = False, fmus=None, system=None,
        scheme: str = "gauss-seidel", resolved: dict | None = None) -> Result:
    """Runs `system` (a path or a System; the closed loop of section V by default) from its
    start to `stop` with parameter set `parameter_set` and the `component.NAME=VALUE` overrides
    `sets`, exchanging under `scheme`: with step `step`, or with the pattern of steps `steps`.
    `resolved`: the [`plan`] of the run, if the caller has it already (then the options it
    stands for are not read). FMUs handed in (`fmus`) are planned from their folder."""
    if fmu_dir is None and fmus:
        fmu_dir = os.path.dirname(fmus[0].path)
    p = resolved or plan(system, parameter_set, sets, stop, step if steps is None else min(steps), scheme, fmu_dir)
    if steps is None:
        times, hs = p["times"], [p["step"]] * (len(p["times"]) - 1)
    else:
        times, hs = pattern_points(p["start"], stop, steps)
    session = Session(p, fmu_dir=fmu_dir, fmus=fmus, stop=times[-1])
    try:
        n = len(times)
        width = sum(len(r) for r in session.read)
        rec = np.empty((n, width))
        bar = None
        if progress and n > 5000:
            from tqdm import tqdm
            bar = tqdm(total=n, unit="step", mininterval=0.5, leave=False)
        row, exchange, step_all = session.row, session.exchange, session.step
        for k in range(n):
            exchange()
            rec[k] = row
            if k == n - 1:
                break
            step_all(times[k], hs[k])
            if bar is not None and k % 1000 == 0:
                bar.update(1000)
        if bar is not None:
            bar.close()
        names = session.signal_names()
        return Result(t=np.asarray(times), signals={name: rec[:, j] for j, name in enumerate(names)})
    finally:
        session.close()
