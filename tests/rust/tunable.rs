//! Tunable parameters through the raw C ABI of the built archives, FMI 2.0 and 3.0 alike: a
//! change between steps acts from the next step on (and not on the present point's outputs
//! where the model says so), a value the model's rules refuse is an error that names the rule
//! and changes nothing, a fixed parameter stays refused, and the value is part of the FMU
//! state (restored in memory and across serialisation).
use std::ffi::c_int;

use wmr_fmu_tests::abi::{Abi, Handle};
use wmr_fmu_tests::raw::{Api, OK, Vr};
use wmr_fmu_tests::raw3::Api3;
use wmr_fmu_tests::{description, vr};

const ERROR: c_int = 3;
const H: f64 = 1e-3;

fn vrs(id: &str, names: &[&str]) -> Vec<Vr> {
    let md = description(id);
    names.iter().map(|n| vr(&md, n)).collect()
}

/// A fresh instance initialised at t = 0 with its start values.
fn started<A: Abi>(api: &A, log: &A::Log) -> Handle {
    let c = api.create(log, true);
    assert!(!c.is_null());
    if let Some(s) = api.setup(c, 0.0, None) {
        assert_eq!(s, OK);
    }
    assert_eq!(api.enter_init(c, 0.0, None), OK);
    assert_eq!(api.exit_init(c), OK);
    c
}

/// One step of a twin pair from point `k`: the same inputs on both, then the outputs `out` of
/// each at k (after whatever was set at k), then the step.
fn step_both<A: Abi>(
    api: &A,
    pair: [Handle; 2],
    k: usize,
    inputs: &[(Vr, f64)],
    out: &[Vr],
) -> [Vec<f64>; 2] {
    pair.map(|c| {
        for &(v, x) in inputs {
            let s = api.set_real(c, v, x);
            assert_eq!(s, OK, "k = {k}, vr {v}");
        }
        let (s, y) = api.get_reals(c, out);
        assert_eq!(s, OK, "{} get at k = {k}", A::VERSION);
        assert_eq!(
            api.step(c, k as f64 * H, H),
            OK,
            "{} step at k = {k}",
            A::VERSION
        );
        y
    })
}

fn plant<A: Abi>(api: &A) {
    const ID: &str = "wmr_plant";
    let [m, i, u1, u2] = vrs(ID, &["m", "I", "u1", "u2"])[..] else {
        unreachable!()
    };
    let out = vrs(ID, &["x", "y", "phi", "v", "omega"]);
    let log = A::Log::default();
    let pair = [started(api, &log), started(api, &log)];
    let inputs = [(u1, 6.0), (u2, 4.0)];
    let mut saved = std::ptr::null_mut();
    let mut serialised = None;
    let (mut twin, mut loaded) = (Vec::new(), Vec::new());
    for k in 0..200 {
        if k == 100 {
            assert_eq!(api.get_state(pair[0], &mut saved), OK);
            // A payload: a quarter more mass and inertia, on the first twin only.
            assert_eq!(api.set_real(pair[0], m, 40.0), OK);
            assert_eq!(api.set_real(pair[0], i, 24.31875), OK);
        }
        if k == 150 {
            serialised = api.serialized(pair[0]);
        }
        let [a, b] = step_both(api, pair, k, &inputs, &out);
        if k <= 100 {
            assert_eq!(a, b, "k = {k}: the payload acts from the next step on");
        }
        loaded.push(a);
        twin.push(b);
    }
    // Heavier: slower to accelerate under the same voltages.
    assert!(
        loaded[101][3] < twin[101][3],
        "{:?} vs {:?}",
        loaded[101],
        twin[101]
    );
    // The state saved before the change brings back the unloaded robot: it runs as the twin.
    assert_eq!(api.set_state(pair[0], saved), OK);
    assert_eq!(api.get_reals(pair[0], &[m, i]), (OK, vec![32.0, 19.455]));
    for (k, expected) in twin.iter().enumerate().take(110).skip(100) {
        let (s, y) = api.get_reals(pair[0], &out);
        assert_eq!((s, &y), (OK, expected), "k = {k}, restored");
        for &(v, x) in &inputs {
            assert_eq!(api.set_real(pair[0], v, x), OK);
        }
        assert_eq!(api.step(pair[0], k as f64 * H, H), OK);
    }
    let fresh = started(api, &log);
    // The serialised state of t = 0.15 s carries the payload into another instance.
    let buf = serialised.expect("the plant serialises its state");
    let mut st = std::ptr::null_mut();
    assert_eq!(api.deserialize(fresh, &buf, &mut st), OK);
    assert_eq!(api.set_state(fresh, st), OK);
    assert_eq!(api.get_reals(fresh, &[m, i]), (OK, vec![40.0, 24.31875]));
    let (s, y) = api.get_reals(fresh, &out);
    assert_eq!(
        (s, y),
        (OK, loaded[150].clone()),
        "t = 0.15 s of the loaded run"
    );
    assert_eq!(api.free_state(fresh, &mut st), OK);
    assert_eq!(api.free_state(pair[0], &mut saved), OK);
    for c in [pair[0], pair[1], fresh] {
        api.free(c);
    }
}

fn controller<A: Abi>(api: &A) {
    const ID: &str = "wmr_controller";
    let [k1, x, y, phi] = vrs(ID, &["k1", "x", "y", "phi"])[..] else {
        unreachable!()
    };
    let out = vrs(ID, &["u1", "u2", "v_c", "omega_c"]);
    let log = A::Log::default();
    let pair = [started(api, &log), started(api, &log)];
    let inputs = [(x, 0.1), (y, 0.2), (phi, 0.0)];
    let mut differ = false;
    for k in 0..60 {
        if k == 30 {
            assert_eq!(api.set_real(pair[0], k1, 2.0), OK);
        }
        let [a, b] = step_both(api, pair, k, &inputs, &out);
        if k <= 30 {
            // The voltages shown at k were computed in the step before (output_timing 2).
            assert_eq!(a[..2], b[..2], "k = {k}");
        }
        differ |= k > 30 && a != b;
    }
    assert!(differ, "a new k1 changes the commands");
    for c in pair {
        api.free(c);
    }
}

fn sensor<A: Abi>(api: &A) {
    const ID: &str = "wmr_sensor";
    let [x, y, phi, sigma, delay] = vrs(ID, &["x", "y", "phi", "sigma_xy", "delay"])[..] else {
        unreachable!()
    };
    let out = vrs(ID, &["x_meas", "y_meas", "phi_meas"]);
    let log = A::Log::default();
    let pair = [started(api, &log), started(api, &log)];
    let pose = |k: usize| [(x, k as f64 * 1e-3), (y, 0.5), (phi, k as f64 * 2e-3)];
    let mut held = f64::NAN;
    for k in 0..40 {
        if k == 10 {
            assert_eq!(api.set_real(pair[0], sigma, 1e-3), OK);
        }
        if k == 20 {
            assert_eq!(api.set_real(pair[0], sigma, 0.0), OK);
            assert_eq!(api.set_real(pair[0], delay, 5e-3), OK);
        }
        let [a, b] = step_both(api, pair, k, &pose(k), &out);
        assert_eq!(b[0], k as f64 * 1e-3, "the twin copies the pose");
        if k == 20 {
            held = a[0];
        }
        match k {
            // The noise of a point is drawn when it begins: from the next point on.
            ..=10 => assert_eq!(a, b, "k = {k}"),
            11..=19 => assert_ne!(a[0], b[0], "k = {k}: noisy"),
            // The delay line starts empty at 20: its first sample (drawn with the noise still
            // on) is held until 25; the noise is off from 21 on.
            20 => assert_ne!(a[0], b[0]),
            21..=25 => assert_eq!(a[0], held, "k = {k}"),
            _ => assert_eq!(a[0], (k - 5) as f64 * 1e-3, "k = {k}: 5 ms late"),
        }
    }
    for c in pair {
        api.free(c);
    }
}

/// A value of `name` that the model's rules refuse, set after two steps of `id`: an error whose
/// message contains `rule`, the value kept. FMI 2.0 leaves the instance where it was, FMI 3.0
/// in Terminated (section 2.3.1), from which the FMU state saved before brings it back; either
/// way it then runs on as its twin that saw no refusal.
fn refused<A: Abi>(api: &A, id: &str, name: &str, bad: f64, rule: &str) {
    let v = vrs(id, &[name])[0];
    let out: Vec<Vr> = vrs(id, &[name]);
    let log = A::Log::default();
    let pair = [started(api, &log), started(api, &log)];
    for k in 0..2 {
        step_both(api, pair, k, &[], &out);
    }
    let (_, kept) = api.get_reals(pair[0], &[v]);
    let mut saved = std::ptr::null_mut();
    assert_eq!(api.get_state(pair[0], &mut saved), OK);
    A::take(&log);
    assert_eq!(api.set_real(pair[0], v, bad), ERROR, "{id}.{name} = {bad}");
    let said = A::take(&log).join("\n");
    assert!(said.contains(rule), "{id}.{name} = {bad}: {said}");
    assert_eq!(api.get_reals(pair[0], &[v]), (OK, kept.clone()));
    if A::VERSION == "fmi3" {
        assert_eq!(api.step(pair[0], 2.0 * H, H), ERROR, "Terminated");
        assert_eq!(api.set_state(pair[0], saved), OK);
    }
    for k in 2..5 {
        let [a, b] = step_both(api, pair, k, &[], &out);
        assert_eq!(a, b, "{id} after the refusal, k = {k}");
    }
    assert_eq!(api.free_state(pair[0], &mut saved), OK);
    for c in pair {
        api.free(c);
    }
}

fn refusals<A: Abi>(api: impl Fn(&str) -> A) {
    // Below m d^2 = 2.88: the rule configure checks.
    refused(
        &api("wmr_plant"),
        "wmr_plant",
        "I",
        1.0,
        "must exceed m*d^2",
    );
    refused(
        &api("wmr_plant"),
        "wmr_plant",
        "u_max",
        0.0,
        "outside its range",
    );
    // A fixed gain stays fixed during the run.
    refused(
        &api("wmr_controller"),
        "wmr_controller",
        "l1",
        40.0,
        "fixed parameter",
    );
    // k1 > 0: the Lyapunov argument of (16).
    refused(
        &api("wmr_controller"),
        "wmr_controller",
        "k1",
        -1.0,
        "outside its range",
    );
    refused(
        &api("wmr_sensor"),
        "wmr_sensor",
        "dropout",
        1.5,
        "outside its range",
    );
    refused(
        &api("wmr_sensor"),
        "wmr_sensor",
        "sigma_xy",
        -1e-3,
        "outside its range",
    );
}

#[test]
fn a_refused_value_names_its_rule_and_changes_nothing() {
    refusals(Api::of);
    refusals(Api3::of);
}

#[test]
fn the_payload_acts_from_the_next_step_is_checked_and_is_part_of_the_state() {
    plant(&Api::of("wmr_plant"));
    plant(&Api3::of("wmr_plant"));
}

#[test]
fn the_live_gains_are_tunable_and_the_others_stay_fixed() {
    controller(&Api::of("wmr_controller"));
    controller(&Api3::of("wmr_controller"));
}

#[test]
fn sensor_noise_and_delay_change_during_a_run() {
    sensor(&Api::of("wmr_sensor"));
    sensor(&Api3::of("wmr_sensor"));
}
