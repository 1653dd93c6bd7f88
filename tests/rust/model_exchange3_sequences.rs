//! Random FMI 3.0 Model Exchange call sequences through the raw C ABI of the plant's FMI 3.0
//! archive, each status checked against an oracle of FMI 3.0's state machine, its bound on
//! fmi3SetTime and the model's refusal of states (fmi3Discard), with "a refused call changes
//! nothing" and "nothing is fatal".
use fmu_core::{FmiState, Function, states::Version};
use proptest::prelude::*;
use wmr_fmu_tests::abi::Abi;
use wmr_fmu_tests::me::{CALLED, Me, allowed, call, vector};
use wmr_fmu_tests::raw3::{Api3, DISCARD, ERROR, Log3, OK};
use wmr_fmu_tests::{description, vr};

/// The calls a careless FMI 3.0 Model Exchange importer makes, in any order.
#[derive(Debug, Clone)]
enum Op {
    Call(Function),
    /// fmi3SetTime `dt` from the instance's time (negative: back in time).
    SetTime(f64),
    /// fmi3SetContinuousStates of the present states, one of them scaled by `k`.
    Scale(usize, f64),
    Save,
    Restore,
    Reset,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        6 => proptest::sample::select(CALLED.to_vec()).prop_map(Op::Call),
        3 => prop_oneof![Just(-0.3), Just(-1e-3), Just(0.0), Just(1e-3), Just(0.05)].prop_map(Op::SetTime),
        2 => (0usize..5, prop_oneof![Just(0.5), Just(2.0), Just(1e12), Just(f64::NAN)]).prop_map(|(i, k)| Op::Scale(i, k)),
        1 => Just(Op::Save),
        1 => Just(Op::Restore),
        1 => Just(Op::Reset),
    ]
}

/// What the instance is, as an oracle tracks it from the calls' documented effects.
#[derive(Debug, Clone, Copy)]
struct Oracle {
    state: Me,
    time: f64,
    earliest: f64,
    completed: Option<f64>,
    /// Whether the instance has a model (configured at fmi3ExitInitializationMode, or on a read
    /// in Initialization Mode): without one, Terminated (entered by an error) has no states.
    model: bool,
}

impl Oracle {
    const FRESH: Oracle = Oracle {
        state: Me::Instantiated,
        time: 0.0,
        earliest: 0.0,
        completed: None,
        model: false,
    };
}

/// One sequence on a fresh Model Exchange instance of the plant: every status is the one the
/// table, FMI 3.0's bound on fmi3SetTime and the values call for; an Error leads to Terminated
/// and changes no value; nothing is fatal; the instance initialises again at the end.
fn run_sequence(api: &Api3, ops: &[Op]) -> Result<(), TestCaseError> {
    let log = Log3::default();
    let c = api.new_me_instance(c"seq", &log);
    prop_assert!(!c.is_null());
    let u1 = vr(&description("wmr_plant"), "u1");
    let mut o = Oracle::FRESH;
    let mut saved: Option<(Vec<u8>, Oracle)> = None;
    for op in ops {
        let mut before = api.serialized(c).unwrap();
        let (status, want, next) = match op {
            Op::Call(f) => {
                let reads_states =
                    matches!(f, Function::GetContinuousStates | Function::GetDerivatives);
                let ok = allowed(Version::Fmi3, *f).contains(&o.state)
                    && !(reads_states && o.state == Me::Terminated && !o.model);
                let s = call(api, c, *f, u1, 5);
                let mut n = o;
                if ok {
                    match f {
                        Function::EnterInitializationMode => n.state = Me::InitializationMode,
                        Function::ExitInitializationMode => {
                            n = Oracle {
                                state: Me::EventMode,
                                model: true,
                                ..Oracle::FRESH
                            }
                        }
                        Function::GetContinuousStates | Function::GetDerivatives => n.model = true,
                        Function::Terminate => n.state = Me::Terminated,
                        Function::EnterEventMode => {
                            n.state = Me::EventMode;
                            n.earliest = n.earliest.max(n.time);
                            n.completed = None;
                        }
                        Function::EnterContinuousTimeMode => n.state = Me::ContinuousTimeMode,
                        Function::CompletedIntegratorStep => {
                            if let Some(p) = n.completed.replace(n.time) {
                                n.earliest = n.earliest.max(p);
                            }
                        }
                        _ => {}
                    }
                }
                // fmi3SetTime(0): back to the start, unless the bound is later.
                let back = *f == Function::SetTime && ok && 0.0 < o.earliest;
                if *f == Function::SetTime && ok && !back {
                    n.time = 0.0;
                }
                let want = if ok && !back { OK } else { ERROR };
                (s, want, n)
            }
            Op::SetTime(dt) => {
                let t = o.time + dt;
                let s = unsafe { (api.set_time)(c, t) };
                let ok = o.state == Me::ContinuousTimeMode && t >= o.earliest;
                (
                    s,
                    if ok { OK } else { ERROR },
                    Oracle {
                        time: if ok { t } else { o.time },
                        ..o
                    },
                )
            }
            Op::Scale(i, k) => {
                let mut x = vec![0.1, 0.2, 0.0, 0.0, 0.0];
                if o.state == Me::ContinuousTimeMode {
                    x = vector(api, c, Function::GetContinuousStates, 5).1;
                    // The read brought the outputs the FMU state holds up to date.
                    before = api.serialized(c).unwrap();
                }
                x[*i] = if x[*i] == 0.0 { *k } else { x[*i] * k };
                let s = unsafe { (api.set_continuous_states)(c, x.as_ptr(), 5) };
                let want = if o.state != Me::ContinuousTimeMode || !x[*i].is_finite() {
                    ERROR
                } else if x[*i].abs() > 1e9 {
                    DISCARD
                } else {
                    OK
                };
                (s, want, o)
            }
            Op::Save => {
                saved = Some((before.clone(), o));
                continue;
            }
            Op::Restore => {
                if let Some((bytes, then)) = &saved {
                    api.restore(c, bytes);
                    o = *then;
                }
                continue;
            }
            Op::Reset => (unsafe { (api.reset)(c) }, OK, Oracle::FRESH),
        };
        prop_assert_eq!(status, want, "{:?} in {:?}: {:?}", op, o, log.take());
        if status == ERROR {
            let (code, rest) = wmr_fmu_tests::abi::split_state(&api.serialized(c).unwrap());
            prop_assert_eq!(code, FmiState::Terminated.code() as u32);
            prop_assert_eq!(
                rest,
                wmr_fmu_tests::abi::split_state(&before).1,
                "{:?} changed a value",
                op
            );
            o.state = Me::Terminated;
        } else if status == DISCARD {
            prop_assert_eq!(
                api.serialized(c).unwrap(),
                before,
                "{:?} was discarded yet changed the instance",
                op
            );
        } else {
            o = next;
        }
        log.take();
    }
    prop_assert_eq!(unsafe { (api.reset)(c) }, OK);
    prop_assert_eq!(api.enter_init(c), OK);
    prop_assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    unsafe { (api.free_instance)(c) };
    Ok(())
}

#[test]
fn random_fmi3_model_exchange_sequences_never_break_an_instance() {
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    let api = Api3::of("wmr_plant");
    let cases: u32 = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(128);
    // A legal start half of the time, so sequences reach Continuous-Time Mode.
    let prefix = [
        Function::EnterInitializationMode,
        Function::ExitInitializationMode,
        Function::NewDiscreteStates,
        Function::EnterContinuousTimeMode,
    ]
    .map(Op::Call);
    let strategy =
        (any::<bool>(), proptest::collection::vec(op(), 1..40)).prop_map(move |(legal, ops)| {
            if legal {
                prefix.iter().cloned().chain(ops).collect::<Vec<_>>()
            } else {
                ops
            }
        });
    let config = ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[13; 32]));
    runner
        .run(&strategy, |ops| run_sequence(&api, &ops))
        .unwrap();
}
