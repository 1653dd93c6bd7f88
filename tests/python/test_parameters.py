"""Every declared parameter of every FMU is used: a run with the parameter at another value
differs, in at least one output bit, from the run at its baseline, in both FMI versions. A
parameter that acts only in some configuration is run in that configuration, and its
description in the model description says so. This is the test that fails when a parameter is
ignored (read nowhere, or hard-coded at its default) anywhere between the declaration and the
model."""
import math
import os
import tempfile

import numpy as np
from fmpy.fmi1 import FMICallException
import pytest

from conftest import FMUS
from fmpy import read_model_description

from units import H, VERSIONS, initialised, inputs, path

STEPS = 300

# Parameters that act only in another configuration: the settings that make them act (their
# own baseline included, where 0 means off), and the words of their description that say so.
CONTEXT = {
    ("wmr_plant", "saturate"): ({"u_max": 1.2}, "u_max"),
    ("wmr_plant", "u_max"): ({"saturate": True, "u_max": 1.2}, "saturate"),
    ("wmr_controller", "hgo_eps"): ({"observer": 2}, "observer = 2"),
    # The boundary layer acts while |s| is inside it: a layer wide enough for these inputs.
    ("wmr_controller", "epsilon1"): ({"robust_term": 2, "epsilon1": 1.0}, "robust_term = 2"),
    ("wmr_controller", "epsilon2"): ({"robust_term": 2, "epsilon2": 1.0}, "robust_term = 2"),
    # The lower bound acts once d2_hat is at or under it.
    ("wmr_controller", "delta1"): ({"robust_term": 2, "d2_hat0": 0.0}, "Lower bound"),
    ("wmr_controller", "delta2"): ({"robust_term": 2, "d2_hat0": 0.0}, "Lower bound"),
    # 0 = off: the bandwidth and the zone's width matter once on.
    ("wmr_controller", "prefilter"): ({"prefilter": 10.0}, "0 = off"),
    ("wmr_controller", "s0"): ({"s0": 0.05}, "0 = off"),
    ("wmr_sensor", "quantum_xy"): ({"quantum_xy": 1e-3}, "0 = none"),
    ("wmr_sensor", "quantum_phi"): ({"quantum_phi": 1e-3}, "0 = none"),
    ("wmr_sensor", "seed"): ({"sigma_xy": 1e-3}, "noise"),
    ("wmr_reference", "omega_a"): ({"profile": 2}, "profile 2"),
    ("wmr_reference", "T_omega"): ({"profile": 2, "omega_a": 0.5}, "profile 2"),
    ("wmr_reference", "v_a"): ({"profile": 3}, "profile 3"),
    ("wmr_reference", "T_v"): ({"profile": 3, "v_a": 0.2}, "profile 3"),
    ("wmr_reference", "table"): ({"profile": 4}, "profile 4"),
    ("wmr_reference", "waypoints"): ({"profile": 5}, "profile 5"),
    ("wmr_reference", "v_cruise"): ({"profile": 5}, "profile 5"),
    ("wmr_reference", "a_max"): ({"profile": 5}, "profile 5"),
}

# A table of profile 4 other than the shipped one.
OTHER_TABLE = os.path.join(tempfile.mkdtemp(prefix="wmr-table-"), "other.csv")
with open(OTHER_TABLE, "w") as f:
    f.write("t, v_r, omega_r\n0, 0.1, 0.2\n1, 0.3, -0.1\n")
# Waypoints of profile 5 other than the shipped lap.
OTHER_WAYPOINTS = os.path.join(os.path.dirname(OTHER_TABLE), "other-waypoints.csv")
with open(OTHER_WAYPOINTS, "w") as f:
    f.write("x, y\n0, 0\n1, 0.3\n2, 0\n")

# Limits that act by refusing a profile beyond them: set below the baseline's peak, the
# initialisation fails naming them.
LIMITS = {
    ("wmr_reference", "v_max"): 0.1,
    ("wmr_reference", "omega_max"): 0.5,
}

# Parameters documented as having no effect on this FMU: the run at another value must then be
# bit-identical, and the description says why.
INERT = {
    ("wmr_controller", "K_b"): "not used by the controller",
}

# Values chosen by hand where the rule below would change nothing for a reason of its own.
VALUE = {
    # 1.25 x 0.25 ms still splits a 1 ms step into 4 sub-steps; 0.2 ms makes 5.
    ("wmr_plant", "internal_step"): 2e-4,
    ("wmr_reference", "table"): OTHER_TABLE,
    ("wmr_reference", "waypoints"): OTHER_WAYPOINTS,
    # The lap accelerates at a_max = 0.2 m/s2: within the run a cruise speed is reached only
    # below 0.06 m/s.
    ("wmr_reference", "v_cruise"): 0.03,
    # The test's inputs ask the baseline for a few volts: a limit below them clips.
    ("wmr_baseline", "u_max"): 0.5,
}


def parameters(name):
    md = read_model_description(path("2.0", name))
    return [v for v in md.modelVariables if v.causality == "parameter"]


def other(v, baseline):
    """A valid value other than `baseline` for parameter `v` (a declared max is not reached:
    the exponents' rule 0 < value < 1 is stricter than their declared max = 1)."""
    if v.type == "Boolean":
        return not baseline
    hi = float(v.max) if v.max is not None else math.inf
    if v.type == "Integer":
        return baseline + 1 if baseline + 1 <= hi else baseline - 1
    x = baseline * 1.25 if baseline != 0 else 0.1
    return x if x < hi else baseline * 0.8


def start(v):
    if v.type == "Boolean":
        return v.start == "true"
    if v.type == "String":
        return v.start
    return int(v.start) if v.type == "Integer" else float(v.start)


def run(version, name, params, tag):
    u = initialised(version, name, params, tag)
    out = []
    for k in range(STEPS):
        for n, x in inputs(name, k).items():
            u.set(n, x)
        u.step(k * H, H)
        out.append(u.get(u.outputs()))
    u.close()
    return np.array(out)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", FMUS)
def test_every_parameter_changes_the_outputs(version, name):
    runs = {}
    ignored = []
    for v in parameters(name):
        if (name, v.name) in LIMITS:
            with pytest.raises(FMICallException):
                run(version, name, {v.name: LIMITS[name, v.name]}, v.name)
            continue
        settings, words = CONTEXT.get((name, v.name), ({}, None))
        if words is not None:
            assert words in v.description, f"{v.name}: its description does not say it needs {settings}"
        base = {v.name: start(v), **settings}
        value = VALUE[name, v.name] if (name, v.name) in VALUE else other(v, base[v.name])
        key = tuple(sorted(settings.items()))
        if key not in runs:
            runs[key] = run(version, name, settings, f"base-{len(runs)}")
        changed = run(version, name, {**base, v.name: value}, v.name)
        same = np.array_equal(changed.view(np.uint64), runs[key].view(np.uint64))
        if (name, v.name) in INERT:
            assert INERT[name, v.name] in v.description, v.name
            assert same, f"{v.name} is documented as having no effect on {name}, yet changed an output"
        elif same:
            ignored.append(f"{v.name} = {value} (baseline {base[v.name]}, with {settings})")
    assert not ignored, f"{name} (FMI {version}): no output changed for " + "; ".join(ignored)


def test_every_context_names_a_declared_parameter():
    for (name, p), (settings, _) in CONTEXT.items():
        declared = {v.name for v in parameters(name)}
        assert p in declared and set(settings) <= declared, (name, p)
    for (name, p) in [*VALUE, *INERT, *LIMITS]:
        assert p in {v.name for v in parameters(name)}, (name, p)
