"""The scorecard: `python -m wmrharness score` (docs/scorecard.md).

Any controller FMU with the controller's interface ([`candidate.INTERFACE`]) runs the suite of
`suite.toml` in the bench loop, in the controller's place, on Dask (a local cluster, or the
workers of a scheduler's): the same runs for every candidate, the Monte Carlo's plants drawn
once from the suite's seed. Each run is measured by the engine (`"measure": "score"`, the
Score of wmr-model/src/metrics.rs) and judged against the paper's bound for its controller:

| outcome | the run |
|---|---|
| tracks | ran to the stop time with max \\|e_i\\| over its last 5 s within the bound |
| off track | ran to the stop time, outside the bound |
| diverged | stopped early (an FMU's error or discard, a crash) or gave a signal that is not finite |
| refused | a value of the scenario was refused by an FMU before the run started |

A candidate without the interface, or with a value it refuses in every run, is refused before
any run, with the reason; the table is written in full or not at all.
"""
from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass

from .. import cosim
from ..cosim import MasterError
from ..sweep import engine
from . import candidate as candidates, report, suite as suites
from .suite import CONTROLLER

__all__ = ["score", "outcome", "paper_candidates", "Scorecard", "OUTCOMES"]

OUTCOMES = ("tracks", "off track", "diverged", "refused")
# The engine's statuses of a run that started but did not reach its stop time.
STOPPED = ("error", "discarded", "crashed")


def bound() -> float:
    """The paper's bound on max |e_i| for its proposed controller (section V, wmr-cosim --claims)."""
    return cosim.claims()["proposed"]["e_bound"]


def outcome(answer: dict, e_bound: float) -> str:
    """The outcome of one engine answer (the table of this module's documentation)."""
    status = answer["status"]
    if status == "refused":
        return "refused"
    if status in STOPPED:
        return "diverged"
    if status != "ok":
        raise MasterError(f"the engine answered a scorecard request with status {status!r}: {answer.get('message')}")
    m = answer["metrics"]
    if not m["all_finite"]:
        return "diverged"
    tail = m["max_e_last_5s"]
    return "tracks" if tail is not None and tail <= e_bound else "off track"


@dataclass
class Scorecard:
    suite: suites.Suite
    candidates: list  # candidate.Candidate, in the order given
    runs: list  # suite.Run, the same for every candidate
    rows: list  # one dict per (candidate, run), candidates outer ([`report.COLUMNS`])
    sets: tuple  # the --set items of every run
    quick: bool
    e_bound: float
    info: dict  # wall time of the runs [s], workers, batch size, scheduler (SCORECARD.md only)


def paper_candidates(fmu_dir, names=None) -> list:
    """`--controller` texts of the paper's controller in each parameter set of the closed loop
    (section V's three and the beyond-the-paper ones) and in the trajectory loop's `calm`, its
    values on the controller alone, then the baseline (`--paper`); only those labelled in
    `names` if given (`--paper-set`: a set's name, or "baseline"), in this order."""
    from ..system import System, system_path

    controller = os.path.join(fmu_dir, "wmr_controller.fmu")
    sets = list(System.load(system_path("wmr_closed_loop")).parameter_sets.items())
    sets.append(("calm", System.load(system_path("wmr_trajectory_loop")).parameter_sets["calm"]))
    follow = f"{CONTROLLER}.{candidates.FOLLOW[0]}"
    texts = []
    for name, pset in sets:
        mine = [i.split(".", 1)[1] for i in pset["items"]
                if i.split(".", 1)[0] == CONTROLLER and i.split("=", 1)[0] != follow]
        texts.append(",".join([f"{name}={controller}", *mine]))
    texts.append(f"baseline={os.path.join(fmu_dir, 'wmr_baseline.fmu')}")
    if names is None:
        return texts
    labels = [t.split("=", 1)[0] for t in texts]
    unknown = [n for n in names if n not in labels]
    if unknown:
        raise MasterError(f"--paper-set {unknown[0]}: no such candidate (one of {', '.join(labels)})")
    return [t for t, label in zip(texts, labels) if label in names]


def _check_sets(sets):
    for s in sets:
        head = s.split("=", 1)[0]
        if "=" not in s or "." not in head:
            raise MasterError(f"--set {s}: expected COMPONENT.NAME=VALUE")
        if head.split(".", 1)[0] == CONTROLLER:
            raise MasterError(f"--set {s}: a candidate's own values go with it: --controller PATH,NAME=VALUE")


def _probe(suite, c, fmu_dir, packages, request):
    """Candidate `c` and the engine's answer to `request` for one step on this machine, the
    candidate's loop packed into `packages` (by file) on the way. A binary that asks for the
    Python runtime's symbols is tried again with a Python runtime lent to it; the candidate
    returned says whether it needed one."""
    from dataclasses import replace

    def run(cand):
        pkg = packages.get(cand.path)
        if pkg is None or pkg.python != cand.python:
            with tempfile.TemporaryDirectory(prefix="wmr-score-") as folder:
                pkg = packages[cand.path] = candidates.package(suite, cand, fmu_dir, folder)
        probe = engine.Engine(pkg.unpack(), pkg.python)
        try:
            return probe.run({**request, "stop": request["step"]})
        finally:
            probe.close()

    if c.path in packages and packages[c.path].python:
        c = replace(c, python=True)
    a = run(c)
    if not c.python and a["status"] in ("refused", "invalid", "crashed") and candidates.needs_python(a["message"]):
        c = replace(c, python=True)
        a = run(c)
    return c, a


def score(controllers, out, fmu_dir, sets=(), suite_path=None, quick=False, scheduler=None, workers=None,
          batch=None, progress=True) -> Scorecard:
    """Scores each `--controller` text of `controllers` ([`candidate.parse`]) on the suite at
    `suite_path` (default: `suite.toml`), `sets` (COMPONENT.NAME=VALUE on the loop's other
    components) added to every run after the scenario's values, and writes SCORECARD.md, score.csv, score.json and the
    figures into `out`. `quick`: the suite's short runs and few draws. The cluster and
    `progress` as [`sweep.sweep`]'s."""
    from ..output import Staged
    from ..sweep import connect, dispatch

    suite = suites.load(suite_path)
    _check_sets(sets)
    if not controllers:
        raise MasterError("no --controller to score")
    chosen = [candidates.check(text, suite) for text in controllers]
    labels = [c.label for c in chosen]
    for label in labels:
        if labels.count(label) > 1:
            raise MasterError(f"--controller: two candidates are labelled {label!r}; label them LABEL=PATH")
    runs = suite.runs(quick)
    e_bound = bound()
    requests = {}  # package digest -> (Package, [request])
    packages = {}  # candidate file -> its loop's Package (candidates of one file share it)
    for ci, c in enumerate(chosen):
        reqs = [{"id": ci * len(runs) + ri, "parameter_set": "candidate",
                 "set": [*r.items, *sets, *c.items_for(r.scenario)], "stop": r.stop, "step": r.step,
                 "measure": "score"} for ri, r in enumerate(runs)]
        # A value the candidate or the loop refuses in every run is one error now: the first run's
        # values, one step long, on an engine of this machine. A binary that asks for the Python
        # runtime's symbols runs again with them lent (a Python FMU PythonFMU did not build).
        c, a = _probe(suite, c, fmu_dir, packages, reqs[0])
        chosen[ci] = c
        if a["status"] in ("refused", "invalid", "crashed"):
            raise MasterError(f"--controller {controllers[ci]}: "
                              f"{candidates.load_error(c, a['message']) or a['message']}")
        pkg = packages[c.path]
        requests.setdefault(pkg.digest, (pkg, []))[1].extend(reqs)
    work = list(requests.values())
    with connect(scheduler, workers) as (client, n_workers):
        started = time.perf_counter()
        answered, size = dispatch(client, n_workers, work, batch, progress)
        wall = time.perf_counter() - started
    answers = {k: a for part in answered for k, a in part.items()}
    rows = [report.row(c, r, answers[ci * len(runs) + ri], outcome(answers[ci * len(runs) + ri], e_bound))
            for ci, c in enumerate(chosen) for ri, r in enumerate(runs)]
    info = {"wall": wall, "workers": n_workers, "batch": size, "scheduler": scheduler or "local", "runs": len(rows)}
    card = Scorecard(suite, chosen, runs, rows, tuple(sets), quick, e_bound, info)
    with Staged(out) as tmp:
        report.write(card, tmp)
    return card
