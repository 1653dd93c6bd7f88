"""The scorecard's suite: scenarios (items on the loop's components, a step, or a path of the
trajectory loop) and a Monte Carlo over the plant, read from a TOML file (`suite.toml` beside
this module by default; its comments document the form). Every mistake is a SuiteError naming
the file and the key."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

from ..cosim import MasterError
from ..sweep.spec import Distribution, SpecError, literal, monte_carlo, read_toml
from ..system import System, system_path

DEFAULT = os.path.join(os.path.dirname(__file__), "suite.toml")

# The component the candidate takes the place of (the metrics read its u1, u2 as
# controller.u1, controller.u2).
CONTROLLER = "controller"


class SuiteError(MasterError):
    pass


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    items: tuple = ()  # COMPONENT.NAME=VALUE on the loop's other components
    controller_items: tuple = ()  # NAME=VALUE, for a candidate that declares NAME
    step: float | None = None  # None: the suite's


@dataclass(frozen=True)
class Run:
    """One run of a candidate: scenario `scenario`, Monte Carlo draw `draw` (None outside the
    Monte Carlo)."""

    scenario: Scenario
    draw: int | None
    items: tuple
    stop: float
    step: float


@dataclass
class Suite:
    path: str
    system: System
    stop: float
    step: float
    quick_stop: float
    quick_runs: int
    scenarios: list
    monte_carlo: Scenario | None = None
    mc_runs: int = 0
    mc_seed: int = 0
    mc_draws: dict = field(default_factory=dict)  # name -> Distribution

    def runs(self, quick: bool = False) -> list:
        """Every run of one candidate, scenarios first, then the draws, in a fixed order: the
        same for every candidate and every cluster."""
        stop = self.quick_stop if quick else self.stop
        out = [Run(s, None, s.items, stop, s.step or self.step) for s in self.scenarios]
        if self.monte_carlo is not None:
            n = min(self.quick_runs, self.mc_runs) if quick else self.mc_runs
            columns = {name: d.sample(self.mc_seed, name, n) for name, d in self.mc_draws.items()}
            mc = self.monte_carlo
            for k in range(n):
                drawn = tuple(f"{name}={literal(columns[name][k])}" for name in columns)
                out.append(Run(mc, k, mc.items + drawn, stop, self.step))
        return out

    def names(self) -> list:
        return [s.name for s in self.scenarios] + ([self.monte_carlo.name] if self.monte_carlo else [])


def _number(where, v, positive=True):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v <= 0):
        raise SuiteError(f"{where}: expected a {'positive ' if positive else ''}finite number, got {v!r}")
    return float(v)


def _strings(where, v):
    if not isinstance(v, list) or not all(isinstance(x, str) and "=" in x for x in v):
        raise SuiteError(f"{where}: expected a list of \"NAME=VALUE\" strings")
    return tuple(v)


def _keys(where, table, allowed):
    if not isinstance(table, dict):
        raise SuiteError(f"{where}: expected a table")
    unknown = set(table) - set(allowed)
    if unknown:
        raise SuiteError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} ({', '.join(allowed)})")


def _scenario(where, t, paths: System | None, names: set) -> Scenario:
    _keys(where, t, ("name", "description", "path", "set", "controller_set", "step"))
    name = t.get("name")
    if not isinstance(name, str) or not name.isidentifier():
        raise SuiteError(f"{where}.name: expected a name of letters, digits and _, got {name!r}")
    if name in names:
        raise SuiteError(f"{where}.name: {name!r} is given twice")
    names.add(name)
    items = _strings(f"{where}.set", t.get("set", []))
    if any(i.split(".", 1)[0] == CONTROLLER for i in items):
        raise SuiteError(f"{where}.set: items on the {CONTROLLER} go in controller_set (the candidate may not have them)")
    description = t.get("description", "")
    if "path" in t:
        if paths is None:
            raise SuiteError(f"{where}.path: the suite names no [suite] paths system")
        try:
            pset = paths.parameter_sets[t["path"]]
        except (KeyError, TypeError):
            raise SuiteError(f"{where}.path: {paths.origin} has no parameter set {t['path']!r} "
                             f"(one of {', '.join(paths.parameter_sets)})") from None
        path_items = tuple(i for i in pset["items"] if i.split(".", 1)[0] != CONTROLLER)
        items = path_items + items
        description = description or pset["description"]
    if not isinstance(description, str) or not description:
        raise SuiteError(f"{where}.description: expected a sentence saying what the scenario is")
    step = _number(f"{where}.step", t["step"]) if "step" in t else None
    return Scenario(name, description, items, _strings(f"{where}.controller_set", t.get("controller_set", [])), step)


def parse(data: dict, path: str = "<suite>") -> Suite:
    _keys(path, data, ("suite", "scenario", "monte_carlo"))
    s = data.get("suite")
    _keys(f"{path}: [suite]", s, ("system", "paths", "stop", "step", "quick_stop", "quick_runs"))
    system = System.load(system_path(s.get("system", "wmr_trajectory_hil_loop")))
    if CONTROLLER not in [c.name for c in system.components]:
        raise SuiteError(f"{path}: suite.system {system.origin} has no component {CONTROLLER!r} for the candidate")
    paths = System.load(system_path(s["paths"])) if "paths" in s else None
    quick_runs = s.get("quick_runs", 4)
    if isinstance(quick_runs, bool) or not isinstance(quick_runs, int) or quick_runs < 1:
        raise SuiteError(f"{path}: suite.quick_runs: expected a positive integer, got {quick_runs!r}")
    suite = Suite(path, system, _number(f"{path}: suite.stop", s.get("stop", 20.0)),
                  _number(f"{path}: suite.step", s.get("step", 1e-3)),
                  _number(f"{path}: suite.quick_stop", s.get("quick_stop", 10.0)), quick_runs, [])
    names: set = set()
    scenarios = data.get("scenario", [])
    if not isinstance(scenarios, list) or not scenarios:
        raise SuiteError(f"{path}: no [[scenario]]")
    for k, t in enumerate(scenarios):
        suite.scenarios.append(_scenario(f"{path}: scenario[{k}]", t, paths, names))
    if "monte_carlo" in data:
        mc = data["monte_carlo"]
        where = f"{path}: monte_carlo"
        try:
            suite.mc_runs, suite.mc_seed, suite.mc_draws = monte_carlo(where, mc, extra=("name", "description", "set"))
        except SpecError as e:
            raise SuiteError(str(e)) from None
        for name in suite.mc_draws:
            if name.split(".", 1)[0] == CONTROLLER:
                raise SuiteError(f"{where}.parameters: {name!r}: the draws are of the loop, not of the candidate")
        base = {k: mc[k] for k in ("name", "description", "set") if k in mc}
        suite.monte_carlo = _scenario(where, base, paths, names)
    return suite


def load(path: str | None = None) -> Suite:
    path = path or DEFAULT
    return parse(read_toml(path, SuiteError), path)


__all__ = ["Suite", "Scenario", "Run", "SuiteError", "Distribution", "load", "parse", "DEFAULT", "CONTROLLER"]
