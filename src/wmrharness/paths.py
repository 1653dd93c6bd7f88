"""Where the harness finds the project's files: the built FMUs, the system files and the Rust
master (which also resolves every run's plan for the fmpy master). Each is an environment
variable if set, else the folder of that name in the working directory or the nearest parent
that has one (a checkout, wherever in it the command runs), else that folder under the working
directory (so the error names where it looked). The package never looks beside its own files:
installed, it has none of the project's."""
from __future__ import annotations

import os
import shutil


def _found(relative: str, variable: str) -> str:
    if os.environ.get(variable):
        return os.environ[variable]
    here = os.getcwd()
    d = here
    while True:
        candidate = os.path.join(d, relative)
        if os.path.exists(candidate):
            return candidate
        parent = os.path.dirname(d)
        if parent == d:
            return os.path.join(here, relative)
        d = parent


def fmu_dir() -> str:
    """$WMR_FMU_DIR, else target/fmu (scripts/build-fmus writes it)."""
    return _found(os.path.join("target", "fmu"), "WMR_FMU_DIR")


def systems_dir() -> str:
    """$WMR_SYSTEMS_DIR, else systems/ (the system files of the checkout)."""
    return _found("systems", "WMR_SYSTEMS_DIR")


# The error when wmr_cosim() names no executable.
NO_WMR_COSIM = "{}: no wmr-cosim here (build it with cargo build --release -p wmr-cosim, or set WMR_COSIM)"


def wmr_cosim() -> str:
    """$WMR_COSIM, else target/release/wmr-cosim (cargo build --release -p wmr-cosim), else a
    wmr-cosim on the PATH (cargo install --path wmr-cosim)."""
    found = _found(os.path.join("target", "release", "wmr-cosim"), "WMR_COSIM")
    return found if os.path.exists(found) else shutil.which("wmr-cosim") or found
