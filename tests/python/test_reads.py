"""A getter never changes a simulation: any number of reads of any variable, at any point a
master may read, leaves every signal of every FMU bit-identical, in both FMI versions. Checked
on each FMU alone (an FMU state restored and the second half rerun under other read patterns)
and on the closed loop in Gauss-Seidel and Jacobi order with random extra reads."""
import numpy as np
import pytest

from units import H, VERSIONS, Unit, initialised, inputs, path

# Each FMU with parameters that give its state something to carry (the controller in both
# output timings and with its prefilter; the sensor's noise, losses and delay line).
CASES = [
    ("wmr_plant", {}),
    ("wmr_controller", {}),
    ("wmr_controller", {"output_timing": 1}),
    ("wmr_controller", {"output_timing": 1, "prefilter": 10.0}),
    ("wmr_controller", {"reference": 2}),
    ("wmr_controller", {"reference": 2, "output_timing": 1}),
    ("wmr_reference", {"profile": 2, "omega_a": 0.8}),
    ("wmr_reference", {"profile": 3, "v_a": 0.5}),
    ("wmr_baseline", {}),
    ("wmr_baseline", {"reference": 2, "u_max": 2.0}),
    ("wmr_sensor", {"sigma_xy": 1e-3, "sigma_phi": 1e-3, "dropout": 0.2, "delay": 2e-3}),
]


class Reads:
    """A pattern of reads: "none", "every" (every output before and after the inputs are set
    and after the step), or "random" (random variables of any causality, any count)."""

    def __init__(self, kind, seed=0):
        self.kind, self.rng = kind, np.random.default_rng(seed)

    def __call__(self, unit):
        if self.kind == "every":
            unit.get(unit.outputs())
        elif self.kind == "random":
            reals = [n for n, t in unit.types.items() if t in ("Real", "Float64")]
            for _ in range(self.rng.integers(0, 3)):
                unit.get(list(self.rng.choice(reals, size=self.rng.integers(1, 6))))


def drive(unit, name, k0, k1, reads):
    for k in range(k0, k1):
        reads(unit)
        for n, v in inputs(name, k).items():
            unit.set(n, v)
        reads(unit)
        unit.step(k * H, H)
        reads(unit)
    for n, v in inputs(name, k1).items():
        unit.set(n, v)
    return np.array(unit.get(unit.outputs()))


def bits(a):
    return np.asarray(a, dtype=float).view(np.uint64).tolist()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name, params", CASES)
def test_a_restored_state_reruns_to_the_same_bits_whatever_the_reads(version, name, params):
    half, end = 300, 600
    u = initialised(version, name, params, "reads")
    drive(u, name, 0, half, Reads("every"))
    state = u.get_state()
    ends = {"none": drive(u, name, half, end, Reads("none"))}
    for kind, seed in [("every", 0), ("random", 1), ("random", 2)]:
        u.set_state(state)
        ends[f"{kind}{seed}"] = drive(u, name, half, end, Reads(kind, seed))
    u.close()
    fresh = initialised(version, name, params, "fresh")
    ends["fresh, no reads"] = drive(fresh, name, 0, end, Reads("none"))
    fresh.close()
    want = bits(ends["none"])
    for kind, got in ends.items():
        assert bits(got) == want, f"{name} {params} FMI {version}: reads {kind} changed the outputs"


def closed_loop(version, scheme, extra):
    """2 s of the closed loop: the plant's outputs and the controller's at the master's own reads
    every point, with `extra` reads (a Reads) before and after every call of the exchange."""
    plant = initialised(version, "wmr_plant", {}, f"p-{scheme}")
    ctrl = Unit(path(version, "wmr_controller"), f"c-{scheme}")
    for n, v in zip(["x", "y", "phi"], plant.get(["x", "y", "phi"])):
        ctrl.set(n, v)
    ctrl.fmu.exitInitializationMode()
    units = [plant, ctrl]

    def noise():
        for u in units:
            extra(u)

    rows = []
    for k in range(2001):
        noise()
        if scheme == "gauss-seidel":
            pose = plant.get(["x", "y", "phi"])
            noise()
            for n, v in zip(["x", "y", "phi"], pose):
                ctrl.set(n, v)
            noise()
            u = ctrl.get(["u1", "u2"])
        else:
            pose = plant.get(["x", "y", "phi"])
            noise()
            u = ctrl.get(["u1", "u2"])
            noise()
            for n, v in zip(["x", "y", "phi"], pose):
                ctrl.set(n, v)
        noise()
        for n, v in zip(["u1", "u2"], u):
            plant.set(n, v)
        noise()
        rows.append(list(plant.get(plant.outputs())) + list(u))
        if k < 2000:
            plant.step(k * H, H)
            noise()
            ctrl.step(k * H, H)
    for x in units:
        x.close()
    return np.array(rows)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_random_extra_reads_leave_the_closed_loop_bit_identical(version, scheme):
    want = bits(closed_loop(version, scheme, Reads("none")).ravel())
    for seed in (11, 12):
        got = bits(closed_loop(version, scheme, Reads("random", seed)).ravel())
        assert got == want, f"seed {seed}: extra reads changed the loop"
    assert bits(closed_loop(version, scheme, Reads("every")).ravel()) == want
