"""Writing a run: signals.csv and metrics.json (written by wmr-cosim from the run's signals, the
same files the Rust master writes) and the figures, into a folder that appears complete or not
at all."""
from __future__ import annotations

import os
import shutil
import tempfile

from . import cosim, plots
from .cosim import MasterError


def write_run(res, config, out_dir, with_figures=True, against=None):
    """The run `res` of configuration `config` into `out_dir`; `against` as metrics.compute's.
    Returns the metrics."""
    measured = cosim.measure(res, against, out_dir=out_dir, errors=with_figures)
    if with_figures:
        plots.figures(res, config, out_dir, measured["errors"])
    return measured["metrics"]


class Staged:
    """A temporary folder beside `final` that replaces it only on success."""

    def __init__(self, final):
        self.final = os.path.abspath(final)

    def __enter__(self):
        parent = os.path.dirname(self.final)
        try:
            os.makedirs(parent, exist_ok=True)
            self.tmp = tempfile.mkdtemp(prefix=".partial-", dir=parent)
        except OSError as e:
            raise MasterError(f"--out {self.final}: cannot write there ({e.strerror})") from None
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        if os.path.isdir(self.final):
            shutil.rmtree(self.final)
        os.rename(self.tmp, self.final)
        return False
