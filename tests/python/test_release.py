"""The release as a user gets it (scripts/release): the bundle's FMUs validate, the checksums
check, two builds give the same bytes, and the harness wheel, installed into a fresh virtual
environment outside the checkout with its dependencies from the registry, runs every command
there with nothing of the checkout in reach."""
import csv
import hashlib
import json
import os
import re
import subprocess
import sys
import tomllib
import zipfile

import pytest
from fmpy.validation import validate_fmu

from conftest import FMUS, ROOT

# The Python snippet of docs/python.md ("fmpy, and other FMI 2.0 tools"), as a user outside the
# checkout runs it (no fmu_dir).
SNIPPET = """
from wmrharness import master
plan = master.plan(parameter_set="ism", sets=["plant.m=40"], stop=2.0)
loop = master.Session(plan)
h = plan["step"]
for t in plan["times"][:-1]:
    loop.advance(t, h)
plant, ctrl = loop.fmus
print(ctrl.slave.getReal(ctrl.vr(["e1", "e2", "e3"])))
loop.close()
"""

SWEEP = """
[sweep]
system = "wmr_closed_loop"
parameter_set = "proposed"
stop = 1.0
step = 1e-3

[grid]
"controller.k1" = [1.0, 2.0]
"""


def release(out):
    done = subprocess.run([os.path.join(ROOT, "scripts", "release"), str(out)], capture_output=True, text=True,
                          cwd=ROOT)
    assert done.returncode == 0, done.stdout + done.stderr[-4000:]
    return sorted(os.listdir(out))


@pytest.fixture(scope="module")
def dist(tmp_path_factory):
    """Two releases of this tree, in two folders."""
    first, second = tmp_path_factory.mktemp("dist1"), tmp_path_factory.mktemp("dist2")
    return first, second, release(first), release(second)


def test_two_releases_are_the_same_bytes_and_their_checksums_check(dist):
    first, second, names, again = dist
    with open(os.path.join(ROOT, "Cargo.toml"), "rb") as f:
        version = tomllib.load(f)["workspace"]["package"]["version"]
    # the binary needs glibc 2.34 and no Python ABI: auditwheel's tag, and py3-none
    assert names == again == sorted(["SHA256SUMS", f"wmr-fmus-{version}.zip",
                                     f"wmrharness-{version}-py3-none-manylinux_2_34_x86_64.whl"]), names
    for name in names:
        assert (first / name).read_bytes() == (second / name).read_bytes(), f"{name} differs between two runs"
    check = subprocess.run(["sha256sum", "-c", "SHA256SUMS"], cwd=first, capture_output=True, text=True)
    assert check.returncode == 0 and check.stdout.count(": OK") == 2, check.stdout + check.stderr


def test_the_bundle_holds_every_fmu_of_both_versions_valid(dist, tmp_path):
    first, _, names, _ = dist
    bundle = first / next(n for n in names if n.startswith("wmr-fmus-"))
    with zipfile.ZipFile(bundle) as z:
        z.extractall(tmp_path)
        listed = z.namelist()
    root = tmp_path / bundle.name.removesuffix(".zip")
    for name in ("README.md", "interface.md", "LICENSE-MIT", "LICENSE-APACHE", "CHANGELOG.md",
                 "ssp/wmr_closed_loop.ssp", "osp/OspSystemStructure.xml", "scenarios/payload.json"):
        assert (root / name).is_file(), name
    for fmi in ("fmi2", "fmi3"):
        for fmu in FMUS:
            path = root / fmi / f"{fmu}.fmu"
            assert validate_fmu(str(path)) == [], path
    assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in zipfile.ZipFile(bundle).infolist()), listed[:3]


@pytest.fixture(scope="module")
def installed(dist, tmp_path_factory):
    """A fresh virtual environment in a folder of its own with the wheel (and its sweep extra)
    installed from the release, the registry giving the dependencies (at the versions the
    checkout pins, so the run is repeatable), and the environment a user's shell would give it:
    nothing of the checkout on PATH, no WMR_* variable."""
    first, _, names, _ = dist
    wheel = first / next(n for n in names if n.endswith(".whl"))
    home = tmp_path_factory.mktemp("user")
    venv = home / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    # requirements.txt as constraints (which take no extras)
    pins = [re.sub(r"\[.*\]", "", line) for line in open(os.path.join(ROOT, "requirements.txt"))
            if line.strip() and not line.startswith("#")]
    (home / "constraints.txt").write_text("".join(pins))
    pip = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                          "-c", str(home / "constraints.txt"), f"{wheel}[sweep]"],
                         capture_output=True, text=True)
    assert pip.returncode == 0, pip.stdout + pip.stderr[-4000:]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("WMR_", "PYTHON", "VIRTUAL_ENV"))}
    env["PATH"] = os.pathsep.join([str(venv / "bin"), "/usr/bin", "/bin"])
    env["HOME"] = str(home)
    work = home / "work"
    work.mkdir()
    return venv, env, work, first


def user(installed, *args, **kw):
    venv, env, work, _ = installed
    done = subprocess.run(list(args), cwd=work, env=env, capture_output=True, text=True, **kw)
    assert done.returncode == 0, f"{args}: {done.stdout[-2000:]}\n{done.stderr[-4000:]}"
    return done.stdout


def test_nothing_of_the_checkout_is_in_reach(installed):
    venv, env, work, _ = installed
    out = user(installed, str(venv / "bin" / "python"), "-c",
               "import json, shutil, sys, wmrharness, wmrharness.paths as p; "
               "print(json.dumps([sys.path, wmrharness.__file__, p.fmu_dir(), p.systems_dir(), p.wmr_cosim(), "
               "p.examples_dir(), shutil.which('wmr-cosim')]))")
    sys_path, package, fmu_dir, systems, cosim, examples, on_path = json.loads(out)
    inside = [p for p in [*sys_path, package, fmu_dir, systems, cosim, examples, on_path, *env["PATH"].split(":")]
              if p and os.path.realpath(p).startswith(os.path.realpath(ROOT) + os.sep)]
    assert inside == [], inside
    assert package.startswith(str(venv)) and fmu_dir.startswith(str(venv)) and cosim == str(venv / "bin" / "wmr-cosim")


def test_the_installed_harness_runs_section_v_as_the_checkout_does(installed, tmp_path):
    venv, env, work, _ = installed
    user(installed, str(venv / "bin" / "wmrharness"), "run", "--config", "proposed", "--out", "run")
    theirs = json.loads((work / "run" / "metrics.json").read_text())
    subprocess.run([os.path.join(ROOT, ".venv", "bin", "wmrharness"), "run", "--config", "proposed", "--out",
                    str(tmp_path / "run")], cwd=ROOT, check=True, capture_output=True)
    ours = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert theirs == ours
    assert hashlib.sha256((work / "run" / "signals.csv").read_bytes()).digest() == \
        hashlib.sha256((tmp_path / "run" / "signals.csv").read_bytes()).digest()


def test_the_readme_snippet_runs_without_an_fmu_folder(installed):
    venv, *_ = installed
    errors = [float(x) for x in user(installed, str(venv / "bin" / "python"), "-c", SNIPPET).strip(" []\n").split(",")]
    assert len(errors) == 3 and all(abs(e) < 1.0 for e in errors), errors


def test_score_and_sweep_run_from_the_installed_release(installed, tmp_path):
    venv, env, work, dist_dir = installed
    bundle = next(p for p in dist_dir.iterdir() if p.name.startswith("wmr-fmus-"))
    with zipfile.ZipFile(bundle) as z:
        baseline = z.extract(f"{bundle.name.removesuffix('.zip')}/fmi2/wmr_baseline.fmu", tmp_path)
    user(installed, str(venv / "bin" / "wmrharness"), "score", "--controller", baseline, "--quick", "--workers", "1",
         "--out", "score")
    assert (work / "score" / "SCORECARD.md").is_file()
    (work / "sweep.toml").write_text(SWEEP)
    user(installed, str(venv / "bin" / "wmrharness"), "sweep", "--spec", "sweep.toml", "--workers", "1", "--out", "sweep")
    with open(work / "sweep" / "runs.csv") as f:
        runs = list(csv.DictReader(f))
    assert [(r["controller.k1"], r["status"]) for r in runs] == [("1.0", "ok"), ("2.0", "ok")], runs
    # a shipped example is found by its name alone
    out = user(installed, str(venv / "bin" / "python"), "-c",
               "from wmrharness.sweep import spec; print(spec.load('sweep-grid.toml').path)")
    assert out.strip().startswith(str(venv))


def test_interface_and_trajectories_run_from_the_installed_release(installed):
    """`interface` prints the tables of the shipped FMUs (the checkout's, to the character) and
    `trajectories` runs the trajectory loop of the shipped system file."""
    venv, env, work, _ = installed
    theirs = user(installed, str(venv / "bin" / "wmrharness"), "interface")
    ours = subprocess.run([os.path.join(ROOT, ".venv", "bin", "wmrharness"), "interface"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout
    assert theirs == ours and "wmr_controller" in theirs
    user(installed, str(venv / "bin" / "wmrharness"), "trajectories", "--stop", "2", "--out", "trajectories")
    assert (work / "trajectories" / "TRAJECTORIES.md").is_file()


def test_a_user_s_own_fmu_folder_overrides_the_shipped_one(installed, tmp_path):
    """With the FMUs of another folder named (`--fmu-dir`), the installed harness runs those:
    a folder without the controller is an error naming that folder, not a quiet fallback."""
    venv, env, work, _ = installed
    mine = tmp_path / "my-fmus"
    mine.mkdir()
    done = subprocess.run([str(venv / "bin" / "wmrharness"), "run", "--stop", "0.1", "--fmu-dir", str(mine), "--out",
                           "mine"], cwd=work, env=env, capture_output=True, text=True)
    assert done.returncode != 0 and str(mine) in done.stderr, done.stderr
