"""Parameter sweeps and Monte-Carlo studies on Dask: `python -m wmrharness sweep`.

The client expands the spec into runs (`spec.py`), packs the system file and its FMUs
(`engine.Package`), and submits batches of runs as tasks; each worker runs them on its own
`wmr-cosim --batch` engine (`engine.py`). Without a scheduler address the cluster is a
`distributed.LocalCluster` of processes on this machine; with one, the workers of that cluster
run the batches. Everything a run needs travels with the tasks: the FMUs, the system file and the
wmr-cosim binary in the package, and the task functions by value (`by_value`), so a stock
scheduler and stock workers (dask and its dependencies, nothing of the project, started in any
folder) run any sweep. The workers must be Linux x86-64, like the engine binary.

A run that fails is a row with its status and message. A task of a worker that dies is run
again elsewhere (its runs are answered from the same requests, so the table is the same).
"""
from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass

from ..system import MasterError
from . import engine, report, spec as specs

__all__ = ["sweep", "run", "dispatch", "connect", "Outcome"]

# Tasks whose worker died are re-run; after this many deaths one task is given up (the
# scheduler's allowed-failures then decides too).
RETRIES = 3


class by_value:
    """A task function that travels in the task graph by value: unpickled with cloudpickle
    alone, so a scheduler and workers without `wmrharness` run it."""

    def __init__(self, f):
        self.f = f

    def __call__(self, *args):
        return self.f(*args)

    def __reduce__(self):
        import cloudpickle

        import wmrharness

        registered = "wmrharness" in cloudpickle.list_registry_pickle_by_value()
        cloudpickle.register_pickle_by_value(wmrharness)
        try:
            return cloudpickle.loads, (cloudpickle.dumps(self.f),)
        finally:
            if not registered:
                cloudpickle.unregister_pickle_by_value(wmrharness)


def _batches(requests, size):
    return [requests[i:i + size] for i in range(0, len(requests), size)]


@contextmanager
def connect(scheduler=None, workers=None):
    """(client, number of workers) of the cluster at `scheduler`, or of a LocalCluster of
    `workers` processes (one per core by default), closed on leaving."""
    from distributed import Client, LocalCluster

    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as e:
            raise MasterError(f"--scheduler {scheduler}: cannot connect ({e})") from None
    else:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=40)
        client = Client(cluster)
    try:
        if scheduler:
            n_workers = len(client.scheduler_info(n_workers=-1)["workers"])
            if n_workers == 0:
                client.wait_for_workers(1, timeout=60)
                n_workers = len(client.scheduler_info(n_workers=-1)["workers"])
        else:
            n_workers = workers or os.cpu_count() or 1
        yield client, n_workers
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


@dataclass
class Outcome:
    rows: list  # one dict per run, in run order (the rows of runs.csv)
    info: dict  # wall time of the runs [s] (cluster start excluded), workers, batch size, scheduler


def sweep(spec_path, out, fmu_dir, scheduler=None, workers=None, batch=None, progress=True):
    """Runs the sweep of `spec_path` and writes runs.csv, summary.md and plots into `out` (in
    full or not at all); returns an Outcome. `progress`: a tqdm bar when true, or a
    function called with (runs done, runs in all) as batches come back."""
    spec = specs.load(spec_path)
    specs.check_parameters(spec, fmu_dir)  # a misspelt name fails before a cluster is started
    with connect(scheduler, workers) as (client, n_workers):
        return run(client, n_workers, spec, out, fmu_dir, batch, progress, scheduler or "local")


def run(client, n_workers, spec, out, fmu_dir, batch=None, progress=True, scheduler="local"):
    """[`sweep`] of a parsed spec on a connected client ([`connect`]), so that several sweeps
    share one cluster."""
    from ..output import Staged

    specs.check_parameters(spec, fmu_dir)
    runs = spec.runs()
    fmus = [os.path.join(fmu_dir, f"{c.fmu}.fmu") for c in spec.system.components]
    package = engine.Package.of(spec.system_path, fmus)
    started = time.perf_counter()
    [answers], size = dispatch(client, n_workers, [(package, [spec.request(r) for r in runs])], batch, progress)
    wall = time.perf_counter() - started
    rows = [report.row(spec, r, answers[r.index]) for r in runs]
    info = {"wall": wall, "workers": n_workers, "batch": size, "scheduler": scheduler}
    with Staged(out) as tmp:
        report.write(spec, rows, tmp, info)
    return Outcome(rows, info)


def dispatch(client, n_workers, work, batch=None, progress=True):
    """The engine's answers to the requests of each (Package, requests) pair of `work`, as one
    dict per pair from request id to answer, and the batch size used. Every request becomes
    part of a task on the cluster of `client`; a package travels once. `progress` as
    [`sweep`]'s, over all requests."""
    from distributed import as_completed

    total = sum(len(requests) for _, requests in work)
    size = batch or max(1, min(50, total // (4 * max(1, n_workers)) or 1))
    holds, futures = [], {}
    for k, (package, requests) in enumerate(work):
        pkg = client.submit(by_value(engine.hold), package.files, package.digest, package.python,
                            key=f"wmr-package-{package.digest[:16]}", pure=False)
        holds.append(pkg)
        for chunk in _batches(requests, size):
            fut = client.submit(by_value(engine.run_batch), pkg, chunk, retries=RETRIES, pure=False,
                                key=f"wmr-runs-{package.digest[:12]}-{chunk[0]['id']}-{chunk[-1]['id']}")
            futures[fut] = k
    answers = [{} for _ in work]
    done = 0
    bar = None
    if progress is True:
        from tqdm import tqdm
        bar = tqdm(total=total, unit="run", mininterval=0.5)
    try:
        for fut in as_completed(list(futures)):
            try:
                chunk = fut.result()
            except Exception as e:  # the engine could not run at all, or the task was given up
                raise MasterError(f"a batch of runs failed on its worker: {e}") from None
            for a in chunk:
                answers[futures[fut]][a["id"]] = a
            done += len(chunk)
            fut.release()
            if bar is not None:
                bar.update(len(chunk))
            elif callable(progress):
                progress(done, total)
    finally:
        if bar is not None:
            bar.close()
    for pkg in holds:
        pkg.release()
    return answers, size
