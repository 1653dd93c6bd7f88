"""The worker side of a sweep: the FMUs, the system file and the engine binary as they travel (a
Package), and the engine that runs them, `wmr-cosim --batch`, kept alive per worker thread so
the FMUs are loaded once and every run after the first starts from fmi2Reset. A worker needs
nothing of the project: the task functions travel by value (`sweep.by_value`), their arguments
and results are plain data, and the package holds the rest.

The engine is the Rust master rather than the fmpy one: in the same session a 20 s run of
section V takes about a quarter of the time (scripts/bench-sweep measures both), and it runs in
a process of its own, so an FMU that crashes takes one run down, not the Dask worker.

An FMU whose binary needs a Python host (one written in Python with PythonFMU: its library
takes the Python runtime's symbols from the process that loads it) runs in the same engine with
the runtime made available: the Python of the process that starts the engine (the worker's)
lends its shared library (`LD_PRELOAD`) and its import path (`PYTHONPATH`), as a Python host
would. Such a package says so (`Package.python`).
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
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
    python: bool = False  # an FMU of it needs a Python host ([`python_runtime`])

    @classmethod
    def of(cls, system_path: str, fmu_paths, engine: str | None = None, python: bool = False) -> "Package":
        """The package of a system file, its FMUs and the engine (default: [`paths.wmr_cosim`]);
        `python`: an FMU needs a Python host."""
        engine = engine or paths.wmr_cosim()
        if not os.access(engine, os.X_OK):
            raise MasterError(paths.NO_WMR_COSIM.format(engine))
        files = {"system.toml": open(system_path, "rb").read(), ENGINE: open(engine, "rb").read()}
        for p in fmu_paths:
            files[os.path.basename(p)] = open(p, "rb").read()
        h = hashlib.sha256()
        for name in sorted(files):
            h.update(name.encode() + b"\0" + len(files[name]).to_bytes(8, "little") + files[name])
        h.update(b"python" if python else b"")
        return cls(tuple(sorted(files.items())), h.hexdigest(), python)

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


def python_runtime() -> dict:
    """The environment that makes this process's Python runtime available to an FMU the engine
    loads: its shared library preloaded and its import path. A MasterError, in the user's terms,
    when this Python has no shared library to lend."""
    # The linker's name of the library, or its run-time name (a Debian python3 without its -dev
    # package has only libpython3.X.so.1.0).
    names = (sysconfig.get_config_var(k) or "" for k in ("LDLIBRARY", "INSTSONAME"))
    found = [p for p in (os.path.join(sysconfig.get_config_var("LIBDIR") or "", n) for n in names if n)
             if os.path.isfile(p)]
    lib = found[0] if found else ""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not lib:
        raise MasterError(
            f"an FMU of this run needs a Python host (it was written in Python, e.g. with PythonFMU), and the Python "
            f"that would lend it its runtime ({sys.executable}, {sysconfig.get_python_version()}) has no shared "
            f"library libpython (it was built without --enable-shared): run the scorecard (and the cluster's "
            f"workers) with a Python that has one, such as Debian's python3 or a pyenv build with "
            f"PYTHON_CONFIGURE_OPTS=--enable-shared")
    env = dict(os.environ)
    env["LD_PRELOAD"] = " ".join(p for p in (lib, env.get("LD_PRELOAD", "")) if p)
    path = [p for p in sys.path if p and os.path.isdir(p)]
    env["PYTHONPATH"] = os.pathsep.join(p for p in (*path, env.get("PYTHONPATH", "")) if p)
    return env


class Engine:
    """One `wmr-cosim --batch` process over an unpacked package; restarted after a crash.
    `python`: the package's FMUs need a Python host ([`python_runtime`])."""

    def __init__(self, folder: str, python: bool = False):
        self.folder = folder
        self.exe = os.path.join(folder, ENGINE)
        self.proc = None
        self.log = None
        self.env = python_runtime() if python else None

    def _start(self):
        if self.log is not None:
            self.log.close()
        self.log = open(os.path.join(self.folder, f"engine-{os.getpid()}-{threading.get_ident()}.log"), "ab")
        self.log_start = self.log.seek(0, os.SEEK_END)  # where this engine's lines begin
        self.proc = subprocess.Popen(
            [self.exe, "--batch", "--system", os.path.join(self.folder, "system.toml"), "--fmu-dir", self.folder],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log, text=True, bufsize=1, env=self.env)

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


def hold(files: tuple, digest: str, python: bool) -> tuple:
    """A Dask task that holds a package as plain data (`Package.files`, `Package.digest`,
    `Package.python`): a task, not scattered data, so the scheduler can make it again when the
    workers holding it die."""
    return files, digest, python


def run_batch(package: tuple, requests: list) -> list:
    """A Dask task: the answers to `requests`, in order, on this worker thread's engine for
    `package` (the result of [`hold`]), made at its first task. The engines live on the worker
    (one per package and thread, so no two tasks share one) and end with its process."""
    from distributed import get_worker

    package = Package(*package)
    engines = get_worker().__dict__.setdefault("wmr_engines", {})
    key = (package.digest, threading.get_ident())
    if key not in engines:
        engines[key] = Engine(package.unpack(), package.python)
    return [engines[key].run(r) for r in requests]
