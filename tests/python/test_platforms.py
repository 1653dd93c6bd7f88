"""Every archive's binaries, each on its own platform: the Linux x86-64 library natively, the
Windows one under Wine, the aarch64 one under qemu. One master (tests/platform/master.c, built
for each platform) runs the closed loop of section V and the checks, and the platforms'
signals are compared bit for bit."""
import functools
import os
import re
import shutil
import struct
import subprocess
import tomllib
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, FMUS, ROOT, section_v

MASTER = os.path.join(ROOT, "tests", "platform", "master.c")
STAND_IN = os.path.join(ROOT, "tests", "platform", "bcryptprimitives.c")
HEADERS = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
# The Windows panic-injection build (scripts/test makes it with scripts/cargo-cross).
PANIC_DLL_DIR = os.environ.get(
    "WMR_PANIC_DLL_DIR", os.path.join(ROOT, "target", "panic-injection-cross", "x86_64-pc-windows-gnu", "release"))


class Platform:
    def __init__(self, tuple_, fmi2_folder, extension, compiler, libraries, runner):
        self.tuple, self.fmi2_folder, self.extension = tuple_, fmi2_folder, extension
        self.compiler, self.libraries, self.runner = compiler, libraries, runner

    def folder(self, fmi):
        return self.fmi2_folder if fmi == 2 else self.tuple

    @property
    def windows(self):
        return self.extension == "dll"

    def path(self, p):
        """`p` as a program on this platform names it (Wine sees the Linux root as drive Z:)."""
        return "Z:" + str(p).replace("/", "\\") if self.windows else str(p)


PLATFORMS = [
    Platform("x86_64-linux", "linux64", "so", "gcc", ["-ldl"], []),
    Platform("x86_64-windows", "win64", "dll", "x86_64-w64-mingw32-gcc", [], ["wine"]),
    Platform("aarch64-linux", "aarch64-linux", "so", "aarch64-linux-gnu-gcc", ["-ldl"],
             ["qemu-aarch64-static", "-L", "/usr/aarch64-linux-gnu"]),
]
NATIVE = PLATFORMS[0]
IDS = [p.tuple for p in PLATFORMS]


def archive(fmu, fmi):
    return os.path.join(FMU_DIR, f"{fmu}.fmu") if fmi == 2 else os.path.join(FMU_DIR, "fmi3", f"{fmu}.fmu")


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A folder with the master built for each platform (and, beside the Windows one, the stand-in
    for Wine's missing bcryptprimitives.dll) and every archive of plant and controller unpacked."""
    root = tmp_path_factory.mktemp("platforms")
    for p in PLATFORMS:
        folder = root / p.tuple
        folder.mkdir()
        exe = folder / ("master.exe" if p.windows else "master")
        subprocess.run([p.compiler, "-std=c11", "-O2", "-Wall", "-Werror", "-Wno-format-truncation",
                        "-ffp-contract=off", "-I", HEADERS, "-o", str(exe), MASTER, *p.libraries], check=True)
        if p.windows:
            subprocess.run([p.compiler, "-shared", "-O2", "-Wall", "-Werror", "-o",
                            str(folder / "bcryptprimitives.dll"), STAND_IN, "-ladvapi32"], check=True)
    for fmi in (2, 3):
        for fmu in ("wmr_plant", "wmr_controller"):
            with zipfile.ZipFile(archive(fmu, fmi)) as z:
                z.extractall(root / f"fmi{fmi}" / fmu)
    return root


def wine_environment(root):
    env = dict(os.environ)
    # A prefix of the test's own, quiet, without Mono and Gecko (the master needs neither).
    env.update(WINEPREFIX=str(root / "wineprefix"), WINEDEBUG="-all", WINEDLLOVERRIDES="mscoree,mshtml=")
    return env


def run_master(work, platform, *args, check=True):
    exe = work / platform.tuple / ("master.exe" if platform.windows else "master")
    env = wine_environment(work) if platform.windows else None
    done = subprocess.run([*platform.runner, str(exe), *map(str, args)], capture_output=True, text=True, env=env,
                          timeout=900)
    if check and done.returncode != 0:
        raise AssertionError(f"{platform.tuple}: master {' '.join(map(str, args))} exited {done.returncode}:\n"
                             f"{done.stdout}\n{done.stderr[-4000:]}")
    return done


@functools.cache
def wiring():
    """The closed loop's connections (systems/wmr_closed_loop.toml) as (from, to) names."""
    with open(os.path.join(ROOT, "systems", "wmr_closed_loop.toml"), "rb") as f:
        system = tomllib.load(f)
    return [tuple(c[k].split(".", 1) for k in ("from", "to")) for c in system["connection"]]


RECORDED = [("plant", n) for n in ("x", "y", "phi", "v", "omega")] + [("controller", "u1"), ("controller", "u2")]


def write_plan(work, platform, fmi, interface="cs", steps=20000, fmus=("plant", "controller"), library=None):
    """The plan of the closed loop (plant, controller, Gauss-Seidel, 1 ms) for `platform`'s
    binaries; `library` replaces the first FMU's library."""
    lines = [f"fmi {fmi}", f"interface {interface}", "step 0.001", f"steps {steps}"]
    vrs = {}
    for index, name in enumerate(fmus):
        unpacked = work / f"fmi{fmi}" / f"wmr_{name}"
        md = read_model_description(str(unpacked))
        vrs[name] = {v.name: v.valueReference for v in md.modelVariables}
        lib = unpacked / "binaries" / platform.folder(fmi) / f"{md.coSimulation.modelIdentifier}.{platform.extension}"
        if index == 0 and library is not None:
            lib = library
        token = md.guid
        resources = unpacked / "resources"
        if fmi == 2:
            uri = "file:///" + platform.path(resources).lstrip("/").replace("\\", "/")
        else:
            uri = platform.path(resources) + ("\\" if platform.windows else "/")
        lines.append(f"fmu {name} {platform.path(lib)} {token} {uri}")
        if interface == "me":
            lines.append(f"states {index} {md.numberOfContinuousStates}")
    index = {name: k for k, name in enumerate(fmus)}
    for (src, out), (dst, inp) in wiring():
        if src in index and dst in index:
            lines.append(f"connect {index[src]} {vrs[src][out]} {index[dst]} {vrs[dst][inp]}")
    lines += [f"record {index[c]} {vrs[c][n]}" for c, n in RECORDED if c in index]
    path = work / f"plan-{platform.tuple}-fmi{fmi}-{interface}-{steps}-{'-'.join(fmus)}.txt"
    path.write_text("\n".join(lines) + "\n")
    return path


def signals(work, platform, fmi, interface):
    out = work / f"signals-{platform.tuple}-fmi{fmi}-{interface}.txt"
    run_master(work, platform, "run", write_plan(work, platform, fmi, interface), out)
    return out.read_text()


@pytest.mark.parametrize("fmi, interface", [(2, "cs"), (3, "cs"), (2, "me")], ids=["fmi2-cs", "fmi3-cs", "fmi2-me"])
def test_the_closed_loop_gives_the_same_bits_on_every_platform(work, fmi, interface):
    """Section V (20 s at 1 ms, plant and controller) from each platform's binaries: every
    recorded signal at every point equals the Linux x86-64 run's to the last bit."""
    native = signals(work, NATIVE, fmi, interface)
    rows = native.splitlines()
    assert len(rows) == 20001
    final = [struct_double(h) for h in rows[-1].split()]
    assert final[0] == 20.0 and all(abs(v) < 1e3 for v in final[1:]), final
    for p in PLATFORMS[1:]:
        theirs = signals(work, p, fmi, interface)
        if theirs != native:
            other = theirs.splitlines()
            first = next((k for k, (a, b) in enumerate(zip(rows, other)) if a != b), min(len(rows), len(other)))
            raise AssertionError(f"{p.tuple} differs from {NATIVE.tuple} first at point {first} of {len(rows)}: "
                                 f"{other[first:first + 1]} vs {rows[first:first + 1]}")


def struct_double(hex_bits):
    """The double of 16 hex digits (its IEEE bits, most significant first)."""
    return struct.unpack(">d", bytes.fromhex(hex_bits))[0]


def test_the_master_runs_the_loop_the_project_s_masters_run(work):
    """A check of the C master itself: its native run (FMI 2.0 Co-Simulation) gives, at every
    point, the bits of the fmpy harness's Gauss-Seidel run of section V."""
    rows = [[struct_double(h) for h in line.split()] for line in signals(work, NATIVE, 2, "cs").splitlines()]
    ours = np.array(rows)
    theirs = section_v("proposed")
    assert np.array_equal(ours[:, 0], theirs.t)
    for column, (component, name) in enumerate(RECORDED, start=1):
        signal = name if component == "plant" else f"{component}.{name}"
        assert np.array_equal(ours[:, column], theirs[signal]), signal


@pytest.mark.parametrize("platform", PLATFORMS, ids=IDS)
def test_state_round_trips_two_instances_and_refusals_on_every_platform(work, platform):
    """fmi2GetFMUstate/SetFMUstate and serialise/deserialise give the same continuation; two
    systems interleaved equal one alone; a forbidden call is fmi2Error with its reason in the
    logger."""
    plan = write_plan(work, platform, 2, steps=400)
    state = run_master(work, platform, "check-state", plan)
    assert "same bits after restoring" in state.stdout
    assert run_master(work, platform, "check-two", plan).stdout.strip() == "two: both equal one alone"
    refused = run_master(work, platform, "check-refuse", plan).stdout
    assert "refuse: refused with reasons" in refused, refused
    assert re.search(r"fmi2DoStep before initialisation: status 3, logged: 3 \w+: fmi2DoStep", refused), refused


@pytest.mark.parametrize("platform", PLATFORMS, ids=IDS)
def test_free_instance_releases_everything_on_every_platform(work, platform):
    """400 rounds of instantiate, 5 steps, free of plant and controller: the memory the process
    uses (the heap's bytes in use) grows by at most 256 kB (a master that never frees them adds
    390 kB a round, 156 MB in all)."""
    done = run_master(work, platform, "check-free", write_plan(work, platform, 2, steps=5), check=False)
    before, after = map(int, re.search(r"memory in use (\d+) kB -> (\d+) kB", done.stdout).groups())
    assert before > 0 and after - before <= 256 and done.returncode == 0, done.stdout + done.stderr[-2000:]


def test_the_panic_barrier_holds_on_windows(work):
    """The panic-injection build's DLL under Wine: the injected panic in fmi2DoStep is fmi2Fatal
    with its message logged, the instance refuses what follows, the host goes on, a new
    instance steps."""
    windows = PLATFORMS[1]
    dll = os.path.join(PANIC_DLL_DIR, "wmr_plant.dll")
    assert os.path.isfile(dll), (
        f"{dll} is missing: build it with `CARGO_TARGET_DIR=target/panic-injection-cross scripts/cargo-cross "
        "x86_64-windows --features panic-injection -p fmu-plant` (scripts/test does)")
    local = work / windows.tuple / "panic" / "wmr_plant.dll"
    local.parent.mkdir(exist_ok=True)
    shutil.copy(dll, local)
    plan = write_plan(work, windows, 2, steps=1, fmus=("plant",), library=local)
    trigger = {v.name: v.valueReference for v in read_model_description(archive("wmr_plant", 2)).modelVariables}
    done = run_master(work, windows, "check-panic", plan, trigger["internal_step"])
    assert "panic: fatal, the host survives, a new instance runs" in done.stdout, done.stdout
    assert "status 4, logged: 4 " in done.stdout and "injected fault" in done.stdout


def dll_imports(path):
    out = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", path], capture_output=True, text=True, check=True).stdout
    return sorted(set(re.findall(r"DLL Name: (\S+)", out))), out


# What Windows itself supplies (and Wine): the C runtime every Windows has (msvcrt), the kernel,
# and what Rust's standard library calls (userenv, ws2_32, the synchronisation API set,
# bcryptprimitives for ProcessPrng).
SYSTEM_DLLS = {"kernel32.dll", "msvcrt.dll", "ntdll.dll", "userenv.dll", "ws2_32.dll",
               "api-ms-win-core-synch-l1-2-0.dll", "bcryptprimitives.dll"}


def unpacked_binaries(fmu, fmi):
    with zipfile.ZipFile(archive(fmu, fmi)) as z:
        return {name: z.read(name) for name in z.namelist() if name.startswith("binaries/")}


@pytest.mark.parametrize("fmu", FMUS)
def test_every_archive_carries_every_platform_and_the_dlls_need_only_windows(fmu, tmp_path):
    """Both versions' archives hold the three platforms' libraries under each version's folder
    names; each DLL imports only DLLs of Windows itself (no libgcc_s, libwinpthread,
    libstdc++) and exports every function the Linux libraries export."""
    for fmi in (2, 3):
        names = sorted(unpacked_binaries(fmu, fmi))
        assert names == sorted(f"binaries/{p.folder(fmi)}/{fmu}.{p.extension}" for p in PLATFORMS), names
    libs = {}
    for name, data in unpacked_binaries(fmu, 2).items():
        libs[name.split("/")[1]] = path = tmp_path / name.replace("/", "_")
        path.write_bytes(data)
    # one library per platform, the same file in both versions' archives
    assert sorted(unpacked_binaries(fmu, 2).values()) == sorted(unpacked_binaries(fmu, 3).values())
    imports, _ = dll_imports(libs["win64"])
    assert {i.lower() for i in imports} <= SYSTEM_DLLS, imports
    linux = elf_exports(libs["linux64"])
    assert elf_exports(libs["aarch64-linux"]) == linux
    assert len(linux) > 60 and linux <= pe_exports(libs["win64"]), linux - pe_exports(libs["win64"])


def elf_exports(path):
    out = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.split()[-2] in ("T", "t")}


def pe_exports(path):
    out = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(path)], capture_output=True, text=True,
                         check=True).stdout
    table = out[out.index("[Ordinal/Name Pointer] Table"):]
    return set(re.findall(r"^\s*\[\s*\d+\]\s+(\S+)$", table, re.M))


@pytest.mark.parametrize("fmu", FMUS)
def test_fmpy_validates_every_archive_and_sees_each_platform(fmu):
    """fmpy's validation (which checks the platform folders) finds nothing in either version,
    and fmpy reads both x86 platforms from each archive (it names no aarch64 platform)."""
    for fmi in (2, 3):
        assert validate_fmu(archive(fmu, fmi)) == [], (fmu, fmi)
        assert set(fmpy.supported_platforms(archive(fmu, fmi))) >= {"linux64", "win64"}
