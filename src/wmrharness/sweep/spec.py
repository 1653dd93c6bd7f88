"""A sweep specification (TOML, read with tomllib): the system and experiment, then either a
grid or Monte-Carlo draws over component parameters. `examples/README.md` documents the
format; this module checks it and expands it into runs.

Runs are made here, on the client, before anything is sent to a worker: run k's values depend
only on the spec (and its seed), never on the number of workers or the batch size. A drawn
parameter has a random stream of its own, seeded by (seed, CRC-32 of its name), so adding a
parameter to a spec leaves the draws of the others as they were.
"""
from __future__ import annotations

import itertools
import math
import os
import tomllib
import zlib
from dataclasses import dataclass, field

import numpy as np

from ..system import MasterError, System, system_path

SCHEMES = ("gauss-seidel", "jacobi")


@dataclass(frozen=True)
class Run:
    index: int
    values: dict  # "component.NAME" -> int, float or bool, in the spec's order


@dataclass
class Spec:
    path: str
    system_path: str
    system: System
    parameter_set: str
    stop: float
    step: float
    scheme: str = "gauss-seidel"
    sets: list = field(default_factory=list)  # COMPONENT.NAME=VALUE applied to every run
    kind: str = "grid"  # "grid" or "monte_carlo"
    grid: dict = field(default_factory=dict)  # name -> list of values
    draws: dict = field(default_factory=dict)  # name -> Distribution
    runs_count: int = 0
    seed: int = 0

    @property
    def varied(self) -> list:
        return list(self.grid if self.kind == "grid" else self.draws)

    def runs(self) -> list:
        if self.kind == "grid":
            names = list(self.grid)
            combos = itertools.product(*(self.grid[n] for n in names))
            return [Run(k, dict(zip(names, c))) for k, c in enumerate(combos)]
        columns = {n: d.sample(self.seed, n, self.runs_count) for n, d in self.draws.items()}
        return [Run(k, {n: columns[n][k] for n in columns}) for k in range(self.runs_count)]

    def request(self, run: Run) -> dict:
        """The batch engine's request for one run (see wmr-cosim/src/batch.rs)."""
        items = list(self.sets) + [f"{n}={literal(v)}" for n, v in run.values.items()]
        return {"id": run.index, "parameter_set": self.parameter_set, "set": items,
                "stop": self.stop, "step": self.step, "scheme": self.scheme}


def literal(v) -> str:
    """A value as a --set item writes it (floats round-trip exactly)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v)


@dataclass(frozen=True)
class Distribution:
    kind: str
    args: tuple

    def sample(self, seed: int, name: str, n: int) -> list:
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        if self.kind == "normal":
            return [float(x) for x in rng.normal(self.args[0], self.args[1], n)]
        if self.kind == "uniform":
            return [float(x) for x in rng.uniform(self.args[0], self.args[1], n)]
        if self.kind == "integers":
            return [int(x) for x in rng.integers(self.args[0], self.args[1], n, endpoint=True)]
        values = self.args[0]
        return [values[int(i)] for i in rng.integers(0, len(values), n)]


class SpecError(MasterError):
    pass


def _number(where, v, positive=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SpecError(f"{where}: expected a finite number, got {v!r}")
    if positive and v <= 0:
        raise SpecError(f"{where}: must be positive, got {v!r}")
    return v


def _value(where, v):
    if isinstance(v, bool):
        return v
    return _number(where, v)


def _distribution(where, d) -> Distribution:
    if not isinstance(d, dict) or "dist" not in d:
        raise SpecError(f"{where}: expected a table with dist = normal, uniform, integers or choice")
    kind = d["dist"]
    keys = {"normal": ({"mean"}, {"sd", "rel_sd"}), "uniform": ({"low", "high"}, set()),
            "integers": ({"low", "high"}, set()), "choice": ({"values"}, set())}
    if kind not in keys:
        raise SpecError(f"{where}: unknown dist {kind!r} (normal, uniform, integers or choice)")
    needed, one_of = keys[kind]
    given = set(d) - {"dist"}
    unknown = given - needed - one_of
    if unknown:
        raise SpecError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} for dist = {kind!r}")
    missing = needed - given
    if missing or (one_of and len(given & one_of) != 1):
        want = sorted(needed) + ([" or ".join(sorted(one_of))] if one_of else [])
        raise SpecError(f"{where}: dist = {kind!r} needs {', '.join(want)}")
    if kind == "normal":
        mean = _number(f"{where}.mean", d["mean"])
        sd = (_number(f"{where}.sd", d["sd"]) if "sd" in d
              else abs(mean) * _number(f"{where}.rel_sd", d["rel_sd"]))
        if sd < 0:
            raise SpecError(f"{where}: the standard deviation must not be negative")
        return Distribution(kind, (float(mean), float(sd)))
    if kind == "choice":
        values = d["values"]
        if not isinstance(values, list) or not values:
            raise SpecError(f"{where}.values: expected a non-empty list")
        return Distribution(kind, ([_value(f"{where}.values[{i}]", v) for i, v in enumerate(values)],))
    low = _number(f"{where}.low", d["low"])
    high = _number(f"{where}.high", d["high"])
    if kind == "integers" and not all(isinstance(x, int) for x in (low, high)):
        raise SpecError(f"{where}: dist = 'integers' needs integer low and high")
    if high < low:
        raise SpecError(f"{where}: high ({high!r}) is below low ({low!r})")
    return Distribution(kind, (low, high))


def monte_carlo(where, mc, extra=()) -> tuple:
    """A [monte_carlo] table (runs, seed, parameters, and the keys `extra` left to the
    caller) checked, as (runs, seed, {name: Distribution}); mistakes are SpecErrors naming
    `where`."""
    if not isinstance(mc, dict):
        raise SpecError(f"{where}: expected a table")
    allowed = ("runs", "seed", "parameters", *extra)
    for key in mc:
        if key not in allowed:
            raise SpecError(f"{where}: unknown key {key!r} ({', '.join(allowed)})")
    runs = mc.get("runs")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise SpecError(f"{where}.runs: expected a positive integer, got {runs!r}")
    seed = mc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SpecError(f"{where}.seed: expected a non-negative integer, got {seed!r}")
    params = mc.get("parameters")
    if not isinstance(params, dict) or not params:
        raise SpecError(f"{where}.parameters names no parameter")
    return runs, seed, {name: _distribution(f"{where}.parameters.{name!r}", d) for name, d in params.items()}


def _system_path(where, name, spec_dir):
    """A system by name (systems/<name>.toml) or a path (relative to the spec's folder)."""
    if not isinstance(name, str) or not name:
        raise SpecError(f"{where}: expected the name of a system of systems/ or a path to one")
    if name.endswith(".toml"):
        return os.path.normpath(os.path.join(spec_dir, name))
    return system_path(name)


def parse(data: dict, path: str = "<spec>") -> Spec:
    """A spec from its TOML tables; every mistake is a SpecError naming the key."""
    known = {"sweep", "grid", "monte_carlo"}
    for key in data:
        if key not in known:
            raise SpecError(f"{path}: unknown table [{key}] (sweep, grid, monte_carlo)")
    s = data.get("sweep")
    if not isinstance(s, dict):
        raise SpecError(f"{path}: missing [sweep] table")
    allowed = {"system", "parameter_set", "stop", "step", "scheme", "set"}
    for key in s:
        if key not in allowed:
            raise SpecError(f"{path}: [sweep] has unknown key {key!r} ({', '.join(sorted(allowed))})")
    system_path = _system_path(f"{path}: sweep.system", s.get("system", "wmr_closed_loop"), os.path.dirname(path))
    system = System.load(system_path)
    pset = s.get("parameter_set", "proposed")
    scheme = s.get("scheme", "gauss-seidel")
    if scheme not in SCHEMES:
        raise SpecError(f"{path}: sweep.scheme {scheme!r}: one of {', '.join(SCHEMES)}")
    sets = s.get("set", [])
    if not isinstance(sets, list) or not all(isinstance(x, str) for x in sets):
        raise SpecError(f"{path}: sweep.set: expected a list of \"COMPONENT.NAME=VALUE\" strings")
    spec = Spec(path=path, system_path=system_path, system=system, parameter_set=pset,
                stop=float(_number(f"{path}: sweep.stop", s.get("stop", 20.0), positive=True)),
                step=float(_number(f"{path}: sweep.step", s.get("step", 1e-3), positive=True)),
                scheme=scheme, sets=list(sets))
    if ("grid" in data) == ("monte_carlo" in data):
        raise SpecError(f"{path}: give either a [grid] or a [monte_carlo] table")
    if "grid" in data:
        spec.kind = "grid"
        if not data["grid"]:
            raise SpecError(f"{path}: [grid] names no parameter")
        for name, values in data["grid"].items():
            where = f"{path}: grid.{name!r}"
            if not isinstance(values, list) or not values:
                raise SpecError(f"{where}: expected a non-empty list of values")
            spec.grid[name] = [_value(f"{where}[{i}]", v) for i, v in enumerate(values)]
    else:
        spec.kind = "monte_carlo"
        spec.runs_count, spec.seed, spec.draws = monte_carlo(f"{path}: monte_carlo", data["monte_carlo"])
    return spec


def read_toml(path: str, error=None) -> dict:
    """The tables of the TOML file at `path`; a file that cannot be read or parsed is an
    `error` (SpecError by default) naming it."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise (error or SpecError)(f"{path}: {e}") from None


def load(path: str) -> Spec:
    """The specification at `path`, or, for a bare file name that is no file here, the shipped
    example of that name (`examples/` of the checkout or of the installed release)."""
    if not os.path.exists(path) and os.path.basename(path) == path:
        from .. import paths

        shipped = os.path.join(paths.examples_dir(), path)
        if os.path.exists(shipped):
            path = shipped
    return parse(read_toml(path), path)


def check_parameters(spec: Spec, fmu_dir: str):
    """The spec's first run resolved against the FMUs of `fmu_dir` as every run will be
    (`master.plan`: the parameter set, the fixed items, and every varied name a parameter of its
    component taking its value), so that a misspelt name or set is one error now, not a failed
    row per run."""
    from .. import master

    first = spec.request(spec.runs()[0])
    try:
        master.plan(spec.system_path, spec.parameter_set, first["set"], spec.stop, spec.step, spec.scheme, fmu_dir)
    except MasterError as e:
        raise SpecError(f"{spec.path}: {e}") from None
