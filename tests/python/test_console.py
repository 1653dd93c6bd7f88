"""The bench console (`wmr-cosim --serve`) in a real browser (Debian's chromium, headless, driven
by selenium) and at its doors: a real-time run started from the page, samples arriving in the
plot, an override applied from the page and seen in the downloaded signals.csv, the page's
actions.json replaying the run bit for bit, a page closed mid-run and one that stopped reading
costing the run nothing (watched by a second connection, which sees what a second browser
would), and the refusals of a foreign Host, a foreign Origin and paths that leave the run's
folder."""
import json
import os
import shutil
import socket
import subprocess
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

from conftest import FMU_DIR, ROOT

BIN = os.path.join(ROOT, "target", "release", "wmr-cosim")
CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@pytest.fixture(scope="module")
def console(tmp_path_factory):
    out = tmp_path_factory.mktemp("console")
    p = subprocess.Popen([BIN, "--serve", "127.0.0.1:0", "--fmu-dir", FMU_DIR, "--out", str(out)],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    assert line.startswith("console on http://"), (line, p.stderr.read() if p.poll() is not None else "")
    url = line.split()[-1].rstrip("/")
    yield url, out
    p.terminate()
    p.wait(timeout=10)


def get(url, headers=None):
    req = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def upgrade(url, origin):
    """The status line of a WebSocket handshake to /ws with `origin` (None: no Origin header)."""
    host = url.removeprefix("http://")
    addr, port = host.rsplit(":", 1)
    with socket.create_connection((addr, int(port)), timeout=10) as s:
        lines = ["GET /ws HTTP/1.1", f"Host: {host}", "Upgrade: websocket", "Connection: Upgrade",
                 "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==", "Sec-WebSocket-Version: 13"]
        if origin:
            lines.append(f"Origin: {origin}")
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        return s.recv(4096).decode(errors="replace").split("\r\n")[0]


def test_the_console_lets_in_only_its_own_page_and_its_own_files(console):
    url, _ = console
    assert get(url + "/")[0] == 200
    assert get(url + "/lib/uPlot.iife.min.js")[0] == 200, "scripts/setup installs uPlot (npm ci)"
    # A name that was rebound to 127.0.0.1 is not this server.
    host = url.removeprefix("http://")
    assert get(url + "/", {"Host": f"bench.example.com:{host.rsplit(':', 1)[1]}"})[0] == 403
    # The page's WebSocket, not another site's.
    assert " 101 " in upgrade(url, url)
    assert " 101 " in upgrade(url, None), "a client without a page (a script) may connect"
    assert " 403 " in upgrade(url, "http://evil.example")
    assert " 403 " in upgrade(url, f"http://localhost.evil.example:{host.rsplit(':', 1)[1]}")
    # A path from outside is a name or nothing: no way out of a run's folder or the web folder.
    for path in ["/runs/..%2F..%2FCargo.toml/signals.csv", "/runs/run1/..%2F..%2FCargo.toml",
                 "/runs/%2e%2e/%2e%2e", "/..%2FCargo.toml", "/app.js/../../Cargo.toml",
                 "/runs/run1/%2Fetc%2Fpasswd", "/lib/..%2F..%2Fpackage.json"]:
        status, body = get(url + path)
        assert status == 404 and b"[package]" not in body and b"root:" not in body, (path, status)


def socket_client(url):
    import websocket  # websocket-client, which selenium brings

    ws = websocket.create_connection(url.replace("http://", "ws://") + "/ws", timeout=30)
    hello = json.loads(ws.recv())
    assert hello["type"] == "hello" and {s["name"] for s in hello["catalog"]["systems"]} >= {"wmr_closed_loop", "wmr_hil_loop"}
    return ws


def frames_until(ws, kind, seconds=60, run=None):
    """The frames up to the first of type `kind` (or `failed`), of run `run` if given (a page
    that connects gets the frames of the last run first)."""
    seen = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        f = json.loads(ws.recv())
        seen.append(f)
        if f["type"] in (kind, "failed") and run in (None, f.get("run")):
            return f, seen
    raise AssertionError(f"no {kind} frame in {seconds} s: {[f['type'] for f in seen][-10:]}")


def test_a_command_from_a_script_is_checked_as_a_scenario_is(console):
    url, _ = console
    ws = socket_client(url)
    for cmd, needle in [
        ({"cmd": "start", "system": "../systems/wmr_closed_loop", "parameter_set": "proposed"}, 'unknown system "../systems/wmr_closed_loop"'),
        ({"cmd": "start", "system": "wmr_closed_loop", "parameter_set": "fast"}, 'unknown parameter set "fast"'),
        ({"cmd": "start", "system": "wmr_closed_loop", "parameter_set": "proposed", "scenario": "/etc/passwd"}, 'unknown scenario "/etc/passwd"'),
        ({"cmd": "start", "system": "wmr_closed_loop", "parameter_set": "proposed", "speed": -1}, "speed -1"),
        ({"cmd": "act", "action": {"model": "plant", "variable": "m", "action": "override", "value": 40}}, "no run is going on"),
        ({"cmd": "launch"}, 'unknown command "launch"'),
    ]:
        ws.send(json.dumps(cmd))
        answer = json.loads(ws.recv())
        assert answer["type"] == "error" and needle in answer["message"], (cmd, answer)
    # While a run goes: a fixed parameter, a value out of range and one the FMU's rule refuses.
    ws.send(json.dumps({"cmd": "start", "system": "wmr_closed_loop", "parameter_set": "proposed", "speed": 1, "stop": 3}))
    frames_until(ws, "started")
    for action, needle in [
        ({"model": "plant", "variable": "R", "action": "override", "value": 1}, "plant.R is a fixed parameter"),
        ({"model": "sensor", "variable": "delay", "action": "override", "value": 1}, 'unknown model "sensor"'),
        ({"model": "plant", "variable": "u_max", "action": "override", "value": -1}, "below its minimum"),
        ({"model": "plant", "variable": "I", "action": "override", "value": 1}, "must exceed m*d^2"),
    ]:
        ws.send(json.dumps({"cmd": "act", "action": action}))
        while True:
            answer = json.loads(ws.recv())
            if answer["type"] in ("error", "accepted"):
                break
        assert answer["type"] == "error" and needle in answer["message"], (action, answer)
    ws.send(json.dumps({"cmd": "start", "system": "wmr_closed_loop", "parameter_set": "proposed"}))
    while (answer := json.loads(ws.recv()))["type"] not in ("error", "accepted"):
        pass
    assert "is going on: stop it first" in answer["message"], answer
    ws.send(json.dumps({"cmd": "stop"}))
    done, _ = frames_until(ws, "done")
    assert done["type"] == "done" and done["stopped"], done
    ws.close()


@pytest.fixture
def browser(tmp_path):
    if not (CHROMIUM and DRIVER):
        pytest.fail("chromium and chromedriver are missing: scripts/setup installs them")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    downloads = tmp_path / "downloads"
    downloads.mkdir()
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1250"):
        opts.add_argument(arg)
    opts.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                           "download.prompt_for_download": False})
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    driver.downloads = downloads
    yield driver
    try:
        driver.quit()
    except Exception:  # a test that closed the browser itself
        pass


def wait(predicate, seconds, what, driver=None):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    said = ""
    if driver is not None:
        from selenium.webdriver.common.by import By
        said = f"; the page says {driver.find_element(By.ID, 'status').text!r}, its log " + \
            repr([li.text for li in driver.find_elements(By.CSS_SELECTOR, "#log li")])
    raise AssertionError(f"{what}: not within {seconds} s{said}")


def start_from_page(d, url, stop):
    """Opens the page, starts a real-time run of the closed loop to `stop` from it, and waits
    for samples in its plot."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    d.get(url + "/")
    wait(lambda: d.find_elements(By.CSS_SELECTOR, "#system option"), 20, "the catalog", d)
    Select(d.find_element(By.ID, "system")).select_by_value("wmr_closed_loop")
    Select(d.find_element(By.ID, "parameter-set")).select_by_value("proposed")
    field = d.find_element(By.ID, "stop")
    field.clear()
    field.send_keys(str(stop))
    before = d.execute_script("return run")  # a page that connects shows the last run first
    d.find_element(By.ID, "start").click()
    wait(lambda: d.execute_script("return run") != before, 10, "the run's start", d)
    # Samples arrive in the plot while the run goes, in real time.
    wait(lambda: int(d.find_element(By.ID, "samples").text) > 20, 10, "samples in the plot", d)
    return d.execute_script("return run")


def test_a_real_time_run_from_the_page(console, browser, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    url, out = console
    d = browser
    run = start_from_page(d, url, 4)
    started = d.execute_script("return data.t[data.t.length - 1]")
    assert 0 < started < 3.0, started
    assert d.execute_script("return plots.path.data[1][0].length") > 20, "the x-y path is drawn"
    # A push from the page, while it runs.
    Select(d.find_element(By.ID, "model")).select_by_value("plant")
    Select(d.find_element(By.ID, "variable")).select_by_value("push_v")
    Select(d.find_element(By.ID, "action")).select_by_value("override")
    value = d.find_element(By.ID, "value")
    value.clear()
    value.send_keys("10")
    d.find_element(By.ID, "apply").click()
    applied = wait(lambda: [li.text for li in d.find_elements(By.CSS_SELECTOR, "#log li") if "plant.push_v override 10" in li.text and li.text.startswith("t = ")],
                   10, "the push applied")
    t_push = float(applied[0].split()[2])
    if os.environ.get("WMR_SCREENSHOT"):
        time.sleep(0.8)
        d.save_screenshot(os.environ["WMR_SCREENSHOT"])
    wait(lambda: d.find_elements(By.ID, "download-signals-csv"), 15, "the run's end")
    d.find_element(By.ID, "download-signals-csv").click()
    d.find_element(By.ID, "download-actions-json").click()
    csv_path = d.downloads / f"{run}-signals.csv"
    actions_path = d.downloads / f"{run}-actions.json"
    wait(lambda: csv_path.is_file() and actions_path.is_file(), 10, "the downloads")
    assert csv_path.read_bytes() == (out / run / "signals.csv").read_bytes()
    # The push is in the downloaded signals: the pose leaves a run without it at the point after.
    calm = tmp_path / "calm"
    subprocess.run([BIN, "--fmu-dir", FMU_DIR, "--stop", "4", "--out", str(calm)], check=True, capture_output=True)
    pushed = np.genfromtxt(csv_path, delimiter=",", names=True)
    plain = np.genfromtxt(calm / "signals.csv", delimiter=",", names=True)
    first = pushed["time"][np.flatnonzero(pushed["x"] != plain["x"])[0]]
    assert first == pytest.approx(t_push + 1e-3), (first, t_push)
    # actions.json is the scenario file that plays the run again, to the bit.
    actions = json.loads(actions_path.read_text())
    assert [(e["model"], e["variable"], e["action"], e["value"]) for e in actions["events"]] == [("plant", "push_v", "override", 10.0)]
    replay = tmp_path / "replay"
    subprocess.run([BIN, "--fmu-dir", FMU_DIR, "--stop", "4", "--scenario", str(actions_path), "--out", str(replay)],
                   check=True, capture_output=True, cwd=ROOT)
    assert (replay / "signals.csv").read_bytes() == csv_path.read_bytes()


def frozen_page(url):
    """A page that opened its WebSocket and then never reads again, with a receive buffer of
    4 KiB: the server's sends to it stall at once."""
    host = url.removeprefix("http://")
    addr, port = host.rsplit(":", 1)
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.connect((addr, int(port)))
    s.sendall(("\r\n".join(["GET /ws HTTP/1.1", f"Host: {host}", "Upgrade: websocket", "Connection: Upgrade",
                             "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==", "Sec-WebSocket-Version: 13",
                             f"Origin: {url}"]) + "\r\n\r\n").encode())
    assert b" 101 " in s.recv(200)
    return s


def test_a_page_closed_mid_run_costs_the_run_nothing(console, browser):
    url, _ = console
    watcher = socket_client(url)  # a second page: it sees the same frames
    frozen = frozen_page(url)  # and a third that stopped reading
    d = browser
    run = start_from_page(d, url, 3)
    d.quit()  # the page is gone mid-run
    done, seen = frames_until(watcher, "done", 30, run)
    watcher.close()
    frozen.close()
    assert done["type"] == "done" and not done["stopped"] and done["points"] == 3001, done
    # The second page saw the whole run: its start and a sample every 10 ms of it.
    ours = seen[next(i for i, f in enumerate(seen) if f["type"] == "started" and f["run"] == run):]
    assert sum(len(f["t"]) for f in ours if f["type"] == "samples") == 301
    print(done["pacing"])
    if os.environ.get("WMR_QUIET_MACHINE"):
        # On a machine nothing else loads, the paced loop meets every deadline.
        assert done["deadline_misses"] == 0, done["pacing"]
