"""The sweep benchmark of scripts/bench-sweep (a module, since the LocalCluster's worker
processes start by importing the main module)."""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

from wmrharness import master
from wmrharness.sweep import engine, sweep

FMU_DIR = "target/fmu"

def rust_loop():
    with tempfile.TemporaryDirectory() as d:
        r = subprocess.run(["target/release/wmr-cosim", "--stop", "20", "--out", f"{d}/run"], capture_output=True, text=True, check=True)
    return float(re.search(r"in ([0-9.]+) s of wall time", r.stderr).group(1))


def fmpy_loop(plant, ctrl, resolved):
    for f in (plant, ctrl):
        f.slave.reset()
    t0 = time.perf_counter()
    master.run(stop=20.0, fmus=(plant, ctrl), resolved=resolved)
    return time.perf_counter() - t0


def main(RUNS):  # noqa: N803
    plant, ctrl = master.Fmu(f"{FMU_DIR}/wmr_plant.fmu", "plant"), master.Fmu(f"{FMU_DIR}/wmr_controller.fmu", "controller")
    resolved = master.plan(stop=20.0, fmu_dir=FMU_DIR)  # made once: the loop is timed
    rust_loop()
    fmpy_loop(plant, ctrl, resolved)
    bare = statistics.median(rust_loop() for _ in range(7))
    fmpy = statistics.median(fmpy_loop(plant, ctrl, resolved) for _ in range(5))

    pkg = engine.Package.of("systems/wmr_closed_loop.toml", [f"{FMU_DIR}/wmr_plant.fmu", f"{FMU_DIR}/wmr_controller.fmu"])
    with tempfile.TemporaryDirectory() as d:
        e = engine.Engine(pkg.unpack(d))
        e.run({"id": 0})
        times = []
        for k in range(20):
            t0 = time.perf_counter()
            assert e.run({"id": k, "set": [f"plant.m={30 + k * 0.1!r}"]})["status"] == "ok"
            times.append(time.perf_counter() - t0)
        e.close()
    per_run = statistics.median(times)

    results = []
    with tempfile.TemporaryDirectory() as d:
        spec = os.path.join(d, "spec.toml")
        masses = ", ".join(repr(28 + 8 * k / RUNS) for k in range(RUNS))
        open(spec, "w").write(f'[sweep]\nsystem = "wmr_closed_loop"\nstop = 20.0\n[grid]\n"plant.m" = [{masses}]\n')
        for workers in (1, 2):
            t0 = time.perf_counter()
            out = sweep(spec, os.path.join(d, f"w{workers}"), FMU_DIR, workers=workers, progress=False)
            total = time.perf_counter() - t0
            assert all(r["status"] == "ok" for r in out.rows)
            results.append((workers, out.info, total))

    print(f"20 s loop of section V (proposed, 1 ms), medians, {RUNS} runs per sweep, on {os.cpu_count()} cores:\n")
    print("| what | time per run | runs/s |\n|---|---|---|")
    print(f"| bare loop, Rust master (wmr-cosim, loop only) | {bare * 1e3:.1f} ms | {1 / bare:.1f} |")
    print(f"| bare loop, fmpy master (loop only) | {fmpy * 1e3:.1f} ms | {1 / fmpy:.1f} |")
    print(f"| sweep engine, one run after fmi2Reset (wmr-cosim --batch, metrics included) | {per_run * 1e3:.1f} ms | {1 / per_run:.1f} |")
    for workers, info, total in results:
        print(f"| sweep, LocalCluster of {workers} worker(s), batches of {info['batch']} | {info['wall'] / RUNS * 1e3:.1f} ms | "
              f"{RUNS / info['wall']:.1f} ({RUNS / total:.1f} with the cluster's start) |")
    print(f"\nengine overhead per run against the bare Rust loop: {(per_run - bare) * 1e3:+.1f} ms ({per_run / bare:.2f} x)")
    print(f"the Rust engine against the fmpy loop: {fmpy / per_run:.2f} x faster")
    w1, w2 = results[0][1]["wall"], results[1][1]["wall"]
    print(f"2 workers against 1: {w1 / w2:.2f} x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
