"""Deadline misses of real-time runs with and without the bench console's pages: three
alternating rounds of a 5 s run at 1 ms (a) in the console with a script's page watching every
frame, (b) the same with a frozen page beside it, (c) `wmr-cosim --realtime` alone. Run from the
checkout after scripts/build-fmus: .venv/bin/python scripts/console-deadlines.py"""
import json
import os
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))
import test_console as tc  # noqa: E402  (its clients: a watching page, a frozen page)


def main():
    out = os.path.join(ROOT, "results", "console-deadlines")
    p = subprocess.Popen([tc.BIN, "--serve", "127.0.0.1:0", "--fmu-dir", os.path.join(ROOT, "target", "fmu"),
                          "--out", out], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    url = p.stdout.readline().split()[-1].rstrip("/")

    def console(frozen):
        ws = tc.socket_client(url)
        f = tc.frozen_page(url) if frozen else None
        ws.send(json.dumps({"cmd": "start", "system": "wmr_closed_loop", "parameter_set": "proposed",
                            "speed": 1, "stop": 5}))
        started, _ = tc.frames_until(ws, "started")
        done, _ = tc.frames_until(ws, "done", 60, started["run"])
        ws.close()
        if f:
            f.close()
        return done["pacing"]

    try:
        for _ in range(3):
            print("console, a page watching:         ", console(False))
            print("console, a watching and a frozen page:", console(True))
            r = subprocess.run([tc.BIN, "--realtime", "--stop", "5", "--out", os.path.join(out, "plain")],
                               cwd=ROOT, capture_output=True, text=True, check=True)
            print("wmr-cosim --realtime, no console:  ", next(l for l in r.stderr.splitlines() if "real time" in l))
    finally:
        p.terminate()


if __name__ == "__main__":
    main()
