//! Hostile importers through the raw C ABI of every built FMU: random call sequences
//! (proptest, over the FMI 2.0 and the FMI 3.0 functions alike), odd instantiation arguments, diverging parameters, concurrency, and memory over
//! 10,000 instance lifetimes. Every call in every state the standard forbids is in
//! `state_machine.rs`.
use std::ffi::{CStr, c_char, c_int};

use proptest::prelude::*;
use wmr_fmu_tests::abi::{Abi, split_state};
use wmr_fmu_tests::raw::{
    Api, Comp, DISCARD, ERROR, FATAL, Log, OK, State, Vr, WARNING, closed_loop,
};
use wmr_fmu_tests::raw::{St, instance_in};
use wmr_fmu_tests::raw3::Api3;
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

/// `n` variables, the Integers at `ints` (value references are positions in the declaration,
/// so the Integers are drawn from their own range half of the time).
fn op(n: u32, ints: std::ops::Range<u32>) -> impl Strategy<Value = Op> {
    let vr_r = 0..n + 3;
    let vr_i = if ints.is_empty() {
        (0..n + 3).boxed()
    } else {
        prop_oneof![0..n + 3, ints].boxed()
    };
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
        (0..n + 3).prop_map(Op::GetBoolean),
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

/// What the test knows of a variable from the model description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
    Boolean,
    /// Not called by the sequences: a getter or setter of another type refuses it.
    String,
}

#[derive(Debug, Clone)]
struct Var {
    kind: Kind,
    causality: String,
    fixed: bool,
    min: f64,
    max: f64,
}

impl Var {
    /// Outputs and locals (the derivatives): written by the FMU, never set, and without a
    /// start value.
    fn calculated(&self) -> bool {
        matches!(self.causality.as_str(), "output" | "local")
    }
}

/// The description's variables by value reference.
fn variables(id: &str) -> Vec<Var> {
    use model_description::VariableKind as K;
    let md = description(id);
    let mut out: Vec<(u32, Var)> = md
        .model_variables
        .variables
        .iter()
        .map(|v| {
            let (kind, min, max) = match &v.kind {
                K::Real(r) => (Kind::Real, r.min, r.max),
                K::Integer(i) => (Kind::Integer, i.min.map(f64::from), i.max.map(f64::from)),
                K::Boolean(_) => (Kind::Boolean, None, None),
                K::String(_) => (Kind::String, None, None),
            };
            let var = Var {
                kind,
                causality: v.causality.clone(),
                fixed: v.variability == "fixed",
                min: min.unwrap_or(f64::NEG_INFINITY),
                max: max.unwrap_or(f64::INFINITY),
            };
            (v.value_reference, var)
        })
        .collect();
    out.sort_by_key(|(vr, _)| *vr);
    assert!(out.iter().enumerate().all(|(i, (vr, _))| *vr as usize == i));
    out.into_iter().map(|(_, v)| v).collect()
}

fn real_vrs(vars: &[Var]) -> Vec<Vr> {
    (0..vars.len() as Vr)
        .filter(|&i| vars[i as usize].kind == Kind::Real)
        .collect()
}

/// All Real values of the instance, if readable now.
fn all_reals<A: Abi>(api: &A, c: Comp, vrs: &[Vr]) -> Option<Vec<f64>> {
    match api.get_reals(c, vrs) {
        (OK, v) => Some(v),
        _ => None,
    }
}

/// What the standard and docs/tools.md say a call must return, from what the test did so far:
/// the instance's state, the experiment, and whether a value was set that may make the model
/// refuse to initialise or its outputs non-finite (`touched`).
#[derive(Debug, Clone, Copy)]
struct Oracle {
    st: St,
    start: f64,
    stop: Option<f64>,
    touched: bool,
    /// Initialisation ended since the last reset: the outputs have values.
    ran: bool,
}

const GETTABLE: [St; 3] = [St::InitializationMode, St::StepComplete, St::Terminated];
const SETTABLE: [St; 3] = [St::Instantiated, St::InitializationMode, St::StepComplete];
const STATUS: [St; 2] = [St::StepComplete, St::Terminated];

impl Oracle {
    fn new() -> Self {
        Oracle {
            st: St::Instantiated,
            start: 0.0,
            stop: None,
            touched: false,
            ran: false,
        }
    }

    /// The status a set of value `x` on `vr` must return (the same states in both versions; a
    /// fixed parameter only before initialisation).
    fn set(&self, vars: &[Var], vr: u32, x: f64, kind: Kind) -> c_int {
        let ok = SETTABLE.contains(&self.st)
            && vars.get(vr as usize).is_some_and(|v| {
                v.kind == kind
                    && !v.calculated()
                    && !(v.fixed && matches!(self.st, St::StepComplete | St::Terminated))
                    && x.is_finite()
                    && x >= v.min
                    && x <= v.max
            });
        if ok { OK } else { ERROR }
    }

    /// The statuses a get of `vr` may return (`v3`: FMI 3.0, which also reads start values in
    /// Instantiated, and whose Terminated may be reached before the outputs had values).
    fn get(&self, vars: &[Var], vr: u32, kind: Kind, v3: bool) -> Vec<c_int> {
        match vars.get(vr as usize) {
            Some(v) if v3 && self.st == St::Instantiated && v.kind == kind => {
                vec![if v.calculated() { ERROR } else { OK }]
            }
            Some(v) if GETTABLE.contains(&self.st) && v.kind == kind => {
                let unsure = self.touched
                    || self.st == St::InitializationMode
                    || (self.st == St::Terminated && !self.ran);
                if v.calculated() && unsure {
                    vec![OK, ERROR]
                } else {
                    vec![OK]
                }
            }
            _ => vec![ERROR],
        }
    }
}

fn run_sequence<A: Abi>(
    api: &A,
    id: &str,
    logging_on: bool,
    ops: &[Op],
) -> Result<(), TestCaseError> {
    let vars = variables(id);
    let reals = real_vrs(&vars);
    // The Reals with a start value, which FMI 3.0 reads in Instantiated too.
    let started: Vec<Vr> = reals
        .iter()
        .copied()
        .filter(|&v| !vars[v as usize].calculated())
        .collect();
    let v3 = A::VERSION == "fmi3";
    let log = A::Log::default();
    let c = api.create(&log, logging_on);
    // Whether an error may reach the logger: the instantiation's loggingOn, then each
    // SetDebugLogging (which switches every category). Neither reset nor a restored FMU state
    // changes the logging settings.
    let mut errors_logged = A::logs_errors_when_created(logging_on);
    prop_assert!(!c.is_null());
    let mut states: Vec<(State, Oracle)> = Vec::new();
    let mut blobs: Vec<(Vec<u8>, Oracle)> = Vec::new();
    let mut o = Oracle::new();
    // FMI 3.0 has no fmi2SetupExperiment: a Setup is remembered and given to the next
    // fmi3EnterInitializationMode.
    let mut experiment = (0.0, None);
    for op in ops {
        // Reading the values first: a read refreshes the cached outputs that a snapshot holds.
        let readable = if v3 && o.st == St::Instantiated {
            &started
        } else {
            &reals
        };
        let reals_before = all_reals(api, c, readable);
        if o.st == St::Instantiated {
            prop_assert_eq!(
                reals_before.is_some(),
                v3,
                "start values read before initialisation (FMI 3.0 only)"
            );
        } else if !o.touched && o.st != St::InitializationMode && (o.ran || !v3) {
            prop_assert!(
                reals_before.is_some(),
                "{op:?}: the values of a clean instance are unreadable"
            );
        }
        if v3 && reals_before.is_none() {
            // A refused read is an fmi3Error like any other.
            o.st = St::Terminated;
        }
        let _ = A::take(&log);
        let before = api.serialized(c);
        // The statuses this call may return, and the oracle after it (for each status).
        let mut expect: Vec<c_int> = vec![ERROR];
        let mut next = o;
        let valid = |start: f64, stop: Option<f64>| {
            start.is_finite() && stop.is_none_or(|s| s.is_finite() && s >= start)
        };
        let status = match op {
            Op::Setup(start, stop) => match api.setup(c, *start, *stop) {
                Some(status) => {
                    if o.st == St::Instantiated && valid(*start, *stop) {
                        expect = vec![OK];
                        (next.start, next.stop) = (*start, *stop);
                    }
                    status
                }
                None => {
                    experiment = (*start, *stop);
                    expect = vec![OK];
                    OK
                }
            },
            Op::EnterInit => {
                let (start, stop) = experiment;
                if o.st == St::Instantiated && (!v3 || valid(start, stop)) {
                    expect = vec![OK];
                    next.st = St::InitializationMode;
                    if v3 {
                        (next.start, next.stop) = (start, stop);
                    }
                }
                api.enter_init(c, start, stop)
            }
            Op::ExitInit => {
                if o.st == St::InitializationMode {
                    expect = if o.touched { vec![OK, ERROR] } else { vec![OK] };
                    next.st = St::StepComplete;
                    next.ran = true;
                }
                api.exit_init(c)
            }
            Op::Terminate => {
                if o.st == St::StepComplete {
                    expect = vec![OK];
                    next.st = St::Terminated;
                }
                api.terminate(c)
            }
            Op::Reset => {
                expect = vec![OK];
                next = Oracle::new();
                api.reset(c)
            }
            Op::SetReal(v, x) => {
                expect = vec![o.set(&vars, *v, *x, Kind::Real)];
                next.touched = true;
                api.set_real(c, *v, *x)
            }
            Op::GetReal(v) => {
                expect = if v3 && *v as usize == vars.len() {
                    // FMI 3.0's independent variable `time`, after the declared ones: no start
                    // value, so not in Instantiated.
                    vec![if GETTABLE.contains(&o.st) { OK } else { ERROR }]
                } else {
                    o.get(&vars, *v, Kind::Real, v3)
                };
                let (s, out) = api.get_reals(c, &[*v]);
                if s == OK {
                    prop_assert!(
                        out[0].is_finite(),
                        "get of a Real returned {} with OK",
                        out[0]
                    );
                }
                s
            }
            Op::SetInteger(v, x) => {
                expect = vec![o.set(&vars, *v, *x as f64, Kind::Integer)];
                next.touched = true;
                api.set_int(c, *v, *x)
            }
            Op::GetInteger(v) => {
                expect = o.get(&vars, *v, Kind::Integer, v3);
                api.get_int(c, *v)
            }
            Op::GetBoolean(v) => {
                expect = o.get(&vars, *v, Kind::Boolean, v3);
                api.get_bool(c, *v)
            }
            Op::DoStep(offset, h) => {
                let t = api.time(c, vars.len());
                let t_step = t + offset.unwrap_or(0.0);
                let tol = 1e-9 * (1.0 + t.abs());
                let legal = o.st == St::StepComplete
                    && t_step.is_finite()
                    && (t_step - t).abs() <= tol
                    && h.is_finite()
                    && *h > 0.0
                    && o.stop
                        .is_none_or(|s| t_step + h <= s + 1e-9 * (1.0 + s.abs()));
                if legal {
                    // The model may warn (a long step) or not take it (Discard).
                    expect = vec![OK, WARNING, DISCARD];
                }
                api.step(c, t_step, *h)
            }
            Op::GetState => {
                expect = vec![OK];
                let mut s: State = std::ptr::null_mut();
                let st = api.get_state(c, &mut s);
                if st == OK {
                    states.push((s, o));
                }
                st
            }
            Op::SetState(i) => match states.get(*i) {
                Some((s, saved)) => {
                    expect = vec![OK];
                    next = *saved;
                    api.set_state(c, *s)
                }
                None => api.set_state(c, std::ptr::null_mut()),
            },
            Op::FreeState(i) => {
                expect = vec![OK];
                if *i < states.len() {
                    let (mut s, _) = states.remove(*i);
                    api.free_state(c, &mut s)
                } else {
                    let mut s: State = std::ptr::null_mut();
                    api.free_state(c, &mut s)
                }
            }
            Op::Serialize(i) => match states.get(*i).copied() {
                Some((s, saved)) => {
                    expect = vec![OK];
                    let mut n = 0usize;
                    let st = api.state_size(c, s, &mut n);
                    if st == OK {
                        let mut buf = vec![0u8; n];
                        // A too-small buffer first: refused (under FMI 3.0 into Terminated).
                        prop_assert_eq!(api.serialize(c, s, &mut buf, n.saturating_sub(1)), ERROR);
                        if v3 {
                            next.st = St::Terminated;
                        }
                        let st = api.serialize(c, s, &mut buf, n);
                        if st == OK {
                            blobs.push((buf, saved));
                        }
                        st
                    } else {
                        st
                    }
                }
                None => {
                    expect = vec![OK];
                    OK
                }
            },
            Op::Deserialize(i, trunc, flip) => match blobs.get(*i) {
                Some((b, saved)) => {
                    let saved = *saved;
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
                    let st = api.deserialize(c, &b, &mut s);
                    expect = vec![if altered { ERROR } else { OK }];
                    if st == OK {
                        states.push((s, saved));
                    }
                    st
                }
                None => {
                    expect = vec![OK];
                    OK
                }
            },
            Op::DeserializeGarbage(g) => {
                let mut s: State = std::ptr::null_mut();
                let st = api.deserialize(c, g, &mut s);
                prop_assert_eq!(st, ERROR, "garbage accepted as an FMU state");
                st
            }
            Op::RealStatus(k) => match api.real_status(c, *k) {
                Some((st, x)) => {
                    if STATUS.contains(&o.st) {
                        expect = vec![if *k == 2 { OK } else { DISCARD }];
                    }
                    if st == OK {
                        prop_assert!(x.is_finite());
                    }
                    st
                }
                None => {
                    expect = vec![OK];
                    OK
                }
            },
            Op::BooleanStatus(k) => match api.boolean_status(c, *k) {
                Some(st) => {
                    if STATUS.contains(&o.st) {
                        expect = vec![if *k == 3 { OK } else { DISCARD }];
                    }
                    st
                }
                None => {
                    expect = vec![OK];
                    OK
                }
            },
            Op::DebugLogging(on) => {
                expect = vec![OK];
                errors_logged = *on;
                api.debug_logging(c, *on)
            }
        };
        let lines = A::take(&log);
        if !errors_logged {
            prop_assert!(
                lines.is_empty(),
                "{}: {:?} with logging off called the logger: {:?}",
                A::VERSION,
                op,
                lines
            );
        }
        prop_assert!(
            status != FATAL,
            "{}: {op:?} returned Fatal: {:?}",
            A::VERSION,
            lines
        );
        prop_assert!(
            expect.contains(&status),
            "{}: {:?} in {:?} returned {} where {:?} was due: {:?}",
            A::VERSION,
            op,
            o,
            status,
            expect,
            lines
        );
        if status == OK || status == WARNING || status == DISCARD {
            o = next;
        }
        if status == ERROR {
            let after = api.serialized(c);
            if v3 {
                // A rejected call changes no value and leaves the instance in Terminated (FMI
                // 3.0 section 2.3.1).
                let (state, rest) = split_state(after.as_deref().unwrap());
                prop_assert_eq!(state, 3, "{:?} returned fmi3Error: not in Terminated", op);
                prop_assert_eq!(
                    rest,
                    split_state(before.as_deref().unwrap()).1,
                    "{:?} returned fmi3Error but changed a value",
                    op
                );
                o.st = St::Terminated;
            } else {
                // A rejected call changes nothing.
                prop_assert_eq!(
                    after,
                    before,
                    "{}: {:?} returned Error but changed the instance",
                    A::VERSION,
                    op
                );
            }
        }
        if status == DISCARD {
            prop_assert_eq!(
                all_reals(api, c, &reals),
                reals_before,
                "{}: {:?} returned Discard but changed a value",
                A::VERSION,
                op
            );
        }
    }
    for (mut s, _) in states {
        prop_assert_eq!(api.free_state(c, &mut s), OK);
    }
    api.free(c);
    Ok(())
}

/// Random call sequences: no panic escapes, no crash, only statuses the standard allows for the
/// call, finite values whenever fmi2OK, and every rejected call leaves the instance as it was.
#[test]
fn random_call_sequences_never_break_an_instance() {
    let _alone = MEMORY.lock().unwrap_or_else(|e| e.into_inner());
    let cases: u32 = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(128);
    for id in IDS {
        sequences(&Api::of(id), id, cases);
        sequences(&Api3::of(id), id, cases);
    }
}

/// `cases` random sequences over the ABI `api` of model `id`.
fn sequences<A: Abi>(api: &A, id: &str, cases: u32) {
    {
        let vars = variables(id);
        let n = vars.len() as u32;
        let first_int = vars
            .iter()
            .position(|v| v.kind == Kind::Integer)
            .unwrap_or(vars.len()) as u32;
        let last_int = vars
            .iter()
            .rposition(|v| v.kind == Kind::Integer)
            .map_or(first_int, |i| i as u32 + 1);
        // Sequences biased towards a running instance: a legal prefix, then anything.
        let prefix = [Op::Setup(0.0, None), Op::EnterInit, Op::ExitInit];
        // Instances with loggingOn on and off (a fifth of them: off must stay off).
        let strategy = (
            any::<bool>(),
            proptest::bool::weighted(0.8),
            proptest::collection::vec(op(n, first_int..last_int), 1..40),
        )
            .prop_map(move |(legal_start, logging_on, ops)| {
                let ops: Vec<Op> = if legal_start {
                    prefix.iter().cloned().chain(ops).collect()
                } else {
                    ops
                };
                (logging_on, ops)
            });
        // Seeded, so a run is repeatable; failing cases are kept in
        // tests/rust/hostile.proptest-regressions and replayed first on every later run.
        use proptest::test_runner::{FileFailurePersistence, RngAlgorithm, TestRng, TestRunner};
        let seed = std::env::var("WMR_PROPTEST_SEED")
            .ok()
            .and_then(|v| v.parse::<u8>().ok())
            .unwrap_or(9);
        let config = ProptestConfig {
            cases,
            failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
                "rust/hostile.proptest-regressions",
            ))),
            ..ProptestConfig::default()
        };
        let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]);
        let mut runner = TestRunner::new_with_rng(config, rng);
        runner
            .run(&strategy, |(logging_on, ops)| {
                run_sequence(api, id, logging_on, &ops)
            })
            .unwrap_or_else(|e| panic!("{id} ({}): {e}", A::VERSION));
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
    let all_c: Vec<Vr> = real_vrs(&variables("wmr_controller"));
    let all_p: Vec<Vr> = real_vrs(&variables("wmr_plant"));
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
        // (name, API, instance, its Real outputs and parameters, its inputs, their values)
        type Member<'a> = (&'a str, &'a Api, Comp, &'a Vec<Vr>, &'a [Vr], Vec<f64>);
        let inputs: [Member; 2] = [
            ("controller", &ctrl, c, &all_c, &pose_c, pose.clone()),
            ("plant", &plant, p, &all_p, &u_p, u.clone()),
        ];
        for (name, api, inst, all, input_vrs, input) in inputs {
            let (_, before) = api.get(inst, all);
            let s = api.step(inst, t, 1e-3);
            if s != OK {
                // Rolled back: every Real as before the call (the outputs recomputed from the
                // model's state, by setting the same inputs again), the time not advanced, and
                // the model marked as unable to go on.
                assert_eq!(s, DISCARD, "{name} at step {k}");
                assert_eq!(api.set(inst, input_vrs, &input), OK);
                let (_, after) = api.get(inst, all);
                let same = before
                    .iter()
                    .zip(&after)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{name}: the discarded step changed a value");
                let (mut last, mut terminated) = (-1.0, 0);
                unsafe {
                    assert_eq!((api.get_real_status)(inst, 2, &mut last), OK);
                    assert_eq!((api.get_boolean_status)(inst, 3, &mut terminated), OK);
                }
                assert_eq!((last, terminated), (t, 1), "{name} at step {k}");
                refused = Some((k, name, s));
                break 'run;
            }
        }
    }
    let (k, who, status) = refused
        .expect("gains of 1e6 at 1 ms did not destabilise the loop: the test proves nothing");
    if who == "controller output" {
        // Outputs that would not be finite are refused, not handed on.
        assert_eq!(status, ERROR, "{who} at step {k}");
    }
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
    // The derivatives follow the voltages just set (eq. 4); the state did not move.
    let plant_vars = variables("wmr_plant");
    for (k, &vr) in all_p.iter().enumerate() {
        if plant_vars[vr as usize].causality == "local" {
            after[k] = before[k];
        }
    }
    assert_eq!(after, before, "the discarded step changed the plant");
    unsafe { (plant.free_instance)(p) };
}

/// A controller step that would leave its state out of range (a pose 1e10 m from the estimate)
/// is undone by the controller itself (it keeps no copy of its fuzzy parameters for this):
/// fmi2Discard, and the serialized FMU state byte for byte what it was before the call but for
/// the fmi2Terminated flag.
#[test]
fn a_diverging_controller_step_is_undone_to_the_byte() {
    let ctrl = Api::of("wmr_controller");
    let cmd = description("wmr_controller");
    let log = Log::default();
    let cb = log.callbacks();
    let c = ctrl.new_instance(c"controller", &cb, false);
    let pose: Vec<Vr> = ["x", "y", "phi"].iter().map(|n| vr(&cmd, n)).collect();
    ctrl.enter_init(c);
    unsafe { assert_eq!((ctrl.exit_initialization_mode)(c), OK) };
    let mut t = 0.0;
    for k in 0..50 {
        assert_eq!(ctrl.set(c, &pose, &[0.1 + 1e-3 * k as f64, 0.2, 0.01]), OK);
        assert_eq!(ctrl.get(c, &[vr(&cmd, "u1")]).0, OK);
        assert_eq!(ctrl.step(c, t, 1e-3), OK);
        t += 1e-3;
    }
    assert_eq!(ctrl.set(c, &pose, &[1e10, 0.2, 0.01]), OK);
    let before = ctrl.serialized(c).expect("a state");
    assert_eq!(ctrl.step(c, t, 1e-3), DISCARD);
    assert!(log.take().iter().any(|l| l.contains("diverged")));
    let after = ctrl.serialized(c).expect("a state");
    // Only the instance's fmi2Terminated flag (a byte of the header, 0 -> 1) and the buffer's
    // closing 8-byte checksum change; every byte of the model's state is as before.
    assert_eq!(after.len(), before.len());
    let differ: Vec<usize> = (0..before.len())
        .filter(|&i| before[i] != after[i])
        .collect();
    let flag = differ[0];
    assert!(
        flag < 64 && (before[flag], after[flag]) == (0, 1),
        "{differ:?}"
    );
    let checksum = before.len() - 8;
    assert!(
        differ[1..].iter().all(|&i| i >= checksum),
        "bytes {differ:?} of {} differ",
        before.len()
    );
    unsafe { (ctrl.free_instance)(c) };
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

/// Held by the tests whose allocations (proptest's, and the libraries they load) would show in
/// the process's resident memory while the memory test measures it.
static MEMORY: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn resident_kib() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4
}

/// Instantiate, initialise, step and free 10,000 times: resident memory does not grow.
#[test]
fn ten_thousand_instance_lifetimes_do_not_grow_memory() {
    let _alone = MEMORY.lock().unwrap_or_else(|e| e.into_inner());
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

/// Buffers that pass the magic number and the checksum (resealed after the change), so the
/// checks behind them are reached: each is refused with its own reason. The offsets follow the
/// format documented in fmu-core/src/snapshot.rs.
#[test]
fn resealed_state_buffers_are_refused_for_what_is_wrong_in_them() {
    use fmu_core::snapshot::fnv1a;
    let (plant, ctrl) = (Api::of("wmr_plant"), Api::of("wmr_controller"));
    let log = Log::default();
    let cb = log.callbacks();
    let p = plant.new_instance(c"plant", &cb, false);
    let c = ctrl.new_instance(c"controller", &cb, false);
    for (api, inst) in [(&plant, p), (&ctrl, c)] {
        api.enter_init(inst);
        assert_eq!(unsafe { (api.exit_initialization_mode)(inst) }, OK);
    }
    let good = plant.serialized(p).unwrap();
    let body = good[..good.len() - 8].to_vec();
    let seal = |mut b: Vec<u8>| {
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    };
    let guid_len = u32::from_le_bytes(body[12..16].try_into().unwrap()) as usize;
    let g0 = 16 + guid_len; // the instance state code
    let vars = g0 + 86; // the first variable's type tag
    let m_index = vr(&description("wmr_plant"), "m") as usize;
    // Each variable: a type tag, then f64, i32 or u8 (the variables before `m` are Real).
    let after_vars = vars
        + variables("wmr_plant")
            .iter()
            .map(|v| match v.kind {
                Kind::Real => 9,
                Kind::Integer => 5,
                Kind::Boolean => 2,
                Kind::String => unreachable!("the plant has no String variable"),
            })
            .sum::<usize>();
    let edit = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = body.clone();
        f(&mut b);
        seal(b)
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("the unchanged buffer", seal(body.clone()), ""),
        (
            "another GUID",
            edit(&|b| b[16] = if b[16] == b'{' { b'(' } else { b'{' }),
            "belongs to the model with GUID",
        ),
        (
            "the other model's state",
            ctrl.serialized(c).unwrap(),
            "belongs to the model with GUID",
        ),
        (
            "an invalid state code",
            edit(&|b| b[g0] = 4),
            "invalid instance state code 4",
        ),
        (
            "a Model Exchange state code",
            edit(&|b| b[g0] = 7),
            "taken in state ContinuousTimeMode, which a Co-Simulation instance does not have",
        ),
        (
            "a Scheduled Execution state code",
            edit(&|b| b[g0] = 8),
            "taken in state ClockActivationMode, which a Co-Simulation instance does not have",
        ),
        (
            "a clock interval that is not positive",
            edit(&|b| b[g0 + 64..g0 + 72].copy_from_slice(&0.0f64.to_le_bytes())),
            "clock interval 0 is not positive",
        ),
        (
            "a non-finite time",
            edit(&|b| b[g0 + 22..g0 + 30].copy_from_slice(&f64::NAN.to_le_bytes())),
            "time = NaN is not finite",
        ),
        (
            "a non-finite earliest time",
            edit(&|b| b[g0 + 47..g0 + 55].copy_from_slice(&f64::INFINITY.to_le_bytes())),
            "earliest time = inf is not finite",
        ),
        (
            "another number of variables",
            edit(&|b| b[g0 + 82] = b[g0 + 82].wrapping_add(1)),
            "variables where this model has",
        ),
        (
            "a Real stored as an Integer",
            edit(&|b| b[vars] = 1),
            "is stored with another type",
        ),
        (
            "a mass out of its range",
            edit(&|b| {
                let at = vars + 9 * m_index + 1;
                b[at..at + 8].copy_from_slice(&(-1.0f64).to_le_bytes())
            }),
            "`m` = -1 is outside its range (0, inf)",
        ),
        (
            "another model state version",
            edit(&|b| b[after_vars + 1] = b[after_vars + 1].wrapping_add(1)),
            "model state version",
        ),
        (
            "a missing byte",
            edit(&|b| {
                b.pop();
            }),
            "truncated",
        ),
        ("a byte too many", edit(&|b| b.push(0)), "left over"),
    ];
    for (what, buf, want) in cases {
        let mut s: State = std::ptr::null_mut();
        let status = unsafe {
            (plant.deserialize_fmu_state)(p, buf.as_ptr() as *const c_char, buf.len(), &mut s)
        };
        let lines = log.take();
        if want.is_empty() {
            assert_eq!(status, OK, "{what}: {lines:?}");
            assert_eq!(unsafe { (plant.free_fmu_state)(p, &mut s) }, OK);
        } else {
            assert_eq!(status, ERROR, "{what} was accepted");
            assert!(
                lines
                    .iter()
                    .any(|l| l.contains("serialized FMU state refused") && l.contains(want)),
                "{what}: {lines:?}"
            );
            assert!(s.is_null(), "{what}: a state was created");
        }
    }
    unsafe {
        (plant.free_instance)(p);
        (ctrl.free_instance)(c);
    }
}
