"""A controller to score: any FMI 2.0 or 3.0 Co-Simulation FMU with the controller's interface
(the measured pose and the reference robot in, two voltages out), checked when it is named, and the
loop it is scored in (the suite's system with the candidate in the controller's place), packed
for the cluster. A candidate written in Python (PythonFMU) runs in the same engine with a
Python runtime lent to it ([`engine.python_runtime`])."""
from __future__ import annotations

import hashlib
import json
import os
import re
import zipfile
from dataclasses import dataclass

from ..cosim import MasterError
from ..sweep import engine
from .suite import CONTROLLER, Suite

# The interface a candidate must have: Real inputs and outputs by name.
INPUTS = ("x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref")
OUTPUTS = ("u1", "u2")
# With an Integer parameter of this name, the candidate is told to follow the reference inputs
# (the paper's controller and the baseline: 1 = their own reference robot, 2 = the inputs).
FOLLOW = ("reference", 2)
INTERFACE = (f"inputs {', '.join(INPUTS)} and outputs {', '.join(OUTPUTS)} (Real; FMI 3.0: Float64), "
             f"FMI 2.0 or 3.0 Co-Simulation")
# Per FMI version: the type names of a number and of an integer, and the folder of the Linux
# x86-64 binary the engine loads.
VERSIONS = {"2.0": ("Real", "Integer", "linux64"), "3.0": ("Float64", "Int32", "x86_64-linux")}


@dataclass(frozen=True)
class Candidate:
    label: str
    path: str
    items: tuple  # NAME=VALUE on the candidate, as given
    model_identifier: str
    parameters: frozenset  # names of its parameters
    sha256: str
    python: bool = False  # its binary needs a Python host
    platform: str = "linux64"  # the folder of binaries/ the engine loads (FMI 2.0: linux64)

    @property
    def fmu_name(self) -> str:
        """The candidate's name in its loop: the file's stem (`<fmu>.fmu` in a package)."""
        return os.path.basename(self.path)[: -len(".fmu")]

    def items_for(self, scenario) -> list:
        """The candidate's items for a run of `scenario`: `reference` = 2 if it has that
        parameter, the scenario's controller items it has parameters for, then its own."""
        mine = [f"{FOLLOW[0]}={FOLLOW[1]}"] if FOLLOW[0] in self.parameters else []
        mine += [i for i in scenario.controller_items if i.split("=", 1)[0] in self.parameters]
        return [f"{CONTROLLER}.{i}" for i in mine + list(self.items)]


def parse(text: str) -> tuple:
    """`[LABEL=]PATH[,NAME=VALUE...]` as (label, path, items); the label defaults to the
    file's stem, with the items appended."""
    head, *items = [p.strip() for p in text.split(",")]
    for i in items:
        if "=" not in i or not i.split("=", 1)[0]:
            raise MasterError(f"--controller {text}: {i!r} is not NAME=VALUE")
    label, path = head.split("=", 1) if "=" in head else ("", head)
    if not path.endswith(".fmu"):
        raise MasterError(f"--controller {text}: {path!r} is not an .fmu file")
    stem = os.path.basename(path)[:-4]
    return label or ",".join([stem, *items]), path, tuple(items)


def check(text: str, suite: Suite) -> Candidate:
    """The candidate named by `text` ([`parse`]), its interface checked: an FMU without it is
    refused with every missing or wrong variable named."""
    from fmpy import read_model_description

    label, path, items = parse(text)
    if not os.path.isfile(path):
        raise MasterError(f"--controller {text}: {path}: no such file")
    try:
        md = read_model_description(path)
    except Exception as e:  # a broken archive or description, in any of fmpy's words
        raise MasterError(f"{path}: not an FMU fmpy can read ({e})") from None
    if md.fmiVersion not in VERSIONS or md.coSimulation is None:
        raise MasterError(f"{path}: FMI {md.fmiVersion} {'Co-Simulation' if md.coSimulation else 'without Co-Simulation'}; "
                          f"the scorecard runs FMI 2.0 and 3.0 Co-Simulation FMUs")
    real, integer, platform = VERSIONS[md.fmiVersion]
    by_name = {v.name: v for v in md.modelVariables}
    wrong = []
    for names, causality in ((INPUTS, "input"), (OUTPUTS, "output")):
        for n in names:
            v = by_name.get(n)
            if v is None:
                wrong.append(f"no {causality} {n}")
            elif v.causality != causality or v.type != real:
                wrong.append(f"{n} is a {v.type} {v.causality}, not a {real} {causality}")
    if wrong:
        raise MasterError(f"{path}: not a controller the scorecard can run: {'; '.join(wrong)} (needs {INTERFACE})")
    parameters = frozenset(v.name for v in md.modelVariables if v.causality == "parameter")
    follow = by_name.get(FOLLOW[0])
    if follow is not None and (follow.causality != "parameter" or follow.type != integer):
        raise MasterError(f"{path}: {FOLLOW[0]} is a {follow.type} {follow.causality}; the scorecard sets an {integer} "
                          f"parameter {FOLLOW[0]} = {FOLLOW[1]} (follow the reference inputs)")
    for i in items:
        if i.split("=", 1)[0] not in parameters:
            raise MasterError(f"--controller {text}: {path} has no parameter {i.split('=', 1)[0]!r}")
    identifier = md.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    binary = f"binaries/{platform}/{identifier}.so"
    if binary not in names:
        has = sorted(n for n in names if n.startswith("binaries/") and not n.endswith("/"))
        raise MasterError(f"{path}: no binary for Linux x86-64 ({binary}), which the scorecard's engine loads; "
                          f"the archive has {', '.join(has) or 'no binaries'}")
    others = {c.fmu for c in suite.system.components if c.name != CONTROLLER}
    stem = os.path.basename(path)[:-4]
    if stem in others:
        raise MasterError(f"{path}: named like the loop's {stem}.fmu; rename the candidate's file")
    with open(path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    return Candidate(label, os.path.abspath(path), items, identifier, parameters, digest, PYTHONFMU_MARK in names,
                     platform)


# What every FMU PythonFMU builds carries: the name of its Python class, beside the script.
PYTHONFMU_MARK = "resources/slavemodule.txt"
# The dynamic loader's words, as either version's import reports them.
_UNDEFINED = re.compile(r"(?P<lib>\S+?): undefined symbol: (?P<symbol>\S+)")
_MISSING = re.compile(r"(?P<lib>[^\s:]+): cannot open shared object file")


def needs_python(message: str) -> bool:
    """Whether an engine's refusal is a binary asking for the Python runtime's symbols."""
    m = _UNDEFINED.search(message or "")
    return bool(m) and m.group("symbol").lstrip("_").startswith("Py")


def load_error(c: Candidate, message: str) -> str | None:
    """A binary that did not load, said in the user's terms (which file, which symbol or
    library, what to do), or None if `message` is not a loader's."""
    binary = f"binaries/{c.platform}/{c.model_identifier}.so"
    m = _UNDEFINED.search(message or "")
    if m:
        symbol = m.group("symbol")
        if symbol.lstrip("_").startswith("Py"):
            host = ("even with this Python's runtime lent to it" if c.python else "")
            return (f"{c.path}: its binary {binary} needs the Python runtime's symbol {symbol} {host}".rstrip()
                    + ": it was built for another Python; rebuild it (pythonfmu build) with the Python that runs the "
                      "scorecard")
        return (f"{c.path}: its binary {binary} needs the symbol {symbol}, which no library loaded with it provides: "
                f"link the binary with the library that defines it")
    m = _MISSING.search(message or "")
    if m:
        return (f"{c.path}: its binary {binary} needs the library {m.group('lib')}, which is not installed on this "
                f"machine (nor on the workers, presumably): install it, or link the binary without it")
    return None


def _toml(v) -> str:
    return json.dumps(v) if isinstance(v, str) else repr(v)


def system_text(suite: Suite, candidate: Candidate) -> str:
    """The suite's system as a TOML system file with `candidate`'s FMU as its controller and
    one empty parameter set, `candidate` (every value travels as a request's items): the same
    for every candidate of one file."""
    s = suite.system
    lines = [f"name = {_toml(s.name + '_scorecard')}",
             f"description = {_toml(f'{s.description}; the controller is {os.path.basename(candidate.path)}')}",
             "", "[experiment]"]
    lines += [f"{k} = {_toml(float(s.experiment[k]))}" for k in ("start", "stop", "step")]
    for c in s.components:
        fmu = candidate.fmu_name if c.name == CONTROLLER else c.fmu
        lines += ["", "[[component]]", f"name = {_toml(c.name)}", f"fmu = {_toml(fmu)}",
                  f"signal_prefix = {_toml(c.signal_prefix)}"]
    for a, b in s.connections:
        lines += ["", "[[connection]]", f"from = {_toml(a)}", f"to = {_toml(b)}"]
    lines += ["", "[[parameter_set]]", 'name = "candidate"',
              'description = "The components\' defaults; each run sets its scenario\'s items"', "values = {}", ""]
    return "\n".join(lines)


def package(suite: Suite, candidate: Candidate, fmu_dir: str, folder: str) -> engine.Package:
    """The Package of `candidate`'s loop (its FMU, the loop's others from `fmu_dir`), its
    system file written into `folder` on the way."""
    path = os.path.join(folder, f"{candidate.fmu_name}-{candidate.sha256[:12]}.toml")
    with open(path, "w") as f:
        f.write(system_text(suite, candidate))
    fmus = [os.path.join(fmu_dir, f"{c.fmu}.fmu") for c in suite.system.components if c.name != CONTROLLER]
    return engine.Package.of(path, fmus + [candidate.path], python=candidate.python)
