//! The FMI 2.0 state machine of both built FMUs through the raw C ABI: the table of allowed
//! states that fmi2-export's guard reads, checked against the standard, and every function called in
//! every state the table forbids.
use std::ffi::{c_char, c_int};

use fmu_core::{FmiState, Function, Interface};
use wmr_fmu_tests::IDS;
use wmr_fmu_tests::abi::Abi;
use wmr_fmu_tests::raw::{Api, Comp, DISCARD, ERROR, Log, OK, St, Vr, instance_in};

type Call = fn(&Api, Comp, Vr) -> c_int;

/// The states of a Co-Simulation instance in which fmi2-export's table (the one its guard reads)
/// allows `name`.
fn allowed(name: &str) -> Vec<St> {
    let f = Function::by_name(name).unwrap_or_else(|| panic!("{name} is not in the table"));
    f.allowed()
        .iter()
        .filter(|s| Interface::CoSimulation.has(**s))
        .map(|s| match s {
            FmiState::Instantiated => St::Instantiated,
            FmiState::InitializationMode => St::InitializationMode,
            FmiState::StepComplete => St::StepComplete,
            FmiState::Terminated => St::Terminated,
            FmiState::Fatal => unreachable!("no function is allowed in Fatal"),
            FmiState::EventMode | FmiState::ContinuousTimeMode | FmiState::ClockActivationMode => {
                unreachable!("filtered out")
            }
        })
        .collect()
}

/// Spot checks of the table against the FMI 2.0 text (section 4.2.4), so that the table and
/// the guard cannot be wrong together unnoticed.
#[test]
fn the_state_table_says_what_the_standard_says() {
    use St::*;
    assert_eq!(allowed("fmi2SetupExperiment"), [Instantiated]);
    assert_eq!(allowed("fmi2DoStep"), [StepComplete]);
    assert_eq!(
        allowed("fmi2GetReal"),
        [InitializationMode, StepComplete, Terminated]
    );
    assert_eq!(
        allowed("fmi2SetReal"),
        [Instantiated, InitializationMode, StepComplete]
    );
    assert_eq!(allowed("fmi2GetRealStatus"), [StepComplete, Terminated]);
    assert_eq!(
        allowed("fmi2Reset"),
        [Instantiated, InitializationMode, StepComplete, Terminated]
    );
}

/// (function, a call with valid arguments). `input` is the value reference of a Real input of
/// the model. Where each may be called comes from the layer's one table, [`allowed`].
fn calls() -> Vec<(&'static str, Call)> {
    vec![
        ("fmi2SetupExperiment", |a, c, _| unsafe {
            (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0)
        }),
        ("fmi2EnterInitializationMode", |a, c, _| unsafe {
            (a.enter_initialization_mode)(c)
        }),
        ("fmi2ExitInitializationMode", |a, c, _| unsafe {
            (a.exit_initialization_mode)(c)
        }),
        ("fmi2DoStep", |a, c, _| a.step(c, 0.0, 1e-3)),
        ("fmi2Terminate", |a, c, _| unsafe { (a.terminate)(c) }),
        ("fmi2GetReal", |a, c, vr| a.get(c, &[vr]).0),
        ("fmi2GetInteger", |a, c, _| {
            let mut v = 0;
            unsafe { (a.get_integer)(c, std::ptr::null(), 0, &mut v) }
        }),
        ("fmi2GetBoolean", |a, c, _| {
            let mut v = 0;
            unsafe { (a.get_boolean)(c, std::ptr::null(), 0, &mut v) }
        }),
        ("fmi2GetString", |a, c, _| {
            let mut v: *const c_char = std::ptr::null();
            unsafe { (a.get_string)(c, std::ptr::null(), 0, &mut v) }
        }),
        ("fmi2SetReal", |a, c, vr| a.set(c, &[vr], &[0.0])),
        ("fmi2SetInteger", |a, c, _| a.set_int(c, &[], &[])),
        ("fmi2SetBoolean", |a, c, _| unsafe {
            (a.set_boolean)(c, std::ptr::null(), 0, std::ptr::null())
        }),
        ("fmi2SetString", |a, c, _| unsafe {
            (a.set_string)(c, std::ptr::null(), 0, std::ptr::null())
        }),
        ("fmi2GetStatus", |a, c, _| {
            let mut v = 0;
            // Allowed but no kind is provided: fmi2Discard.
            match unsafe { (a.get_status)(c, 0, &mut v) } {
                DISCARD => OK,
                s => s,
            }
        }),
        ("fmi2GetRealStatus", |a, c, _| {
            let mut v = 0.0;
            unsafe { (a.get_real_status)(c, 2, &mut v) }
        }),
        ("fmi2GetIntegerStatus", |a, c, _| {
            let mut v = 0;
            match unsafe { (a.get_integer_status)(c, 0, &mut v) } {
                DISCARD => OK,
                s => s,
            }
        }),
        ("fmi2GetBooleanStatus", |a, c, _| {
            let mut v = 0;
            unsafe { (a.get_boolean_status)(c, 3, &mut v) }
        }),
        ("fmi2GetStringStatus", |a, c, _| {
            let mut v: *const c_char = std::ptr::null();
            match unsafe { (a.get_string_status)(c, 1, &mut v) } {
                DISCARD => OK,
                s => s,
            }
        }),
    ]
}

fn real_input(id: &str) -> Vr {
    wmr_fmu_tests::settable_real(id).0
}

/// Every function called in every state where the standard forbids it: fmi2Error, a log line
/// "<function>: illegal call sequence ..." naming the state, nothing changed, and the instance
/// still does what the standard allows next.
#[test]
fn forbidden_calls_are_refused_in_every_state() {
    for id in IDS {
        let api = Api::of(id);
        let input = real_input(id);
        let log = Log::default();
        let mut checked = 0;
        for st in [
            St::Instantiated,
            St::InitializationMode,
            St::StepComplete,
            St::Terminated,
        ] {
            let c = instance_in(&api, &log, st);
            for (name, call) in calls() {
                if allowed(name).contains(&st) {
                    continue;
                }
                let before = api
                    .serialized(c)
                    .expect("fmi2GetFMUstate works in every non-fatal state");
                let status = call(&api, c, input);
                checked += 1;
                assert_eq!(status, ERROR, "{id}: {name} in {st:?}");
                let lines = log.take();
                let want = format!("{name}: illegal call sequence: not allowed in state {st:?}");
                assert!(
                    lines.iter().any(|l| l.contains(&want)),
                    "{id}: {name} in {st:?}: {lines:?}"
                );
                assert_eq!(
                    api.serialized(c).unwrap(),
                    before,
                    "{id}: {name} in {st:?} changed the instance"
                );
            }
            // Still usable for what the standard allows next.
            let next = match st {
                St::Instantiated => unsafe { (api.enter_initialization_mode)(c) },
                St::InitializationMode => unsafe { (api.exit_initialization_mode)(c) },
                St::StepComplete => api.step(c, 0.0, 1e-3),
                St::Terminated => unsafe { (api.reset)(c) },
            };
            assert_eq!(next, OK, "{id}: next legal call after {st:?}");
            unsafe { (api.free_instance)(c) };
        }
        assert!(
            checked >= 30,
            "{id}: only {checked} forbidden calls checked"
        );
    }
}
