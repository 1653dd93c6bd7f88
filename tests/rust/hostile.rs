//! Hostile importers through the raw C ABI of both built FMUs: random call sequences
//! (proptest), odd instantiation arguments, diverging parameters, concurrency, and memory over
//! 10,000 instance lifetimes. Every call in every state the standard forbids is in
//! `state_machine.rs`.
use std::collections::BTreeSet;
use std::ffi::{CStr, c_char, c_int};

use proptest::prelude::*;
use wmr_fmu_tests::raw::{
    Api, Comp, DISCARD, ERROR, FATAL, Log, OK, State, Vr, WARNING, closed_loop,
};
use wmr_fmu_tests::raw::{St, instance_in};
use wmr_fmu_tests::{IDS, description, vr};

/// The calls a hostile importer makes, with hostile arguments.
#[derive(Debug, Clone)]
enum Op {
    Setup(f64, Option<f64>),
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    SetReal(u32, f64),
    GetReal(u32),
    SetInteger(u32, i32),
    GetInteger(u32),
    GetBoolean(u32),
    /// doStep at the FMU's time (or that time + offset) with step h.
    DoStep(Option<f64>, f64),
    GetState,
    SetState(usize),
    FreeState(usize),
    Serialize(usize),
    /// Deserialize a serialised buffer, truncated to a length or with a byte flipped.
    Deserialize(usize, Option<usize>, Option<(usize, u8)>),
    DeserializeGarbage(Vec<u8>),
    RealStatus(c_int),
    BooleanStatus(c_int),
    DebugLogging(bool),
}

fn hostile_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(-f64::MAX),
        Just(1e300),
        Just(5e-324),
        Just(-0.0),
        Just(0.0),
        -10.0..10.0,
        any::<f64>(),
    ]
}

fn hostile_h() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-1e-3),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(1e300),
        Just(5e-324),
        Just(1e-3),
        Just(1e-3),
        1e-6..0.03
    ]
}

fn op(n_real: u32, n_int: u32) -> impl Strategy<Value = Op> {
    let vr_r = 0..n_real + 3;
    let vr_i = 0..n_int + 2;
    prop_oneof![
        (hostile_f64(), proptest::option::of(hostile_f64())).prop_map(|(a, b)| Op::Setup(a, b)),
        Just(Op::EnterInit),
        Just(Op::ExitInit),
        Just(Op::Terminate),
        Just(Op::Reset),
        (vr_r.clone(), hostile_f64()).prop_map(|(v, x)| Op::SetReal(v, x)),
        vr_r.clone().prop_map(Op::GetReal),
        (
            vr_i.clone(),
            prop_oneof![
                Just(0),
                Just(1),
                Just(2),
                Just(3),
                Just(i32::MIN),
                any::<i32>()
            ]
        )
            .prop_map(|(v, x)| Op::SetInteger(v, x)),
        vr_i.prop_map(Op::GetInteger),
        (0..3u32).prop_map(Op::GetBoolean),
        (proptest::option::of(hostile_f64()), hostile_h()).prop_map(|(o, h)| Op::DoStep(o, h)),
        // Legal steps too, so sequences get far into a run.
        Just(Op::DoStep(None, 1e-3)),
        Just(Op::GetState),
        (0..4usize).prop_map(Op::SetState),
        (0..4usize).prop_map(Op::FreeState),
        (0..4usize).prop_map(Op::Serialize),
        (
            0..4usize,
            proptest::option::of(0..20_000usize),
            proptest::option::of((0..20_000usize, 1..255u8))
        )
            .prop_map(|(i, t, f)| Op::Deserialize(i, t, f)),
        proptest::collection::vec(any::<u8>(), 0..64).prop_map(Op::DeserializeGarbage),
        (-1..5).prop_map(Op::RealStatus),
        (-1..5).prop_map(Op::BooleanStatus),
        any::<bool>().prop_map(Op::DebugLogging),
    ]
}

fn n_vars(id: &str) -> (u32, u32) {
    let md = description(id);
    let reals = md
        .model_variables
        .variables
        .iter()
        .filter(|v| matches!(v.kind, model_description::VariableKind::Real(_)))
        .count();
    (
        reals as u32,
        (md.model_variables.variables.len() - reals) as u32,
    )
}

/// All Real values of the instance, if readable now.
fn all_reals(api: &Api, c: Comp, n: u32) -> Option<Vec<f64>> {
    let vrs: Vec<Vr> = (0..n).collect();
    match api.get(c, &vrs) {
        (OK, v) => Some(v),
        _ => None,
    }
}

fn run_sequence(api: &Api, id: &str, ops: &[Op]) -> Result<(), TestCaseError> {
    let (n_real, _) = n_vars(id);
    let log = Log::default();
    let cb = log.callbacks();
    let c = api.new_instance(c"prop", &cb, false);
    prop_assert!(!c.is_null());
    let mut states: Vec<State> = Vec::new();
    let mut blobs: Vec<Vec<u8>> = Vec::new();
    for op in ops {
        // Reading the values first: a read refreshes the cached outputs that a snapshot holds.
        let reals_before = all_reals(api, c, n_real);
        let before = api.serialized(c);
        let mut may_discard = false;
        let mut may_warn = false;
        let status = unsafe {
            match op {
                Op::Setup(start, stop) => (api.setup_experiment)(
                    c,
                    0,
                    0.0,
                    *start,
                    stop.is_some() as c_int,
                    stop.unwrap_or(0.0),
                ),
                Op::EnterInit => (api.enter_initialization_mode)(c),
                Op::ExitInit => (api.exit_initialization_mode)(c),
                Op::Terminate => (api.terminate)(c),
                Op::Reset => (api.reset)(c),
                Op::SetReal(v, x) => api.set(c, &[*v], &[*x]),
                Op::GetReal(v) => {
                    let (s, out) = api.get(c, &[*v]);
                    if s == OK {
                        prop_assert!(
                            out[0].is_finite(),
                            "fmi2GetReal returned {} with fmi2OK",
                            out[0]
                        );
                    }
                    s
                }
                Op::SetInteger(v, x) => api.set_int(c, &[*v], &[*x]),
                Op::GetInteger(v) => {
                    let mut x = 0;
                    (api.get_integer)(c, v, 1, &mut x)
                }
                Op::GetBoolean(v) => {
                    let mut x = 0;
                    (api.get_boolean)(c, v, 1, &mut x)
                }
                Op::DoStep(offset, h) => {
                    may_discard = true;
                    may_warn = true;
                    let mut t = 0.0;
                    (api.get_real_status)(c, 2, &mut t);
                    api.step(c, t + offset.unwrap_or(0.0), *h)
                }
                Op::GetState => {
                    let mut s: State = std::ptr::null_mut();
                    let st = (api.get_fmu_state)(c, &mut s);
                    if st == OK {
                        states.push(s);
                    }
                    st
                }
                Op::SetState(i) => match states.get(*i) {
                    Some(s) => (api.set_fmu_state)(c, *s),
                    None => (api.set_fmu_state)(c, std::ptr::null_mut()),
                },
                Op::FreeState(i) => {
                    if *i < states.len() {
                        let mut s = states.remove(*i);
                        (api.free_fmu_state)(c, &mut s)
                    } else {
                        let mut s: State = std::ptr::null_mut();
                        (api.free_fmu_state)(c, &mut s)
                    }
                }
                Op::Serialize(i) => match states.get(*i) {
                    Some(s) => {
                        let mut n = 0usize;
                        let st = (api.serialized_fmu_state_size)(c, *s, &mut n);
                        if st == OK {
                            let mut buf = vec![0u8; n];
                            // A too-small buffer first: refused.
                            prop_assert_eq!(
                                (api.serialize_fmu_state)(
                                    c,
                                    *s,
                                    buf.as_mut_ptr() as *mut c_char,
                                    n.saturating_sub(1)
                                ),
                                ERROR
                            );
                            let st = (api.serialize_fmu_state)(
                                c,
                                *s,
                                buf.as_mut_ptr() as *mut c_char,
                                n,
                            );
                            if st == OK {
                                blobs.push(buf);
                            }
                            st
                        } else {
                            st
                        }
                    }
                    None => OK,
                },
                Op::Deserialize(i, trunc, flip) => match blobs.get(*i) {
                    Some(b) => {
                        let mut b = b.clone();
                        let altered = trunc.is_some_and(|t| t < b.len())
                            || flip.is_some_and(|(at, _)| at < b.len());
                        if let Some(t) = trunc {
                            b.truncate(*t);
                        }
                        if let Some((at, x)) = flip
                            && let Some(byte) = b.get_mut(*at)
                        {
                            *byte ^= x;
                        }
                        let mut s: State = std::ptr::null_mut();
                        let st = (api.deserialize_fmu_state)(
                            c,
                            b.as_ptr() as *const c_char,
                            b.len(),
                            &mut s,
                        );
                        if altered {
                            prop_assert_eq!(st, ERROR, "an altered buffer was accepted");
                        }
                        if st == OK {
                            states.push(s);
                        }
                        st
                    }
                    None => OK,
                },
                Op::DeserializeGarbage(g) => {
                    let mut s: State = std::ptr::null_mut();
                    let st = (api.deserialize_fmu_state)(
                        c,
                        g.as_ptr() as *const c_char,
                        g.len(),
                        &mut s,
                    );
                    prop_assert_eq!(st, ERROR, "garbage accepted as an FMU state");
                    st
                }
                Op::RealStatus(k) => {
                    may_discard = true;
                    let mut x = 0.0;
                    let st = (api.get_real_status)(c, *k, &mut x);
                    if st == OK {
                        prop_assert!(x.is_finite());
                    }
                    st
                }
                Op::BooleanStatus(k) => {
                    may_discard = true;
                    let mut x = 0;
                    (api.get_boolean_status)(c, *k, &mut x)
                }
                Op::DebugLogging(on) => {
                    (api.set_debug_logging)(c, *on as c_int, 0, std::ptr::null())
                }
            }
        };
        let mut allowed: BTreeSet<c_int> = [OK, ERROR].into();
        if may_discard {
            allowed.insert(DISCARD);
        }
        if may_warn {
            allowed.insert(WARNING);
        }
        prop_assert!(
            status != FATAL,
            "{op:?} returned fmi2Fatal: {:?}",
            log.take()
        );
        prop_assert!(allowed.contains(&status), "{op:?} returned {status}");
        if status == ERROR {
            // A rejected call changes nothing.
            prop_assert_eq!(
                api.serialized(c),
                before,
                "{:?} returned fmi2Error but changed the instance",
                op
            );
        }
        if status == DISCARD {
            prop_assert_eq!(
                all_reals(api, c, n_real),
                reals_before,
                "{:?} returned fmi2Discard but changed a value",
                op
            );
        }
    }
    unsafe {
        for mut s in states {
            prop_assert_eq!((api.free_fmu_state)(c, &mut s), OK);
        }
        (api.free_instance)(c);
    }
    Ok(())
}

/// Random call sequences: no panic escapes, no crash, only statuses the standard allows for the
/// call, finite values whenever fmi2OK, and every rejected call leaves the instance as it was.
#[test]
fn random_call_sequences_never_break_an_instance() {
    let cases: u32 = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(128);
    for id in IDS {
        let api = Api::of(id);
        let (n_real, n_int) = n_vars(id);
        // Sequences biased towards a running instance: a legal prefix, then anything.
        let prefix = [Op::Setup(0.0, None), Op::EnterInit, Op::ExitInit];
        let strategy = (
            any::<bool>(),
            proptest::collection::vec(op(n_real, n_int), 1..40),
        )
            .prop_map(move |(legal_start, ops)| {
                if legal_start {
                    prefix.iter().cloned().chain(ops).collect()
                } else {
                    ops
                }
            });
        let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
            cases,
            failure_persistence: None,
            ..ProptestConfig::default()
        });
        runner
            .run(&strategy, |ops| run_sequence(&api, id, &ops))
            .unwrap_or_else(|e| panic!("{id}: {e}"));
    }
}

/// Null or odd resource locations all give a working instance, with a log line saying what the
/// FMU made of them.
#[test]
fn odd_resource_locations_give_working_instances() {
    for id in IDS {
        let api = Api::of(id);
        let log = Log::default();
        let cb = log.callbacks();
        let locations: [Option<&CStr>; 7] = [
            None,
            Some(c""),
            Some(c"file:///"),
            Some(c"file:/"),
            Some(c"file:///tmp/with%20space/resources"),
            Some(c"file:///nonexistent/dir/"),
            Some(c"http://example.invalid/"),
        ];
        for loc in locations {
            let c = unsafe {
                (api.instantiate)(
                    c"odd".as_ptr(),
                    1,
                    api.guid.as_ptr(),
                    loc.map_or(std::ptr::null(), |l| l.as_ptr()),
                    &cb,
                    0,
                    1,
                )
            };
            assert!(!c.is_null(), "{id}: {loc:?}");
            assert!(
                log.take().iter().any(|l| l.contains("resource location")),
                "{id}: {loc:?}"
            );
            api.enter_init(c);
            assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
            assert_eq!(api.step(c, 0.0, 1e-3), OK);
            unsafe { (api.free_instance)(c) };
        }
    }
}

/// Valid but destabilising parameters: the step that would diverge is refused (fmi2Discard, or
/// fmi2Error from an output that cannot be computed) before any output turns non-finite, and the
/// instance still snapshots and resets.
#[test]
fn divergence_is_caught_before_any_output_turns_non_finite() {
    let (plant, ctrl) = (Api::of("wmr_plant"), Api::of("wmr_controller"));
    let (pmd, cmd) = (description("wmr_plant"), description("wmr_controller"));
    let log = Log::default();
    let cb = log.callbacks();
    let p = plant.new_instance(c"plant", &cb, false);
    let c = ctrl.new_instance(c"controller", &cb, false);
    let gains: Vec<Vr> = ["k11", "k12", "k21", "k22"]
        .iter()
        .map(|n| vr(&cmd, n))
        .collect();
    assert_eq!(ctrl.set(c, &gains, &[1e6; 4]), OK);
    let pose_p: Vec<Vr> = ["x", "y", "phi"].iter().map(|n| vr(&pmd, n)).collect();
    let pose_c: Vec<Vr> = ["x", "y", "phi"].iter().map(|n| vr(&cmd, n)).collect();
    let (u_p, u_c) = (
        [vr(&pmd, "u1"), vr(&pmd, "u2")],
        [vr(&cmd, "u1"), vr(&cmd, "u2")],
    );
    let all_c: Vec<Vr> = (0..n_vars("wmr_controller").0).collect();
    let all_p: Vec<Vr> = (0..n_vars("wmr_plant").0).collect();
    plant.enter_init(p);
    ctrl.enter_init(c);
    let mut refused = None;
    'run: for k in 0..=20_000 {
        // Exchange, checking every value handed out with fmi2OK.
        let (s, pose) = plant.get(p, &pose_p);
        assert_eq!(s, OK);
        assert_eq!(ctrl.set(c, &pose_c, &pose), OK);
        let (s, u) = ctrl.get(c, &u_c);
        if s != OK {
            refused = Some((k, "controller output", s));
            break;
        }
        assert_eq!(plant.set(p, &u_p, &u), OK);
        for (api, inst, all) in [(&plant, p, &all_p), (&ctrl, c, &all_c)] {
            let (s, v) = api.get(inst, all);
            if s == OK {
                assert!(
                    v.iter().all(|x| x.is_finite()),
                    "step {k}: non-finite value handed out with fmi2OK"
                );
            }
        }
        if k == 0 {
            unsafe {
                assert_eq!((plant.exit_initialization_mode)(p), OK);
                assert_eq!((ctrl.exit_initialization_mode)(c), OK);
            }
        }
        let t = k as f64 * 1e-3;
        for (name, api, inst) in [("controller", &ctrl, c), ("plant", &plant, p)] {
            let s = api.step(inst, t, 1e-3);
            if s != OK {
                refused = Some((k, name, s));
                break 'run;
            }
        }
    }
    let (k, who, status) = refused
        .expect("gains of 1e6 at 1 ms did not destabilise the loop: the test proves nothing");
    assert!(
        status == DISCARD || status == ERROR,
        "{who} at step {k}: {status}"
    );
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("diverged") || l.contains("not handed on")),
        "no log line for the refusal"
    );
    for (api, inst) in [(&plant, p), (&ctrl, c)] {
        assert!(
            api.serialized(inst).is_some(),
            "fmi2GetFMUstate after divergence"
        );
        assert_eq!(unsafe { (api.reset)(inst) }, OK);
        api.enter_init(inst);
        unsafe { (api.free_instance)(inst) };
    }
    // A huge voltage on the plant alone: the step is rolled back with fmi2Discard and
    // fmi2Terminated is raised.
    let p = plant.new_instance(c"plant", &cb, false);
    plant.enter_init(p);
    unsafe { assert_eq!((plant.exit_initialization_mode)(p), OK) };
    let before = plant.get(p, &all_p).1;
    assert_eq!(plant.set(p, &u_p, &[1e300, -1e300]), OK);
    assert_eq!(plant.step(p, 0.0, 1e-3), DISCARD);
    let mut terminated = 0;
    let mut last = -1.0;
    unsafe {
        assert_eq!((plant.get_boolean_status)(p, 3, &mut terminated), OK);
        assert_eq!((plant.get_real_status)(p, 2, &mut last), OK);
    }
    assert_eq!((terminated, last), (1, 0.0));
    let mut after = plant.get(p, &all_p).1;
    after[u_p[0] as usize] = before[u_p[0] as usize];
    after[u_p[1] as usize] = before[u_p[1] as usize];
    assert_eq!(after, before, "the discarded step changed the plant");
    unsafe { (plant.free_instance)(p) };
}

/// 8 closed loops (8 plant and 8 controller instances) in 8 threads at once, each bit-identical
/// to a solo run: no process-global mutable state.
#[test]
fn eight_threads_give_bit_identical_results() {
    let (plant, ctrl) = (Api::of("wmr_plant"), Api::of("wmr_controller"));
    let log = Log::default();
    let solo = closed_loop(&plant, &ctrl, 2.0, &log);
    let results: Vec<Vec<f64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|_| s.spawn(|| closed_loop(&plant, &ctrl, 2.0, &Log::default())))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, r) in results.iter().enumerate() {
        assert_eq!(r, &solo, "thread {i}");
    }
}

fn resident_kib() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4
}

/// Instantiate, initialise, step and free 10,000 times: resident memory does not grow.
#[test]
fn ten_thousand_instance_lifetimes_do_not_grow_memory() {
    for id in IDS {
        let api = Api::of(id);
        let log = Log::default();
        let lifetime = || {
            let c = instance_in(&api, &log, St::StepComplete);
            assert_eq!(api.step(c, 0.0, 1e-3), OK);
            let mut s: State = std::ptr::null_mut();
            unsafe {
                assert_eq!((api.get_fmu_state)(c, &mut s), OK);
                assert_eq!((api.free_fmu_state)(c, &mut s), OK);
                (api.free_instance)(c);
            }
        };
        for _ in 0..1_000 {
            lifetime();
        }
        let warm = resident_kib();
        for _ in 0..10_000 {
            lifetime();
        }
        let grown = resident_kib() as i64 - warm as i64;
        println!(
            "{id}: resident {warm} KiB after 1,000 lifetimes, {grown:+} KiB after 10,000 more"
        );
        assert!(
            grown < 1024,
            "{id}: resident memory grew by {grown} KiB over 10,000 lifetimes"
        );
    }
}
