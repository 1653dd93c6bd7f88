"""The README's interface tables, generated from the built FMUs' modelDescription.xml (which
comes from the variable declarations), so the README cannot drift from the binaries."""
from __future__ import annotations

import os

from fmpy import read_model_description

from .system import System


def _start(v) -> str:
    if v.start is None or v.causality == "output":
        return ""
    if v.type == "Real":
        return f"{float(v.start):g}"
    return str(v.start)


def table(path: str) -> str:
    md = read_model_description(path)
    ident = md.coSimulation.modelIdentifier
    lines = [
        f"### `{ident}` (model name `{md.modelName}`)",
        "",
        "| name | causality | type | unit | default | meaning |",
        "|---|---|---|---|---|---|",
    ]
    for v in md.modelVariables:
        meaning = (v.description or "").replace("|", "\\|")
        lines.append(f"| `{v.name}` | {v.causality} | {v.type} | {v.unit or ''} | {_start(v)} | {meaning} |")
    return "\n".join(lines)


def tables(fmu_dir: str, system: System | None = None) -> str:
    """One table per FMU of the system (by default the bench loop, which has every FMU of the
    project), in component order."""
    from .system import SYSTEMS_DIR

    system = system or System.load(os.path.join(SYSTEMS_DIR, "wmr_hil_loop.toml"))
    return "\n\n".join(table(os.path.join(fmu_dir, f"{c.fmu}.fmu")) for c in system.components) + "\n"
