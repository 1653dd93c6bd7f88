//! FMI 3.0 Scheduled Execution through the raw C ABI of the built FMI 3.0 archives of the two
//! sampled controllers: the table's rows for it against FMI 3.0 chapter 5, an activation
//! against the Co-Simulation step (bit for bit, both output timings, another interval, across
//! a saved and restored FMU state), every function in every Scheduled Execution state where
//! FMI 3.0 forbids it, the refusals of bad clocks, times and intervals, and random call
//! sequences against the table.
use std::ffi::c_int;

use fmu_core::{FmiState, Function, Interface, states::Version};
use wmr_fmu_tests::abi::{Abi, split_state};
use wmr_fmu_tests::raw3::{Api3, ERROR, Inst, Log3, OK, St3, Vr};
use wmr_fmu_tests::{description, vr};

const SAMPLED: [&str; 2] = ["wmr_controller", "wmr_baseline"];

/// The value reference of the clock `sample` of `id` (after `time`).
fn clock(id: &str) -> Vr {
    description(id).model_variables.variables.len() as Vr + 1
}

fn pose_vrs(id: &str) -> [Vr; 3] {
    let md = description(id);
    [vr(&md, "x"), vr(&md, "y"), vr(&md, "phi")]
}

/// Every Real output of `id`.
fn outputs(id: &str) -> Vec<Vr> {
    wmr_fmu_tests::real_outputs(id)
}

/// A measured pose near the paper's circle at point k.
fn pose(k: usize, h: f64) -> [f64; 3] {
    let t = k as f64 * h;
    [0.1 + 0.5 * t.sin(), 0.2 + 0.5 * (1.0 - t.cos()), 0.9 * t]
}

fn activate(api: &Api3, c: Inst, clock: Vr, t: f64) -> c_int {
    unsafe { (api.activate_model_partition)(c, clock, t) }
}

fn set_interval(api: &Api3, c: Inst, clock: Vr, h: f64) -> c_int {
    unsafe { (api.set_interval_decimal)(c, &clock, 1, &h) }
}

/// An initialised Scheduled Execution instance of `id` with `params` set and the clock's
/// interval `h` (set only if it differs from the description's 1 ms).
fn se_running(api: &Api3, log: &Log3, params: &[(Vr, f64)], h: f64, id: &str) -> Inst {
    let c = api.new_se_instance(c"se", log);
    assert!(!c.is_null(), "{:?}", log.take());
    for &(v, x) in params {
        assert_eq!(api.set(c, &[v], &[x]), OK);
    }
    assert_eq!(api.enter_init(c), OK);
    if h != 1e-3 {
        assert_eq!(set_interval(api, c, clock(id), h), OK, "{:?}", log.take());
    }
    assert_eq!(api.exit_init(c), OK, "{:?}", log.take());
    c
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn the_scheduled_execution_rows_say_what_fmi3_says() {
    let cam = FmiState::ClockActivationMode;
    assert_eq!(
        Function::ActivateModelPartition.allowed_in(Version::Fmi3),
        [cam]
    );
    assert_eq!(
        Function::SetIntervalDecimal.allowed_in(Version::Fmi3),
        [FmiState::InitializationMode]
    );
    assert!(
        Function::ActivateModelPartition
            .allowed_in(Version::Fmi2)
            .is_empty()
    );
    for f in [
        Function::GetReal,
        Function::SetReal,
        Function::Terminate,
        Function::Reset,
        Function::GetFMUstate,
        Function::SetFMUstate,
    ] {
        assert!(f.allowed_in(Version::Fmi3).contains(&cam), "{f:?}");
    }
    assert!(!Function::DoStep.allowed_in(Version::Fmi3).contains(&cam));
    assert_eq!(Interface::ScheduledExecution.initialized(), cam);
    assert!(Interface::ScheduledExecution.has(cam) && !Interface::CoSimulation.has(cam));
    assert!(!Interface::ScheduledExecution.has(FmiState::StepComplete));
    assert_eq!(
        Function::ActivateModelPartition.interface(),
        Some(Interface::ScheduledExecution)
    );
    assert_eq!(cam.code(), 8);
}

/// Set the pose, activate, read every output: the Co-Simulation master's read at the same
/// point, bit for bit, and the state its step leaves (checked by the reads that follow).
#[test]
fn an_activation_is_the_co_simulation_step_bit_for_bit() {
    for id in SAMPLED {
        let api = Api3::of(id);
        let log = Log3::default();
        let timing = description(id)
            .variable("output_timing")
            .map(|(_, v)| v.value_reference);
        let mut cases = vec![(vec![], 1e-3), (vec![], 2e-3)];
        if let Some(t) = timing {
            cases.push((vec![(t, 1.0)], 1e-3));
        }
        for (ints, h) in cases {
            let (pv, outs, clk) = (pose_vrs(id), outputs(id), clock(id));
            let cs = api.new_instance(c"cs", &log);
            for &(v, x) in &ints {
                assert_eq!(unsafe { (api.set_int32)(cs, &v, 1, &(x as i32), 1) }, OK);
            }
            assert_eq!(api.enter_init(cs), OK);
            assert_eq!(api.exit_init(cs), OK);
            let se = api.new_se_instance(c"se", &log);
            for &(v, x) in &ints {
                assert_eq!(unsafe { (api.set_int32)(se, &v, 1, &(x as i32), 1) }, OK);
            }
            assert_eq!(api.enter_init(se), OK);
            assert_eq!(set_interval(&api, se, clk, h), OK);
            assert_eq!(api.exit_init(se), OK);
            let mut saved = None;
            let mut after_save = vec![];
            for k in 0..400 {
                let t = k as f64 * h;
                assert_eq!(api.set(cs, &pv, &pose(k, h)), OK);
                let (s, a) = api.get(cs, &outs);
                assert_eq!(s, OK);
                assert_eq!(api.step(cs, t, h).0, OK);
                assert_eq!(api.set(se, &pv, &pose(k, h)), OK);
                assert_eq!(
                    activate(&api, se, clk, t),
                    OK,
                    "{id} at {t}: {:?}",
                    log.take()
                );
                let (s, b) = api.get(se, &outs);
                assert_eq!(s, OK);
                assert_eq!(bits(&a), bits(&b), "{id} {ints:?} h = {h}: point {k}");
                if k == 200 {
                    saved = api.serialized(se);
                }
                if k > 200 {
                    after_save.push(b);
                }
            }
            // Restored after the activation at point 200, the task goes on the same.
            api.restore(se, &saved.expect("fmi3SerializeFMUState"));
            for (i, k) in (201..400).enumerate() {
                assert_eq!(api.set(se, &pv, &pose(k, h)), OK);
                assert_eq!(activate(&api, se, clk, k as f64 * h), OK);
                assert_eq!(
                    bits(&api.get(se, &outs).1),
                    bits(&after_save[i]),
                    "{id}: {k}"
                );
            }
            unsafe {
                (api.free_instance)(cs);
                (api.free_instance)(se);
            }
        }
    }
}

/// The states of a Scheduled Execution instance a test drives it into.
const SE_STATES: [FmiState; 4] = [
    FmiState::Instantiated,
    FmiState::InitializationMode,
    FmiState::ClockActivationMode,
    FmiState::Terminated,
];

fn se_in(api: &Api3, log: &Log3, id: &str, st: FmiState) -> Inst {
    let c = api.new_se_instance(c"se", log);
    assert!(!c.is_null());
    let at = |s: FmiState| SE_STATES.iter().position(|x| *x == s).unwrap();
    if at(st) >= 1 {
        assert_eq!(api.enter_init(c), OK);
    }
    if at(st) >= 2 {
        assert_eq!(api.exit_init(c), OK);
    }
    if at(st) >= 3 {
        assert_eq!(activate(api, c, clock(id), 0.0), OK);
        assert_eq!(unsafe { (api.terminate)(c) }, OK);
    }
    log.take();
    c
}

type Call = Box<dyn Fn(&Api3, Inst) -> c_int>;

/// One call of each function a scheduler makes, and of the other interfaces' functions, with
/// valid arguments.
fn calls(id: &str) -> Vec<(Function, Call)> {
    let (clk, x) = (clock(id), pose_vrs(id)[0]);
    vec![
        (
            Function::EnterInitializationMode,
            Box::new(|a, c| a.enter_init(c)),
        ),
        (
            Function::ExitInitializationMode,
            Box::new(|a, c| a.exit_init(c)),
        ),
        (
            Function::Terminate,
            Box::new(|a, c| unsafe { (a.terminate)(c) }),
        ),
        (Function::GetReal, Box::new(move |a, c| a.get(c, &[x]).0)),
        (
            Function::SetReal,
            Box::new(move |a, c| a.set(c, &[x], &[0.1])),
        ),
        (
            Function::ActivateModelPartition,
            Box::new(move |a, c| activate(a, c, clk, 0.0)),
        ),
        (
            Function::SetIntervalDecimal,
            Box::new(move |a, c| set_interval(a, c, clk, 2e-3)),
        ),
        (Function::DoStep, Box::new(|a, c| a.step(c, 0.0, 1e-3).0)),
        (
            Function::EnterEventMode,
            Box::new(|a, c| unsafe { (a.enter_event_mode)(c) }),
        ),
        (
            Function::SetTime,
            Box::new(|a, c| unsafe { (a.set_time)(c, 0.0) }),
        ),
        (
            Function::EnterContinuousTimeMode,
            Box::new(|a, c| unsafe { (a.enter_continuous_time_mode)(c) }),
        ),
    ]
}

#[test]
fn forbidden_calls_are_refused_in_every_scheduled_execution_state() {
    for id in SAMPLED {
        let api = Api3::of(id);
        let log = Log3::default();
        let mut checked = 0;
        for st in SE_STATES {
            let c = se_in(&api, &log, id, st);
            let before = api.serialized(c).expect("fmi3GetFMUState in every state");
            for (f, call) in calls(id) {
                let foreign = f
                    .interface()
                    .is_some_and(|i| i != Interface::ScheduledExecution);
                if !foreign && f.allowed_in(Version::Fmi3).contains(&st) {
                    continue;
                }
                assert_eq!(call(&api, c), ERROR, "{id}: {f:?} in {st:?}");
                checked += 1;
                let lines = log.take();
                let name = f.name_in(Version::Fmi3);
                let want = match f.interface() {
                    Some(i) if foreign => format!(
                        "{name}: illegal call: a {} function, and this instance was instantiated for Scheduled Execution",
                        i.name()
                    ),
                    _ => format!(
                        "{name}: illegal call sequence: not allowed in state {}",
                        st.name_in(Version::Fmi3)
                    ),
                };
                assert!(
                    lines.iter().any(|l| l.contains(&want)),
                    "{id}: {f:?} in {st:?}: {lines:?}"
                );
                let after = api.serialized(c).unwrap();
                let (code, rest) = split_state(&after);
                assert_eq!(
                    code,
                    FmiState::Terminated.code() as u32,
                    "{id}: {f:?} in {st:?}"
                );
                assert_eq!(
                    rest,
                    split_state(&before).1,
                    "{id}: {f:?} in {st:?} changed a value"
                );
                api.restore(c, &before);
            }
            unsafe { (api.free_instance)(c) };
        }
        assert!(
            checked >= 25,
            "{id}: only {checked} forbidden calls checked"
        );
        println!("{id}: {checked} forbidden calls refused");
    }
}

/// After a refused call: Error, a log line with `want`, the instance in Terminated with nothing
/// else changed; then `before` is restored.
fn refused(api: &Api3, log: &Log3, c: Inst, status: c_int, before: &[u8], want: &str) {
    let lines = log.take();
    assert_eq!(status, ERROR, "{want}: {lines:?}");
    assert!(lines.iter().any(|l| l.contains(want)), "{want}: {lines:?}");
    let after = api.serialized(c).unwrap();
    assert_eq!(
        split_state(&after).0,
        FmiState::Terminated.code() as u32,
        "{want}"
    );
    assert_eq!(
        split_state(&after).1,
        split_state(before).1,
        "{want}: a value changed"
    );
    api.restore(c, before);
}

#[test]
fn bad_clocks_times_intervals_and_sequences_are_refused_naming_the_reason() {
    let id = "wmr_controller";
    let api = Api3::of(id);
    let log = Log3::default();
    let clk = clock(id);
    let pv = pose_vrs(id);
    let c = se_running(&api, &log, &[], 1e-3, id);
    assert_eq!(activate(&api, c, clk, 0.0), OK);
    let before = api.serialized(c).unwrap();
    let s = activate(&api, c, clk + 7, 1e-3);
    refused(
        &api,
        &log,
        c,
        s,
        &before,
        &format!(
            "value reference {} is not a clock of this FMU (its one clock, `sample`, has value reference {clk})",
            clk + 7
        ),
    );
    let s = activate(&api, c, clk, 2e-3);
    refused(
        &api,
        &log,
        c,
        s,
        &before,
        "activationTime = 0.002 is not the next tick of clock `sample` at 0.001: clock `sample` ticks every 0.001 s",
    );
    let s = activate(&api, c, clk, 0.0);
    refused(
        &api,
        &log,
        c,
        s,
        &before,
        "activation times must increase strictly (the last was 0)",
    );
    let s = activate(&api, c, clk, f64::NAN);
    refused(
        &api,
        &log,
        c,
        s,
        &before,
        "activationTime = NaN must be finite",
    );
    assert_eq!(api.set(c, &pv, &pose(1, 1e-3)), OK);
    let after_set = api.serialized(c).unwrap();
    let s = api.get(c, &pv).0;
    refused(
        &api,
        &log,
        c,
        s,
        &after_set,
        "fmi3GetFloat64: illegal call sequence: a get after a set without fmi3ActivateModelPartition in between",
    );
    // Saved after a set, restored: the activation computes the outputs for the pose set.
    assert_eq!(activate(&api, c, clk, 1e-3), OK);
    assert_eq!(api.get(c, &pv), (OK, pose(1, 1e-3).to_vec()));
    let s = set_interval(&api, c, clk, 2e-3);
    let now = api.serialized(c).unwrap();
    refused(
        &api,
        &log,
        c,
        s,
        &now,
        "fmi3SetIntervalDecimal: illegal call sequence: not allowed in state ClockActivationMode",
    );
    let s = unsafe { (api.set_clock)(c, &clk, 1, &true) };
    refused(
        &api,
        &log,
        c,
        s,
        &now,
        "fmi3SetClock: `sample` is Scheduled Execution's",
    );
    let (mut i, mut q) = (0.0, 0);
    let s = unsafe { (api.get_interval_decimal)(c, &clk, 1, &mut i, &mut q) };
    refused(
        &api,
        &log,
        c,
        s,
        &now,
        "fixed periodic clock with intervalDecimal",
    );
    unsafe { (api.free_instance)(c) };

    // Intervals: positive and finite, set in Initialization Mode only; one too long for the
    // controller's Euler updates is refused by the activation, which changes nothing.
    let c = api.new_se_instance(c"se", &log);
    assert_eq!(api.enter_init(c), OK);
    let init = api.serialized(c).unwrap();
    for bad in [0.0, -1e-3, f64::INFINITY] {
        let s = set_interval(&api, c, clk, bad);
        refused(
            &api,
            &log,
            c,
            s,
            &init,
            "of clock `sample` must be a positive finite number of seconds",
        );
    }
    assert_eq!(set_interval(&api, c, clk, 0.5), OK);
    assert_eq!(api.exit_init(c), OK);
    let running = api.serialized(c).unwrap();
    let s = activate(&api, c, clk, 0.0);
    refused(
        &api,
        &log,
        c,
        s,
        &running,
        "the partition of clock `sample` at t = 0 over its interval 0.5 s was not computed",
    );
    unsafe { (api.free_instance)(c) };

    // A Co-Simulation instance has no partition to activate; the plant has no Scheduled
    // Execution at all.
    let cs = api.instance_in(&log, St3::StepMode);
    let before = api.serialized(cs).unwrap();
    let s = activate(&api, cs, clk, 0.0);
    refused(
        &api,
        &log,
        cs,
        s,
        &before,
        "fmi3ActivateModelPartition: illegal call: a Scheduled Execution function, and this instance was instantiated for Co-Simulation",
    );
    unsafe { (api.free_instance)(cs) };
    let plant = Api3::of("wmr_plant");
    assert!(plant.new_se_instance(c"se", &log).is_null());
    let lines = log.take();
    assert!(
        lines.iter().any(|l| l.contains("fmi3InstantiateScheduledExecution: wmr_plant provides Model Exchange and Co-Simulation only")),
        "{lines:?}"
    );
}

/// A small deterministic generator (xorshift64*), so a failing sequence is reproducible from its
/// seed.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 33) as usize % n
    }
}

/// Random sequences of the scheduler's calls: each returns what the table (and the clock's
/// next tick, and the get-after-set rule) predicts, and the instance is in the predicted state
/// after it.
#[test]
fn random_call_sequences_follow_the_table() {
    let id = "wmr_controller";
    let api = Api3::of(id);
    let log = Log3::default();
    let (clk, x) = (clock(id), pose_vrs(id)[0]);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut calls = 0;
    for seq in 0..60 {
        let c = api.new_se_instance(c"se", &log);
        let mut st = FmiState::Instantiated;
        let (mut next, mut set_since) = (0.0f64, false);
        for _ in 0..40 {
            let pick = rng.below(8);
            let (f, status) = match pick {
                0 => (Function::EnterInitializationMode, api.enter_init(c)),
                1 => (Function::ExitInitializationMode, api.exit_init(c)),
                2 => (
                    Function::SetReal,
                    api.set(c, &[x], &[0.1 + 0.01 * rng.below(5) as f64]),
                ),
                3 => (Function::GetReal, api.get(c, &[x]).0),
                4 | 5 => (
                    Function::ActivateModelPartition,
                    activate(&api, c, clk, next),
                ),
                6 => (Function::Terminate, unsafe { (api.terminate)(c) }),
                _ => (Function::Reset, unsafe { (api.reset)(c) }),
            };
            calls += 1;
            let mut ok = f.allowed_in(Version::Fmi3).contains(&st);
            if f == Function::GetReal && st == FmiState::ClockActivationMode && set_since {
                ok = false;
            }
            let want = if ok { OK } else { ERROR };
            assert_eq!(
                status,
                want,
                "sequence {seq}: {f:?} in {st:?}: {:?}",
                log.take()
            );
            if ok {
                match f {
                    Function::EnterInitializationMode => st = FmiState::InitializationMode,
                    Function::ExitInitializationMode => {
                        (st, next, set_since) = (FmiState::ClockActivationMode, 0.0, false)
                    }
                    Function::SetReal => set_since = st == FmiState::ClockActivationMode,
                    Function::ActivateModelPartition => (next, set_since) = (next + 1e-3, false),
                    Function::Terminate => st = FmiState::Terminated,
                    Function::Reset => (st, set_since) = (FmiState::Instantiated, false),
                    _ => {}
                }
            } else {
                st = FmiState::Terminated;
            }
            let (code, _) = split_state(&api.serialized(c).unwrap());
            assert_eq!(code, st.code() as u32, "sequence {seq}: after {f:?}");
            log.take();
        }
        unsafe { (api.free_instance)(c) };
    }
    assert!(calls >= 2000);
}
