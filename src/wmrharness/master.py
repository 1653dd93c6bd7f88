"""A co-simulation master on fmpy for the systems of `systems/*.toml` (the wiring of the closed
loop of section V lives there, not here), Gauss-Seidel by default.

Per communication point, components are visited in the system's order: each first gets the
inputs fed by components visited before it (so a direct-feedthrough output reflects them), then
its outputs are read; inputs fed by later components are set after every component was read and
held over the step; then every component steps from t to t + h. The Rust master (wmr-cosim, over
the wmr-system crate) makes the same calls in the same order, so both give the same signals.
"""
from __future__ import annotations

import ctypes
import math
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

from . import paths
from .system import Binding, MasterError, System, show  # noqa: F401 (re-exported)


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

    def outputs(self):
        """The names of the Real outputs, in model-variable order."""
        return [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]

    def set(self, name: str, value):
        var = self.vars[name]
        if var.type == "Integer":
            self.slave.setInteger([var.valueReference], [int(value)])
        elif var.type == "Boolean":
            self.slave.setBoolean([var.valueReference], [bool(value)])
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


def resolve(system: System, fmus, b: Binding):
    """A binding checked against the component's description: (fmu, name, value of the declared
    type), or a MasterError naming what was wrong (the messages of the Rust master)."""
    comp = system.components[b.component].name
    text = b.value if isinstance(b.value, str) else show(b.value)
    key = f"{comp}.{b.name}={text}"
    var = fmus[b.component].vars.get(b.name)
    if var is None or var.causality != "parameter":
        raise MasterError(f"--set {key!r}: {comp} has no parameter named {b.name!r}")
    v = b.value
    if var.type == "Integer":
        if isinstance(v, bool) or not isinstance(v, int):
            raise MasterError(f"--set {key!r}: {text!r} is not an integer")
    elif var.type == "Real":
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise MasterError(f"--set {key!r}: {text!r} is not a number")
        v = float(v)
        if not math.isfinite(v):
            raise MasterError(f"--set {key!r}: {text!r} is not a finite number")
    elif var.type == "Boolean":
        if not isinstance(v, bool):
            raise MasterError(f"--set {key!r}: {text!r} is not true or false")
    else:
        raise MasterError(f"--set {key!r}: String parameters are not set by this master")
    return fmus[b.component], b.name, v


class _Group:
    """The inputs of one component set in one phase: value references, and per input the
    (component, output index) it comes from."""

    def __init__(self):
        self.vrs, self.sources = [], []

    def freeze(self):
        n = len(self.vrs)
        self.c_vrs = (ctypes.c_uint * n)(*self.vrs)
        self.values = (ctypes.c_double * n)()
        self.n = n


# How the exchange is ordered, as wmr-cosim's --scheme: Gauss-Seidel (this module's docstring),
# Jacobi (every output read, then every input set: masters that step every FMU at once), and
# Jacobi with every output read again after the inputs were set.
SCHEMES = ("gauss-seidel", "jacobi", "jacobi-reread")


class Session:
    """A system's FMUs initialised and wired: `exchange()` at a communication point, `step(t, h)`
    over a step, `close()` at the end. FMUs handed in (`fmus`) are used as they are and left
    open; otherwise they are instantiated from `fmu_dir` and freed by `close()`. `scheme` is one
    of SCHEMES."""

    def __init__(self, system: System, bindings, stop=None, fmu_dir=None, fmus=None, scheme="gauss-seidel"):
        if scheme not in SCHEMES:
            raise MasterError(f"unknown scheme {scheme!r} ({', '.join(SCHEMES)})")
        self.system = system
        self.scheme = scheme
        self.owned = fmus is None
        if fmus is None:
            fmus = []
            try:
                for c in system.components:
                    fmus.append(Fmu(os.path.join(fmu_dir or paths.fmu_dir(), f"{c.fmu}.fmu"), c.name))
            except Exception:
                for f in fmus:
                    f.close()
                raise
        self.fmus = list(fmus)
        try:
            self._wire()
            self._initialize(bindings, stop)
        except Exception:
            self.close()
            raise

    def _wire(self):
        self.read = [f.outputs() for f in self.fmus]
        early = [_Group() for _ in self.fmus]
        late = [_Group() for _ in self.fmus]
        for src_key, dst_key in self.system.connections:
            src, out = self.system.endpoint(src_key)
            dst, inp = self.system.endpoint(dst_key)
            if out not in self.read[src]:
                raise MasterError(f"connection {src_key} -> {dst_key}: no output {out!r}")
            g = early[dst] if src < dst else late[dst]
            g.vrs.append(self.fmus[dst].vr([inp])[0])
            g.sources.append((src, self.read[src].index(out)))
        # Every component's outputs are a slice of one buffer, so a row is recorded in one copy.
        widths = [len(r) for r in self.read]
        self.buffer = (ctypes.c_double * max(1, sum(widths)))()
        self.row = np.ctypeslib.as_array(self.buffer)[: sum(widths)]
        offsets = np.cumsum([0] + widths)
        self.outputs = [(ctypes.c_double * w).from_buffer(self.buffer, 8 * int(o)) for w, o in zip(widths, offsets)]
        # The exchange as a flat plan of (component, C function, arguments, copies before it):
        # the fmpy wrappers raise FMICallException on a refusal.
        plan = []

        def add_set(i, g):
            if g.vrs:
                g.freeze()
                s = self.fmus[i].slave
                copies = [(g.values, j, self.outputs[c], k) for j, (c, k) in enumerate(g.sources)]
                plan.append((i, s.fmi2SetReal, (s.component, g.c_vrs, g.n, g.values), copies))

        def add_get(i):
            s = self.fmus[i].slave
            c_vrs = (ctypes.c_uint * widths[i])(*self.fmus[i].vr(self.read[i]))
            plan.append((i, s.fmi2GetReal, (s.component, c_vrs, widths[i], self.outputs[i]), ()))

        n = len(self.fmus)
        if self.scheme == "gauss-seidel":
            for i in range(n):
                add_set(i, early[i])
                add_get(i)
            for i in range(n):
                add_set(i, late[i])
        else:
            # Jacobi: every output read, then every input set from those values (one group
            # per component); jacobi-reread then reads every output again.
            for i in range(n):
                add_get(i)
            for i in range(n):
                both = _Group()
                for g in (early[i], late[i]):
                    both.vrs += g.vrs
                    both.sources += g.sources
                add_set(i, both)
            if self.scheme == "jacobi-reread":
                for i in range(n):
                    add_get(i)
        self._plan = plan
        self._steps = [(i, f.slave.fmi2DoStep, f.slave.component) for i, f in enumerate(self.fmus)]

    def _call(self, i, f, *args):
        try:
            f(*args)
        except FMICallException as e:
            raise self.fmus[i].refusal(str(e)) from None

    def _initialize(self, bindings, stop):
        t0 = float(self.system.experiment["start"])
        for i, f in enumerate(self.fmus):
            self._call(i, f.slave.setupExperiment, None, t0, None if stop is None else float(stop))
        for b in bindings:
            fmu, name, value = resolve(self.system, self.fmus, b)
            self._call(self.fmus.index(fmu), fmu.set, name, value)
        for i, f in enumerate(self.fmus):
            self._call(i, f.slave.enterInitializationMode)
        self.exchange()
        for i, f in enumerate(self.fmus):
            self._call(i, f.slave.exitInitializationMode)
            f.running = True

    def exchange(self):
        """Sets and reads every connected variable at the present communication point."""
        i = 0
        try:
            for i, fn, args, copies in self._plan:
                for dst, j, src, k in copies:
                    dst[j] = src[k]
                fn(*args)
        except FMICallException as e:
            raise self.fmus[i].refusal(str(e)) from None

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
        return [f"{c.signal_prefix}{o}" for c, outs in zip(self.system.components, self.read) for o in outs]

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


def _number(x) -> str:
    """A float as Rust's Display writes the usual ones (1, 0.5, 0.001)."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def communication_points(stop, step, steps=None, start=0.0):
    """Times and step sizes from `start` (the system's start time) to `stop`: uniform points are
    start + k*h and every step is exactly h (no accumulated rounding); a variable pattern
    `steps` is repeated and accumulated. The rules and messages are wmr-cosim's."""
    if not (np.isfinite(step) and step > 0):
        raise MasterError(f"--step {_number(step)}: the communication step must be a positive number")
    if not (np.isfinite(stop) and stop > start):
        raise MasterError(f"--stop {_number(stop)}: the stop time must be a number after the start time "
                          f"{_number(start)}")
    if (step if steps is None else steps[0]) > (stop - start) * (1 + 1e-9):
        raise MasterError(f"--step {_number(step)} is longer than the run ({_number(start)} to {_number(stop)} s): "
                          "no step would be taken")
    if steps is None:
        n = int(round((stop - start) / step))
        return (start + np.arange(n + 1) * step).tolist(), [float(step)] * n
    pattern = np.asarray(steps, dtype=float)
    reps = int(np.ceil((stop - start) / pattern.sum())) + 1
    hs = np.tile(pattern, reps)
    times = start + np.concatenate([[0.0], np.cumsum(hs)])
    times = times[times <= stop + 1e-9 * max(1.0, abs(stop))]  # the FMUs' own time tolerance
    return times.tolist(), hs[: len(times) - 1].tolist()


def run(fmu_dir=None, stop: float = 20.0, step: float = 1e-3, parameter_set: str = "proposed",
        sets=(), steps=None, progress: bool = False, fmus=None, system: System | None = None,
        scheme: str = "gauss-seidel") -> Result:
    """Runs `system` (the closed loop of section V by default) from 0 to `stop` with parameter set
    `parameter_set` and the `component.NAME=VALUE` overrides `sets`, exchanging under `scheme`."""
    system = system or System.load()
    times, hs = communication_points(stop, step, steps, start=float(system.experiment["start"]))
    bindings = system.bindings(parameter_set, sets)
    session = Session(system, bindings, stop=times[-1], fmu_dir=fmu_dir, fmus=fmus, scheme=scheme)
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
