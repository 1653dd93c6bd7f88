"""A stock Dask cluster for the tests: `dask scheduler` and `dask worker` processes on
127.0.0.1, started in a folder outside the checkout with `wmrharness` unimportable in them, as
on a user's machine that has only dask."""
import os
import signal
import socket
import subprocess
import sys
import time

ENV = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
# A process of a stock cluster: dask's own command line, with `wmrharness` unimportable as on a
# machine that has only dask (the project's package is installed in this venv).
STOCK = ("import sys; sys.modules['wmrharness'] = None; "
         "from distributed.cli.dask_{0} import main; sys.argv[0] = 'dask {0}'; main()")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A `dask scheduler` and `dask worker` processes on 127.0.0.1."""

    def __init__(self, tmp_path, workers=2):
        self.address = f"tcp://127.0.0.1:{_free_port()}"
        self.logs = tmp_path
        self.home = tmp_path / "cluster"  # outside the checkout
        self.home.mkdir()
        self.procs = [self._spawn("scheduler", [sys.executable, "-c", STOCK.format("scheduler"), "--host", "127.0.0.1",
                                               "--port", self.address.rsplit(":", 1)[1], "--no-dashboard"])]
        self.workers = [self._spawn(f"worker{i}", [sys.executable, "-c", STOCK.format("worker"), self.address,
                                                  "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                                                  "--host", "127.0.0.1", "--name", f"w{i}"])
                        for i in range(workers)]
        self.procs += self.workers
        from distributed import Client
        deadline = time.monotonic() + 60
        while True:
            try:
                with Client(self.address, timeout="5s") as c:
                    c.wait_for_workers(workers, timeout=60)
                    return
            except (OSError, TimeoutError):
                if time.monotonic() > deadline:
                    raise

    def _spawn(self, name, cmd):
        log = open(self.logs / f"{name}.log", "wb")
        return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=ENV, cwd=self.home)

    def close(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
