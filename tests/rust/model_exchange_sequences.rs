//! Random FMI 2.0 Model Exchange call sequences through the raw C ABI of the plant, with hostile
//! arguments, each status checked against an oracle of the state machine (section 3.2.3) and of
//! the arguments, with "a refused call changes nothing", "nothing is fatal" and "the states read
//! back are the ones set".
use fmu_core::{Function, states::Version};
use proptest::prelude::*;
use wmr_fmu_tests::abi::Abi;
use wmr_fmu_tests::description;
use wmr_fmu_tests::me::{Me, allowed};
use wmr_fmu_tests::raw::{Api, ERROR, EventInfo, Log, OK, Vr};

fn plant_vr(name: &str) -> Vr {
    wmr_fmu_tests::vr(&description("wmr_plant"), name)
}

/// The calls a hostile Model Exchange importer makes, with hostile arguments.
#[derive(Debug, Clone)]
enum MeOp {
    Setup,
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    SetInput(f64),
    GetOutputs,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime(f64),
    /// The states [x, y, phi, v, omega] with one of them replaced, and the count nx.
    SetStates(usize, f64, usize),
    GetStates(usize),
    GetDerivatives(usize),
    GetNominals(usize),
    GetEventIndicators(usize),
    DoStep,
    SaveState,
    RestoreState,
}

fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-f64::MAX),
        Just(1e12),
        Just(-0.0),
        -10.0..10.0,
    ]
}

fn me_op() -> impl Strategy<Value = MeOp> {
    let n = prop_oneof![Just(5usize), 0..8usize];
    prop_oneof![
        Just(MeOp::Setup),
        Just(MeOp::EnterInit),
        Just(MeOp::ExitInit),
        Just(MeOp::Terminate),
        Just(MeOp::Reset),
        // Voltages a solver may see, and NaN or infinity (a voltage near f64::MAX makes
        // eq. (4) overflow: the derivatives' refusal of that is tested above).
        prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(1e12), -30.0..30.0]
            .prop_map(MeOp::SetInput),
        Just(MeOp::GetOutputs),
        Just(MeOp::EnterEventMode),
        Just(MeOp::NewDiscreteStates),
        Just(MeOp::EnterContinuousTimeMode),
        Just(MeOp::CompletedIntegratorStep),
        hostile().prop_map(MeOp::SetTime),
        (0..5usize, hostile(), n.clone()).prop_map(|(k, v, n)| MeOp::SetStates(k, v, n)),
        n.clone().prop_map(MeOp::GetStates),
        n.clone().prop_map(MeOp::GetDerivatives),
        n.clone().prop_map(MeOp::GetNominals),
        prop_oneof![Just(0usize), 1..3usize].prop_map(MeOp::GetEventIndicators),
        Just(MeOp::DoStep),
        Just(MeOp::SaveState),
        Just(MeOp::RestoreState),
    ]
}

/// One sequence on a fresh Model Exchange instance of the plant: every call's status is the
/// one the table and the arguments call for (an oracle that tracks the state), a refused call
/// changes nothing, no call is fatal, the states read back are the ones set, and the instance
/// resets and initialises again at the end.
fn run_me_sequence(api: &Api, ops: &[MeOp]) -> Result<(), TestCaseError> {
    use Me::*;
    let log = Log::default();
    let cb = log.callbacks();
    let c = api.new_instance_of(0, c"me", &cb, true);
    prop_assert!(!c.is_null());
    let (u1, outputs) = (plant_vr("u1"), [plant_vr("x"), plant_vr("omega")]);
    let mut st = Instantiated;
    let mut x = [0.1, 0.2, 0.0, 0.0, 0.0];
    let mut saved: Option<(wmr_fmu_tests::raw::State, Me, [f64; 5])> = None;
    let table = |f: Function, st: Me| allowed(Version::Fmi2, f).contains(&st);
    for op in ops {
        let before = api.serialized(c);
        let (f, status, ok) = unsafe {
            match *op {
                MeOp::Setup => {
                    let ok = st == Instantiated;
                    (
                        Function::SetupExperiment,
                        (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
                        ok,
                    )
                }
                MeOp::EnterInit => (
                    Function::EnterInitializationMode,
                    (api.enter_initialization_mode)(c),
                    st == Instantiated,
                ),
                MeOp::ExitInit => (
                    Function::ExitInitializationMode,
                    (api.exit_initialization_mode)(c),
                    st == InitializationMode,
                ),
                MeOp::Terminate => (
                    Function::Terminate,
                    (api.terminate)(c),
                    table(Function::Terminate, st),
                ),
                MeOp::Reset => (Function::Reset, (api.reset)(c), true),
                MeOp::SetInput(v) => (
                    Function::SetReal,
                    api.set(c, &[u1], &[v]),
                    table(Function::SetReal, st) && v.is_finite(),
                ),
                MeOp::GetOutputs => (
                    Function::GetReal,
                    api.get(c, &outputs).0,
                    table(Function::GetReal, st),
                ),
                MeOp::EnterEventMode => (
                    Function::EnterEventMode,
                    (api.enter_event_mode)(c),
                    table(Function::EnterEventMode, st),
                ),
                MeOp::NewDiscreteStates => {
                    let mut info = EventInfo {
                        new_discrete_states_needed: 7,
                        ..Default::default()
                    };
                    let s = (api.new_discrete_states)(c, &mut info);
                    if s == OK {
                        prop_assert_eq!(info, EventInfo::default());
                    }
                    (
                        Function::NewDiscreteStates,
                        s,
                        table(Function::NewDiscreteStates, st),
                    )
                }
                MeOp::EnterContinuousTimeMode => (
                    Function::EnterContinuousTimeMode,
                    (api.enter_continuous_time_mode)(c),
                    table(Function::EnterContinuousTimeMode, st),
                ),
                MeOp::CompletedIntegratorStep => {
                    let (mut e, mut t) = (7, 7);
                    let s = (api.completed_integrator_step)(c, 1, &mut e, &mut t);
                    if s == OK {
                        prop_assert_eq!((e, t), (0, 0));
                    }
                    (
                        Function::CompletedIntegratorStep,
                        s,
                        table(Function::CompletedIntegratorStep, st),
                    )
                }
                MeOp::SetTime(t) => (
                    Function::SetTime,
                    (api.set_time)(c, t),
                    table(Function::SetTime, st) && t.is_finite(),
                ),
                MeOp::SetStates(k, v, n) => {
                    let mut y = x;
                    y[k] = v;
                    let ok = table(Function::SetContinuousStates, st)
                        && n == 5
                        && v.is_finite()
                        && v.abs() <= 1e9;
                    let s = (api.set_continuous_states)(c, y.as_ptr(), n);
                    if s == OK {
                        x = y;
                    }
                    (Function::SetContinuousStates, s, ok)
                }
                MeOp::GetStates(n) => {
                    let mut y = [f64::NAN; 8];
                    let s = (api.get_continuous_states)(c, y.as_mut_ptr(), n);
                    if s == OK {
                        prop_assert_eq!(&y[..5], &x[..]);
                    }
                    (
                        Function::GetContinuousStates,
                        s,
                        table(Function::GetContinuousStates, st) && n == 5,
                    )
                }
                MeOp::GetDerivatives(n) => {
                    let mut y = [f64::NAN; 8];
                    let s = (api.get_derivatives)(c, y.as_mut_ptr(), n);
                    if s == OK {
                        prop_assert!(y[..5].iter().all(|d| d.is_finite()));
                    }
                    (
                        Function::GetDerivatives,
                        s,
                        table(Function::GetDerivatives, st) && n == 5,
                    )
                }
                MeOp::GetNominals(n) => {
                    let mut y = [0.0; 8];
                    let s = (api.get_nominals_of_continuous_states)(c, y.as_mut_ptr(), n);
                    (
                        Function::GetNominalsOfContinuousStates,
                        s,
                        table(Function::GetNominalsOfContinuousStates, st) && n == 5,
                    )
                }
                MeOp::GetEventIndicators(n) => {
                    let mut z = [0.0; 3];
                    let s = (api.get_event_indicators)(c, z.as_mut_ptr(), n);
                    (
                        Function::GetEventIndicators,
                        s,
                        table(Function::GetEventIndicators, st) && n == 0,
                    )
                }
                MeOp::DoStep => (Function::DoStep, api.step(c, 0.0, 1e-3), false),
                MeOp::SaveState => {
                    let mut s_ptr = std::ptr::null_mut();
                    let s = (api.get_fmu_state)(c, &mut s_ptr);
                    if s == OK {
                        if let Some((mut old, _, _)) = saved.take() {
                            prop_assert_eq!((api.free_fmu_state)(c, &mut old), OK);
                        }
                        saved = Some((s_ptr, st, x));
                    }
                    (Function::GetFMUstate, s, true)
                }
                MeOp::RestoreState => match saved {
                    Some((s_ptr, at, states)) => {
                        let s = (api.set_fmu_state)(c, s_ptr);
                        if s == OK {
                            (st, x) = (at, states);
                        }
                        (Function::SetFMUstate, s, true)
                    }
                    None => continue,
                },
            }
        };
        let lines = log.take();
        prop_assert_eq!(
            status,
            if ok { OK } else { ERROR },
            "{} ({:?}) in {:?}: {:?}",
            f.name(),
            op,
            st,
            lines
        );
        if status == OK {
            st = match (op, st) {
                (MeOp::EnterInit, _) => InitializationMode,
                (MeOp::ExitInit, _) => EventMode,
                (MeOp::Terminate, _) => Terminated,
                (MeOp::Reset, _) => {
                    x = [0.1, 0.2, 0.0, 0.0, 0.0];
                    Instantiated
                }
                (MeOp::EnterEventMode, _) => EventMode,
                (MeOp::EnterContinuousTimeMode, _) => ContinuousTimeMode,
                (MeOp::RestoreState, _) => st,
                (_, s) => s,
            };
        } else if !matches!(op, MeOp::SaveState | MeOp::RestoreState) {
            prop_assert_eq!(
                api.serialized(c),
                before,
                "{:?} in {:?} changed the instance",
                op,
                st
            );
        }
    }
    if let Some((mut s_ptr, _, _)) = saved {
        prop_assert_eq!(unsafe { (api.free_fmu_state)(c, &mut s_ptr) }, OK);
    }
    prop_assert_eq!(unsafe { (api.reset)(c) }, OK);
    api.enter_init(c);
    prop_assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    unsafe { (api.free_instance)(c) };
    Ok(())
}

#[test]
fn random_model_exchange_sequences_never_break_an_instance() {
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    let api = Api::of("wmr_plant");
    let cases: u32 = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(128);
    // A legal start half of the time, so sequences reach Continuous-Time Mode.
    let prefix = [
        MeOp::Setup,
        MeOp::EnterInit,
        MeOp::ExitInit,
        MeOp::EnterContinuousTimeMode,
    ];
    let strategy =
        (any::<bool>(), proptest::collection::vec(me_op(), 1..40)).prop_map(move |(legal, ops)| {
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
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]));
    runner
        .run(&strategy, |ops| run_me_sequence(&api, &ops))
        .unwrap();
}
