"""Writing a run: signals.csv (the text the Rust master writes too), metrics.json and the
figures, into a folder that appears complete or not at all."""
from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile

from . import metrics, plots
from .system import MasterError


def write_csv(res, path):
    names = list(res.signals)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + names)
        cols = [res.t] + [res.signals[n] for n in names]
        for row in zip(*cols):
            w.writerow([repr(float(v)) for v in row])


def write_run(res, config, out_dir, with_figures=True):
    write_csv(res, os.path.join(out_dir, "signals.csv"))
    m = {**metrics.compute(res), "e_source": metrics.E_SOURCE}
    with open(os.path.join(out_dir, "metrics.json"), "w") as f:
        json.dump(m, f, indent=2)
    if with_figures:
        plots.figures(res, config, out_dir)
    return m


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
