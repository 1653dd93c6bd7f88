"""Command line of the closed-loop master.

    python -m wmrharness run [--stop 20] [--step 1e-3] [--config proposed|ism|hgo]
                             [--set plant.NAME=VALUE ...] [--out DIR] [--no-figures]
    python -m wmrharness reproduce [--out results]

Bad input gets a one-line error naming it and exit code 2; nothing is written then. The output
folder is written in full or not at all (a temporary folder is renamed into place).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import sys
import tempfile

from . import master, metrics, plots

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_FMU_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "target", "fmu"))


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
    m = metrics.compute(res)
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
        os.makedirs(parent, exist_ok=True)
        self.tmp = tempfile.mkdtemp(prefix=".partial-", dir=parent)
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        if os.path.isdir(self.final):
            shutil.rmtree(self.final)
        os.rename(self.tmp, self.final)
        return False


def fmu_paths(args):
    plant = os.path.join(args.fmu_dir, "wmr_plant.fmu")
    ctrl = os.path.join(args.fmu_dir, "wmr_controller.fmu")
    for p in (plant, ctrl):
        if not os.path.isfile(p):
            raise master.MasterError(f"{p} does not exist: run scripts/build-fmus first")
    return plant, ctrl


def cmd_run(args):
    plant, ctrl = fmu_paths(args)
    sets = master.configuration_sets(args.config) + list(args.set)
    # Validate everything before touching the output folder.
    from fmpy import read_model_description
    master.parse_sets(sets, read_model_description(plant), read_model_description(ctrl))
    res = master.run(plant, ctrl, stop=args.stop, step=args.step, sets=sets, progress=True)
    with Staged(args.out) as tmp:
        m = write_run(res, args.config, tmp, with_figures=not args.no_figures)
    print(json.dumps(m, indent=2))


def main(argv=None):
    p = argparse.ArgumentParser(prog="wmrharness", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu-dir", default=DEFAULT_FMU_DIR, help="folder with wmr_plant.fmu and wmr_controller.fmu")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run one closed loop")
    r.add_argument("--stop", type=float, default=20.0, help="stop time [s]")
    r.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    r.add_argument("--config", default="proposed", help="proposed, ism or hgo (section V)")
    r.add_argument("--set", action="append", default=[], metavar="FMU.NAME=VALUE", help="override a parameter of plant or controller")
    r.add_argument("--out", default="results/run", help="output folder")
    r.add_argument("--no-figures", action="store_true")
    rp = sub.add_parser("reproduce", help="the three configurations of section V and results/REPRODUCTION.md")
    rp.add_argument("--out", default="results")
    rp.add_argument("--step", type=float, default=1e-3)
    args = p.parse_args(argv)
    try:
        if args.cmd == "run":
            cmd_run(args)
        else:
            from .reproduce import reproduce
            reproduce(*fmu_paths(args), out=args.out, step=args.step)
    except master.MasterError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
