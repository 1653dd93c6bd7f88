"""The harness's calls of the Rust master `wmr-cosim`, where the project's non-FMI logic is
written once: a system file read (`--describe`), a run resolved (`--plan`), a run measured and
written (`--metrics`, from the signals of the fmpy master), the claims of section V
(`--claims`). Bad input is a MasterError carrying wmr-cosim's own message."""
from __future__ import annotations

import functools
import json
import os
import subprocess

import numpy as np

from . import paths


class MasterError(ValueError):
    """Bad input to a master (a user's option, a system file, an FMU's refusal): a one-line
    message naming what was wrong."""


def call(args, input: bytes | None = None) -> dict:
    """wmr-cosim with `args` (and `input` on its standard input): its JSON answer."""
    exe = paths.wmr_cosim()
    if not os.access(exe, os.X_OK):
        raise MasterError(paths.NO_WMR_COSIM.format(exe))
    r = subprocess.run([exe, *args], input=input, capture_output=True)
    if r.returncode != 0:
        err = r.stderr.decode("utf-8", "replace").strip()
        message = err.splitlines()[-1] if err else f"exit status {r.returncode}"
        raise MasterError(message.removeprefix("error: "))
    return json.loads(r.stdout)


def signals(res) -> bytes:
    """A run's signals in the form wmr-cosim reads on standard input (wmr-cosim/src/trace.rs):
    a JSON header line with the names and the count, then every row, time first, as
    little-endian doubles."""
    names = list(res.signals)
    rows = np.column_stack([np.asarray(res.t, dtype=float)] + [np.asarray(res.signals[n], dtype=float) for n in names])
    header = json.dumps({"names": names, "points": len(rows)}) + "\n"
    return header.encode() + rows.astype("<f8").tobytes()


def measure(res, against: str | None = None, out_dir: str | None = None, errors: bool = False) -> dict:
    """wmr-cosim --metrics on the signals of `res`: {"metrics": ..., "errors": ... (with
    `errors`)}; `against` a configuration of section V; `out_dir` the folder to write the run
    into (signals.csv and metrics.json)."""
    args = ["--metrics"] + (["--errors"] if errors else [])
    args += ["--against", against] if against else []
    args += ["--out", out_dir] if out_dir else []
    return call(args, signals(res))


@functools.cache
def claims() -> dict:
    """What section V reports, per configuration: e_bound, e_from, e_theta_bound, e_theta_from."""
    return call(["--claims"])


def describe(path: str) -> dict:
    """The system file at `path`, read and checked: name, description, experiment, components,
    connections and parameter sets (each with its values and the same as --set items)."""
    return call(["--describe", "--system", path])
