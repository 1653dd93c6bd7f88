"""The worker side of a sweep: the FMUs, the system file and the engine binary as they travel (a
Package), and the engine that runs them, `wmr-cosim --batch`, kept alive per worker thread so
the FMUs are loaded once and every run after the first starts from fmi2Reset. A worker needs
nothing of the project: the task functions travel by value (`sweep.by_value`), their arguments
and results are plain data, and the package holds the rest.

The engine is the Rust master rather than the fmpy one: in the same session a 20 s run of
section V takes about a quarter of the time (scripts/bench-sweep measures both), and it runs in
a process of its own, so an FMU that crashes takes one run down, not the Dask worker.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass

from .. import paths
from ..system import MasterError

# The engine's name inside a package.
ENGINE = "wmr-cosim"


@dataclass(frozen=True)
class Package:
    """The files a run needs, by name (system.toml, the FMUs and the engine binary), and their
    SHA-256 digest."""

    files: tuple  # ((name, bytes), ...) sorted by name
    digest: str

    @classmethod
    def of(cls, system_path: str, fmu_paths, engine: str | None = None) -> "Package":
        """The package of a system file, its FMUs and the engine (default: [`paths.wmr_cosim`])."""
        engine = engine or paths.wmr_cosim()
        if not os.access(engine, os.X_OK):
            raise MasterError(paths.NO_WMR_COSIM.format(engine))
        files = {"system.toml": open(system_path, "rb").read(), ENGINE: open(engine, "rb").read()}
        for p in fmu_paths:
            files[os.path.basename(p)] = open(p, "rb").read()
        h = hashlib.sha256()
        for name in sorted(files):
            h.update(name.encode() + b"\0" + len(files[name]).to_bytes(8, "little") + files[name])
        return cls(tuple(sorted(files.items())), h.hexdigest())

    def unpack(self, root: str | None = None) -> str:
        """The files in a folder named by the digest (written once per host, atomically)."""
        root = root or os.path.join(tempfile.gettempdir(), "wmrharness-sweep")
        final = os.path.join(root, self.digest[:32])
        if os.path.isdir(final):
            return final
        os.makedirs(root, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=".partial-", dir=root)
        for name, data in self.files:
            with open(os.path.join(tmp, name), "wb") as f:
                f.write(data)
        os.chmod(os.path.join(tmp, ENGINE), 0o755)
        try:
            os.rename(tmp, final)
        except OSError:  # another worker of this host was first
            shutil.rmtree(tmp, ignore_errors=True)
        return final


class Engine:
    """One `wmr-cosim --batch` process over an unpacked package; restarted after a crash."""

    def __init__(self, folder: str):
        self.folder = folder
        self.exe = os.path.join(folder, ENGINE)
        self.proc = None
        self.log = None

    def _start(self):
        if self.log is not None:
            self.log.close()
        self.log = open(os.path.join(self.folder, f"engine-{os.getpid()}-{threading.get_ident()}.log"), "ab")
        self.log_start = self.log.seek(0, os.SEEK_END)  # where this engine's lines begin
        self.proc = subprocess.Popen(
            [self.exe, "--batch", "--system", os.path.join(self.folder, "system.toml"), "--fmu-dir", self.folder],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log, text=True, bufsize=1)

    def run(self, request: dict) -> dict:
        """The engine's answer to one request; a crash of the engine is an answer too
        (status "crashed"), and the next request gets a new engine."""
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        try:
            self.proc.stdin.write(json.dumps(request) + "\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except (BrokenPipeError, OSError):
            line = ""
        if line:
            return json.loads(line)
        code = self.proc.wait()
        self.proc = None
        self.log.close()
        with open(self.log.name, "rb") as f:
            f.seek(self.log_start)
            said = [line for line in f.read().decode("utf-8", "replace").splitlines() if line.strip()]
        return {"id": request.get("id"), "status": "crashed", "t_end": None, "metrics": None,
                "message": f"the engine (wmr-cosim --batch) ended with exit status {code} during this run"
                           + (f": {said[-1].removeprefix('error: ')}" if said else "")}

    def close(self):
        if self.proc is not None:
            self.proc.stdin.close()
            self.proc.wait()
            self.proc = None
            self.log.close()


def hold(files: tuple, digest: str) -> tuple:
    """A Dask task that holds a package as plain data (`Package.files`, `Package.digest`): a
    task, not scattered data, so the scheduler can make it again when the workers holding it
    die."""
    return files, digest


def run_batch(package: tuple, requests: list) -> list:
    """A Dask task: the answers to `requests`, in order, on this worker thread's engine for
    `package` (the result of [`hold`]), made at its first task. The engines live on the worker
    (one per package and thread, so no two tasks share one) and end with its process."""
    from distributed import get_worker

    package = Package(*package)
    engines = get_worker().__dict__.setdefault("wmr_engines", {})
    key = (package.digest, threading.get_ident())
    if key not in engines:
        engines[key] = Engine(package.unpack())
    return [engines[key].run(r) for r in requests]
