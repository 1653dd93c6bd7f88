"""Every declared bound and every rule of the models' parameter checks, at the values just
inside and just outside, through the C ABI of both FMI versions. A value outside a declared
bound is refused by the setter, naming the variable; a value on it is taken. A rule the
declaration cannot state (a strict bound, a relation between parameters) is checked at
ExitInitializationMode: the value on its edge is refused there, naming the parameter, and the
value just inside it initialises."""
import math
import sys

import pytest

from conftest import FMUS
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from units import VERSIONS, Unit, path

TINY = sys.float_info.min  # a declared min of the smallest positive number means "> 0"

# Rules of the models' validate() that no declared bound states: (FMU, parameter, the value on
# the rule's edge, the value just inside, the words of the refusal).
M, D = 32.0, 0.3
EDGE = M * D * D  # I - m d^2 > 0, computed as the models do
RULES = [
    ("wmr_plant", "I", EDGE, math.nextafter(EDGE, math.inf), "must exceed m*d^2"),
    ("wmr_controller", "I", EDGE, math.nextafter(EDGE, math.inf), "must exceed m*d^2"),
    ("wmr_controller", "l2", 0.5, math.nextafter(0.5, math.inf), "must be > 1/2"),
    ("wmr_controller", "gamma1", 1.0, math.nextafter(1.0, 0.0), "0 < value < 1"),
    ("wmr_controller", "gamma2", 1.0, math.nextafter(1.0, 0.0), "0 < value < 1"),
    ("wmr_controller", "rho", 1.0, math.nextafter(1.0, 0.0), "0 < value < 1"),
    ("wmr_controller", "fuzzy_c2", -1.25, math.nextafter(-1.25, math.inf), "fuzzy_c1 < fuzzy_c2 < fuzzy_c3"),
    ("wmr_controller", "fuzzy_c2", 1.25, math.nextafter(1.25, -math.inf), "fuzzy_c1 < fuzzy_c2 < fuzzy_c3"),
]


def attempt(version, name, settings):
    """("set", message) if a setter refused, ("init", message) if initialisation did, or
    ("ok", "")."""
    log = []
    u = Unit(path(version, name), "bounds", messages=log)

    def error():
        return next((m for s, m in reversed(log) if s == 3), "")
    try:
        for n, v in settings.items():
            try:
                u.set(n, v)
            except FMICallException:
                return "set", error()
        try:
            u.fmu.exitInitializationMode()
        except FMICallException:
            return "init", error()
        return "ok", ""
    finally:
        u.fmu.freeInstance()


def bounded(name):
    md = read_model_description(path("2.0", name))
    return [v for v in md.modelVariables if v.causality == "parameter" and (v.min is not None or v.max is not None)]


def edges(v):
    """(just outside, on the bound) for each declared bound of `v`."""
    out = []
    if v.type == "Integer":
        if v.min is not None:
            out.append((int(v.min) - 1, int(v.min)))
        if v.max is not None:
            out.append((int(v.max) + 1, int(v.max)))
        return out
    if v.min is not None:
        lo = float(v.min)
        out.append((0.0 if lo == TINY else math.nextafter(lo, -math.inf), lo))
    if v.max is not None:
        hi = float(v.max)
        out.append((math.nextafter(hi, math.inf), hi))
    return out


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", FMUS)
def test_declared_bounds_refuse_just_outside_and_take_the_bound(version, name):
    checked = 0
    for v in bounded(name):
        for outside, on in edges(v):
            where, why = attempt(version, name, {v.name: outside})
            assert where == "set" and f"`{v.name}`" in why and "outside its range" in why, (v.name, outside, why)
            where, why = attempt(version, name, {v.name: on})
            assert where != "set", (v.name, on, why)
            checked += 1
    assert checked >= {"wmr_plant": 9, "wmr_controller": 42, "wmr_sensor": 7, "wmr_reference": 5,
                       "wmr_baseline": 16}[name], checked


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name, var, edge, inside, words", RULES)
def test_rules_beyond_the_declaration_refuse_their_edge_at_initialisation(version, name, var, edge, inside, words):
    where, why = attempt(version, name, {var: edge})
    assert where == "init", (var, edge, where, why)
    assert f"`{var}`" in why and words in why, why
    assert attempt(version, name, {var: inside}) == ("ok", ""), (var, inside)


def test_the_rules_start_from_the_declared_defaults():
    """The edges above are computed from these starts: a changed default must change them."""
    starts = {v.name: float(v.start) for v in read_model_description(path("2.0", "wmr_controller")).modelVariables
              if v.name in ("m", "d", "fuzzy_c1", "fuzzy_c3")}
    assert starts == {"m": M, "d": D, "fuzzy_c1": -1.25, "fuzzy_c3": 1.25}
