"""Command line of the co-simulation harness.

    python -m wmrharness run [--stop 20] [--step 1e-3] [--config PARAMETER_SET]
                             [--set COMPONENT.NAME=VALUE ...] [--out DIR] [--no-figures]
                             [--system systems/wmr_closed_loop.toml] [--reference FILE.csv]
                             [--scheme gauss-seidel|jacobi|jacobi-reread]
    python -m wmrharness reproduce [--out results]
    python -m wmrharness trajectories [--out results/trajectories] [--stop 20]   (other paths)
    python -m wmrharness interface        (the interface tables of docs/interface.md, from the built FMUs)
    python -m wmrharness schemes [--out results]   (output_timing x master scheme, results/SCHEMES.md)
    python -m wmrharness robustness [--out results/robustness] [--stop 20]   (the bench study)
    python -m wmrharness sweep --spec SPEC.toml --out DIR [--scheduler tcp://HOST:PORT]
                               [--workers N] [--batch K]   (grids and Monte Carlo on Dask)
    python -m wmrharness beyond [--out results/beyond] [--stop 20] [--mc-runs N] [--mc-stop S]
                                (the paper's controller against the options of results/BEYOND.md)
    python -m wmrharness score [--paper] [--paper-set NAME ...] [--controller [LABEL=]FMU[,NAME=VALUE...] ...]
                               --out DIR [--set COMPONENT.NAME=VALUE ...] [--suite SUITE.toml]
                               [--quick] [--scheduler tcp://HOST:PORT] [--workers N] [--batch K]
                               (any controller FMU on a fixed suite, SCORECARD.md; docs/scorecard.md)

`--config` names a parameter set of the system. Bad input (an option, a system file, a value
an FMU refuses) gets a one-line error naming it and exit code 2; nothing is written then. The
output folder is written in full or not at all.
"""
from __future__ import annotations

import argparse
import json
import os
import sys



def reference_file(path):
    """The trajectory loop's parameter set and parameter for the CSV at `path`: rows of two
    numbers are waypoints (profile 5), of three a table of t, v_r, omega_r (profile 4). Only
    the first row is looked at here; the FMU reads the file and names what is wrong in it."""
    from .system import MasterError

    try:
        with open(path) as f:
            for line in f:
                fields = line.strip().split(",")
                if not line.strip() or line.lstrip().startswith("#"):
                    continue
                try:
                    [float(x) for x in fields]
                except ValueError:
                    continue  # a header
                if len(fields) == 2:
                    return "waypoints_example", "reference.waypoints"
                if len(fields) == 3:
                    return "speed_table", "reference.table"
                break
    except OSError as e:
        raise MasterError(f"--reference {path}: {e.strerror}") from None
    raise MasterError(f"--reference {path}: no row of two numbers (waypoints x, y) or three (a table t, v_r, omega_r)")


def cmd_run(args):
    from . import master
    from .output import Staged, write_run
    from .system import System

    sets = list(args.set)
    if args.reference:
        from .system import system_path

        config, item = reference_file(args.reference)
        args.system = args.system or system_path("wmr_trajectory_loop")
        args.config = config if args.config == "proposed" else args.config
        sets.append(f"{item}={os.path.abspath(args.reference)}")
    system = System.load(args.system)
    with Staged(args.out) as tmp:  # an --out that cannot be written fails before the run
        res = master.run(args.fmu_dir, stop=args.stop, step=args.step, parameter_set=args.config,
                         sets=sets, progress=True, system=system, scheme=args.scheme)
        m = write_run(res, args.config, tmp, with_figures=not args.no_figures)
    print(json.dumps(m, indent=2))


def cmd_reproduce(args):
    from .studies.reproduce import reproduce

    reproduce(args.fmu_dir, out=args.out, step=args.step)


def cmd_interface(args):
    from .interface import tables

    print(tables(args.fmu_dir), end="")


def cmd_schemes(args):
    from .studies.tools import schemes_table

    table = schemes_table(args.fmu_dir)
    text = ("# The controller in masters that exchange before and after stepping\n\n"
            "Written by `python -m wmrharness schemes` (run by `./scripts/demo`): max |e_i| over the last 5 s / "
            "max |e_theta| after 4.96 s, 20 s of section V (e_i of the plant's pose against the reference). Gauss-Seidel "
            "sets the pose, then reads the voltages; Jacobi (and libcosim's fixed-step algorithm) reads every output, "
            "then sets every input; the re-reading master then reads every output again.\n\n" + table)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "SCHEMES.md"), "w") as f:
        f.write(text)
    print(text, end="")


def cmd_robustness(args):
    from .studies.robustness import run_study

    run_study(args.fmu_dir, args.out, stop=args.stop)
    print(open(os.path.join(args.out, "ROBUSTNESS.md")).read(), end="")


def cmd_trajectories(args):
    from .studies.trajectories import run_study

    run_study(args.fmu_dir, args.out, stop=args.stop)
    print(open(os.path.join(args.out, "TRAJECTORIES.md")).read(), end="")


def cmd_sweep(args):
    from .sweep import sweep

    sweep(args.spec, args.out, args.fmu_dir, scheduler=args.scheduler, workers=args.workers,
          batch=args.batch, progress=not args.no_progress)
    print(open(os.path.join(args.out, "summary.md")).read(), end="")


def cmd_beyond(args):
    from .studies.beyond import run_study

    run_study(args.fmu_dir, args.out, stop=args.stop, mc_runs=args.mc_runs, mc_stop=args.mc_stop, workers=args.workers)
    print(open(os.path.join(args.out, "BEYOND.md")).read(), end="")


def cmd_score(args):
    from .score import paper_candidates, score

    paper = paper_candidates(args.fmu_dir) if args.paper else []
    if args.paper_set:
        paper += [t for t in paper_candidates(args.fmu_dir, args.paper_set) if t not in paper]
    controllers = paper + args.controller
    score(controllers, args.out, args.fmu_dir, sets=args.set, suite_path=args.suite, quick=args.quick,
          scheduler=args.scheduler, workers=args.workers, batch=args.batch, progress=not args.no_progress)
    print(open(os.path.join(args.out, "SCORECARD.md")).read(), end="")


def main(argv=None):
    from . import paths
    from .master import SCHEMES
    from .system import MasterError

    p = argparse.ArgumentParser(prog="wmrharness", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu-dir", default=paths.fmu_dir(),
                   help="folder with the systems' .fmu files (default: $WMR_FMU_DIR, else target/fmu of the checkout "
                        "the command runs in)")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run one system")
    r.add_argument("--stop", type=float, default=20.0, help="stop time [s]")
    r.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    r.add_argument("--config", default="proposed", help="parameter set of the system (closed loop: proposed, ism, hgo of section V; output_error, long_step, "
                        "pose_noise; the trajectory loop: circle, snake, figure_eight, stop_and_go, varying_speed)")
    r.add_argument("--set", action="append", default=[], metavar="COMPONENT.NAME=VALUE", help="override a parameter")
    r.add_argument("--system", help="system description (TOML; default: systems/wmr_closed_loop.toml, or in "
                                    "$WMR_SYSTEMS_DIR)")
    r.add_argument("--scheme", default="gauss-seidel", choices=SCHEMES,
                   help="exchange order: Gauss-Seidel, Jacobi, or Jacobi reading every output again after setting the inputs")
    r.add_argument("--reference", metavar="FILE.csv",
                   help="follow the path of a CSV file in the trajectory loop (systems/wmr_trajectory_loop.toml): "
                        "rows x, y are waypoints (parameter set waypoints_example), rows t, v_r, omega_r a table "
                        "(speed_table)")
    r.add_argument("--out", default="results/run", help="output folder")
    r.add_argument("--no-figures", action="store_true")
    rp = sub.add_parser("reproduce", help="the three configurations of section V and results/REPRODUCTION.md")
    rp.add_argument("--out", default="results")
    rp.add_argument("--step", type=float, default=1e-3)
    sub.add_parser("interface", help="print the interface tables of docs/interface.md")
    sc = sub.add_parser("schemes", help="output_timing under Gauss-Seidel, Jacobi and re-reading masters, results/SCHEMES.md")
    sc.add_argument("--out", default="results")
    rb = sub.add_parser("robustness", help="the controller on a bench: noise, delay, resolution, saturation")
    rb.add_argument("--out", default="results/robustness")
    rb.add_argument("--stop", type=float, default=20.0)
    by = sub.add_parser("beyond", help="the paper's controller against the options that fix its shortcomings, BEYOND.md")
    by.add_argument("--out", default="results/beyond")
    by.add_argument("--stop", type=float, default=20.0)
    by.add_argument("--mc-runs", type=int, help="plants per Monte-Carlo sweep (default: the example's; 0: no sweeps)")
    by.add_argument("--mc-stop", type=float, help="stop time of the Monte-Carlo runs (default: the example's)")
    by.add_argument("--workers", type=int, help="workers of the local cluster (default: one per core)")
    tr = sub.add_parser("trajectories", help="the controller on the paths of the trajectory loop, TRAJECTORIES.md")
    tr.add_argument("--out", default="results/trajectories")
    tr.add_argument("--stop", type=float, default=20.0)
    sw = sub.add_parser("sweep", help="a grid or Monte-Carlo study on Dask (examples/README.md)")
    sw.add_argument("--spec", required=True, help="sweep specification (TOML)")
    sw.add_argument("--out", required=True, help="output folder: runs.csv, summary.md, plots")
    sw.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    sw.add_argument("--workers", type=int, help="workers of the local cluster (default: one per core)")
    sw.add_argument("--batch", type=int, help="runs per task (default: from the runs and workers)")
    sw.add_argument("--no-progress", action="store_true")
    so = sub.add_parser("score", help="score controller FMUs on a fixed suite of paths, sensors, limits, steps and plants")
    so.add_argument("--controller", action="append", default=[], metavar="[LABEL=]FMU[,NAME=VALUE...]",
                    help="an FMI 2.0 Co-Simulation FMU with the controller's interface, with values of its parameters "
                         "(repeat for several)")
    so.add_argument("--paper", action="store_true",
                    help="score the paper's controller in each parameter set of systems/wmr_closed_loop.toml and in calm, "
                         "and the baseline, before the --controller ones")
    so.add_argument("--paper-set", action="append", default=[], metavar="NAME",
                    help="of those, the one labelled NAME (a parameter set, e.g. recommended, or baseline; repeat "
                         "for several)")
    so.add_argument("--out", required=True, help="output folder: SCORECARD.md, score.csv, score.json, figures")
    so.add_argument("--set", action="append", default=[], metavar="COMPONENT.NAME=VALUE",
                    help="a value on the loop's reference, plant or sensor in every run")
    so.add_argument("--suite", help="suite file (default: the package's suite.toml)")
    so.add_argument("--quick", action="store_true", help="the suite's short runs and few draws (for tests)")
    so.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    so.add_argument("--workers", type=int, help="workers of the local cluster (default: one per core)")
    so.add_argument("--batch", type=int, help="runs per task (default: from the runs and workers)")
    so.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    for flag in ("workers", "batch"):
        if getattr(args, flag, None) is not None and getattr(args, flag) < 1:
            p.error(f"--{flag} must be at least 1")
    try:
        {"run": cmd_run, "reproduce": cmd_reproduce, "interface": cmd_interface, "schemes": cmd_schemes,
         "robustness": cmd_robustness, "sweep": cmd_sweep, "beyond": cmd_beyond,
         "trajectories": cmd_trajectories, "score": cmd_score}[args.cmd](args)
    except MasterError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
