"""The interface tables of docs/interface.md, generated from the built FMUs' modelDescription.xml (which
comes from the variable declarations), so the page cannot drift from the binaries."""
from __future__ import annotations

import os
import re

from fmpy import read_model_description

from .system import System


def _start(v) -> str:
    if v.start is None or v.causality in ("output", "local"):
        return ""
    if v.type == "Real":
        return f"{float(v.start):g}"
    return str(v.start)


_ELEMENT = re.compile(r"^(.*)\[(\d+)\](.*)$")


def _runs(variables):
    """The variables in order, each run of array elements `a[1]`, `a[2]`, ... `a[n]` (n > 3)
    as one (name `a[1..n]`, first element) pair, every other variable as (its name, itself)."""
    out, i = [], 0
    while i < len(variables):
        m = _ELEMENT.match(variables[i].name)
        j = i + 1
        if m and m.group(2) == "1":
            while j < len(variables):
                n = _ELEMENT.match(variables[j].name)
                if not (n and n.group(1, 3) == m.group(1, 3) and int(n.group(2)) == j - i + 1):
                    break
                j += 1
        if j - i > 3:
            out.append((f"{m.group(1)}[1..{j - i}]{m.group(3)}", variables[i]))
        else:
            out.extend((v.name, v) for v in variables[i:j])
        i = j
    return out


def table(path: str) -> str:
    md = read_model_description(path)
    ident = md.coSimulation.modelIdentifier
    kinds = "Co-Simulation" + (" and Model Exchange" if md.modelExchange else "")
    states = [name for name, _ in _runs([d.variable.derivative for d in md.derivatives])]
    count = f"{len(md.derivatives)} continuous states" if len(md.derivatives) > len(states) else "continuous states"
    lines = [
        f"### `{ident}` (model name `{md.modelName}`)",
        "",
        f"FMI 2.0 {kinds}" + (f"; {count} {', '.join(f'`{s}`' for s in states)}." if md.modelExchange else "."),
        "",
        "| name | causality | type | unit | default | meaning |",
        "|---|---|---|---|---|---|",
    ]
    for name, v in _runs(md.modelVariables):
        meaning = (v.description or "").replace("|", "\\|")
        if name != v.name:  # a run of elements: its first element's meaning, for element i
            meaning = re.sub(r"\b1\b", "i", meaning.replace("[1]", "[i]"), count=1)
        causality = v.causality + (" (tunable)" if v.variability == "tunable" else "")
        lines.append(f"| `{name}` | {causality} | {v.type} | {v.unit or ''} | {_start(v)} | {meaning} |")
    return "\n".join(lines)


def fmi3_table(fmu_dir: str, fmus) -> str:
    """The FMI 3.0 builds (fmu_dir/fmi3/): per FMU its variables by type, the value reference of
    the independent variable `time`, whether it has Model Exchange, and its Co-Simulation
    capabilities."""
    lines = [
        "### FMI 3.0 builds (`target/fmu/fmi3/`)",
        "",
        "The same variables as above, with the same names, value references, units and defaults, "
        "typed `Float64`, `Int32` and `Boolean`; FMI 3.0 adds the independent variable `time`.",
        "",
        "| file | Float64 | Int32 | Boolean | `time` value reference | Model Exchange | variable step | FMU state, serialised | event mode | early return |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for fmu in fmus:
        md = read_model_description(os.path.join(fmu_dir, "fmi3", f"{fmu}.fmu"))
        count = lambda t: sum(1 for v in md.modelVariables if v.type == t and v.causality != "independent")
        time = next(v.valueReference for v in md.modelVariables if v.causality == "independent")
        cs = md.coSimulation
        yes = lambda b: "yes" if b else "no"
        lines.append(f"| `fmi3/{fmu}.fmu` | {count('Float64')} | {count('Int32')} | {count('Boolean')} | {time} "
                     f"| {yes(md.modelExchange)} | {yes(cs.canHandleVariableCommunicationStepSize)} | {yes(cs.canGetAndSetFMUstate)}, "
                     f"{yes(cs.canSerializeFMUstate)} | {yes(cs.hasEventMode)} | {yes(cs.mightReturnEarlyFromDoStep)} |")
    return "\n".join(lines)


# The controller the scorecard compares with: in no system of systems/, it takes the
# controller's place in the loops the scorecard builds (wmrharness.score).
BASELINE = "wmr_baseline"


def project_fmus() -> list:
    """Every FMU the project builds: those of its systems (systems/*.toml), in the order they
    first appear in the bench loop and then the trajectory loop (together they hold every FMU
    of a system), then the baseline controller."""
    from .system import system_path

    fmus = []
    for name in ("wmr_hil_loop", "wmr_trajectory_loop"):
        for c in System.load(system_path(name)).components:
            if c.fmu not in fmus:
                fmus.append(c.fmu)
    return fmus + [BASELINE]


def tables(fmu_dir: str) -> str:
    """One table per FMU of the project ([`project_fmus`]), then the table of their FMI 3.0
    builds."""
    fmus = project_fmus()
    parts = [table(os.path.join(fmu_dir, f"{fmu}.fmu")) for fmu in fmus]
    return "\n\n".join(parts + [fmi3_table(fmu_dir, fmus)]) + "\n"
