//! The FMI 3.0 C ABI of every built FMU as a careless or hostile importer calls it: the FMI 3.0
//! column of the one state table against the standard, every function in every state the table
//! forbids, the functions the FMUs do not provide, bad values, counts and pointers, bad steps,
//! corrupted state buffers, instances in parallel threads, and an injected panic. Each refused
//! call returns fmi3Error with a message naming the fmi3 function when logging is on and no
//! callback at all when it is off, changes no value, and leaves the instance in Terminated
//! (FMI 3.0 section 2.3.1), from where the FMU state saved before it restores to the byte.
use std::ffi::{c_char, c_int};

use fmu_core::{FmiState, Function, Interface, states::Version};
use model_description::VariableKind;
use wmr_fmu_tests::abi::{Abi, split_state};
use wmr_fmu_tests::raw3::{Api3, ERROR, FATAL, Inst, Log3, OK, St3, Vr};
use wmr_fmu_tests::{IDS, description, vr};

/// The states of a (Co-Simulation) instance in which the table allows `f` under FMI 3.0.
fn allowed3(f: Function) -> Vec<St3> {
    f.allowed_in(Version::Fmi3)
        .iter()
        .filter(|s| Interface::CoSimulation.has(**s))
        .map(|s| match s {
            FmiState::Instantiated => St3::Instantiated,
            FmiState::InitializationMode => St3::InitializationMode,
            FmiState::StepComplete => St3::StepMode,
            FmiState::Terminated => St3::Terminated,
            FmiState::Fatal => unreachable!("no function is allowed in Fatal"),
            FmiState::EventMode | FmiState::ContinuousTimeMode | FmiState::ClockActivationMode => {
                unreachable!("filtered out")
            }
        })
        .collect()
}

/// After a call that returned fmi3Error: the instance is in Terminated with every other byte of
/// its state as in `before` (nothing changed but the state, FMI 3.0 section 2.3.1), and
/// restoring `before` gives it back to the byte.
fn assert_terminated_then_restore(api: &Api3, c: Inst, before: &[u8], what: &str) {
    let (state, rest) = split_state(&api.serialized(c).expect("fmi3GetFMUState in Terminated"));
    assert_eq!(
        state,
        FmiState::Terminated.code() as u32,
        "{what}: not in Terminated after fmi3Error"
    );
    assert_eq!(
        rest,
        split_state(before).1,
        "{what}: a refused call changed a value"
    );
    api.restore(c, before);
    assert_eq!(api.serialized(c).unwrap(), before, "{what}: not restored");
}

/// The log after a refused call: a line containing `want` when logging is on, none at all when
/// it is off (FMI 3.0 section 2.3.1: "the logMessage callback function must not be called").
fn assert_logged(log: &Log3, logging_on: bool, want: &str) {
    let lines = log.take();
    if logging_on {
        assert!(lines.iter().any(|l| l.contains(want)), "{want}: {lines:?}");
    } else {
        assert!(lines.is_empty(), "loggingOn = false, yet: {lines:?}");
    }
}

/// Spot checks of the FMI 3.0 column against the FMI 3.0.2 text (sections 2.3 and 4.2.1, the
/// Co-Simulation state machine without event mode).
#[test]
fn the_fmi3_state_table_says_what_the_standard_says() {
    use St3::*;
    assert_eq!(allowed3(Function::EnterInitializationMode), [Instantiated]);
    assert_eq!(
        allowed3(Function::ExitInitializationMode),
        [InitializationMode]
    );
    assert_eq!(allowed3(Function::DoStep), [StepMode]);
    assert_eq!(allowed3(Function::Terminate), [StepMode]);
    // Section 2.3.2: start values are read in Instantiated; section 2.3.8: only getters in
    // Terminated, no setter.
    assert_eq!(
        allowed3(Function::GetReal),
        [Instantiated, InitializationMode, StepMode, Terminated]
    );
    assert_eq!(
        allowed3(Function::SetReal),
        [Instantiated, InitializationMode, StepMode]
    );
    assert_eq!(
        allowed3(Function::GetDirectionalDerivative),
        [InitializationMode, StepMode, Terminated]
    );
    // Section 2.3.1: fmi3Error leads to Terminated; FMI 2.0 names no state.
    assert_eq!(
        Version::Fmi3.state_after_error(),
        Some(FmiState::Terminated)
    );
    assert_eq!(Version::Fmi2.state_after_error(), None);
    // Where FMI 2.0 differs: no getter in instantiated.
    assert!(
        !Function::GetReal
            .allowed()
            .contains(&FmiState::Instantiated)
    );
    assert_eq!(
        allowed3(Function::Reset),
        [Instantiated, InitializationMode, StepMode, Terminated]
    );
    assert_eq!(Function::GetReal.name_in(Version::Fmi3), "fmi3GetFloat64");
    assert_eq!(
        Function::DeSerializeFMUstate.name_in(Version::Fmi3),
        "fmi3DeserializeFMUState"
    );
    // The FMI 2.0 status functions have no FMI 3.0 counterpart.
    assert!(allowed3(Function::GetRealStatus).is_empty());
}

type Call = fn(&Api3, Inst, Vr) -> c_int;
type Case<'a> = (&'static str, Box<dyn Fn() -> c_int + 'a>);

/// (function, a call with valid arguments); `input` is a Float64 input of the model.
fn calls() -> Vec<(Function, Call)> {
    vec![
        (Function::EnterInitializationMode, |a, c, _| a.enter_init(c)),
        (Function::ExitInitializationMode, |a, c, _| unsafe {
            (a.exit_initialization_mode)(c)
        }),
        (Function::DoStep, |a, c, _| a.step(c, 0.0, 1e-3).0),
        (Function::Terminate, |a, c, _| unsafe { (a.terminate)(c) }),
        (Function::GetReal, |a, c, vr| a.get(c, &[vr]).0),
        (Function::GetInteger, |a, c, _| {
            let mut v = 0;
            unsafe { (a.get_int32)(c, std::ptr::null(), 0, &mut v, 0) }
        }),
        (Function::GetBoolean, |a, c, _| {
            let mut v = 0u8;
            unsafe { (a.get_boolean)(c, std::ptr::null(), 0, &mut v, 0) }
        }),
        (Function::GetString, |a, c, _| {
            let mut v: *const c_char = std::ptr::null();
            unsafe { (a.get_string)(c, std::ptr::null(), 0, &mut v, 0) }
        }),
        (Function::SetReal, |a, c, vr| a.set(c, &[vr], &[0.0])),
        (Function::SetInteger, |a, c, _| unsafe {
            (a.set_int32)(c, std::ptr::null(), 0, std::ptr::null(), 0)
        }),
        (Function::SetBoolean, |a, c, _| unsafe {
            (a.set_boolean)(c, std::ptr::null(), 0, std::ptr::null(), 0)
        }),
        (Function::SetString, |a, c, _| unsafe {
            (a.set_string)(c, std::ptr::null(), 0, std::ptr::null(), 0)
        }),
    ]
}

fn real_input(id: &str) -> Vr {
    wmr_fmu_tests::settable_real(id).0
}

fn state_name(st: St3) -> &'static str {
    match st {
        St3::Instantiated => "Instantiated",
        St3::InitializationMode => "InitializationMode",
        St3::StepMode => "StepMode",
        St3::Terminated => "Terminated",
    }
}

#[test]
fn forbidden_fmi3_calls_are_refused_in_every_state() {
    for id in IDS {
        let api = Api3::of(id);
        let input = real_input(id);
        let log = Log3::default();
        let mut checked = 0;
        for logging_on in [true, false] {
            for st in [
                St3::Instantiated,
                St3::InitializationMode,
                St3::StepMode,
                St3::Terminated,
            ] {
                let c = api.instance_in_logging(&log, st, logging_on);
                let before = api
                    .serialized(c)
                    .expect("fmi3GetFMUState works in every live state");
                for (f, call) in calls() {
                    if allowed3(f).contains(&st) {
                        continue;
                    }
                    let name = f.name_in(Version::Fmi3);
                    assert_eq!(call(&api, c, input), ERROR, "{id}: {name} in {st:?}");
                    checked += 1;
                    let want = format!(
                        "{name}: illegal call sequence: not allowed in state {}",
                        state_name(st)
                    );
                    assert_logged(&log, logging_on, &want);
                    assert_terminated_then_restore(
                        &api,
                        c,
                        &before,
                        &format!("{id}: {name} in {st:?}"),
                    );
                }
                let next = match st {
                    St3::Instantiated => api.enter_init(c),
                    St3::InitializationMode => unsafe { (api.exit_initialization_mode)(c) },
                    St3::StepMode => api.step(c, 0.0, 1e-3).0,
                    St3::Terminated => unsafe { (api.reset)(c) },
                };
                assert_eq!(next, OK, "{id}: next legal call after {st:?}");
                unsafe { (api.free_instance)(c) };
            }
        }
        assert!(
            checked >= 30,
            "{id}: only {checked} forbidden calls checked"
        );
    }
}

/// FMI 3.0 section 2.3.1: after fmi3Error the instance is in Terminated. Only getters, the
/// FMU-state functions, fmi3Reset and fmi3FreeInstance go on; a state saved before the error,
/// or a reset, reruns bit for bit as an instance that never failed.
#[test]
fn an_fmi3_error_leads_to_terminated_and_a_restored_state_or_a_reset_reruns_bit_for_bit() {
    for id in IDS {
        let md = description(id);
        let api = Api3::of(id);
        let log = Log3::default();
        let (input, is_input) = wmr_fmu_tests::settable_real(id);
        let outputs: Vec<Vr> = md
            .model_variables
            .variables
            .iter()
            .filter(|v| v.causality == "output" && matches!(v.kind, VariableKind::Real(_)))
            .map(|v| v.value_reference)
            .collect();
        let drive = |c: Inst, from: usize, to: usize| -> Vec<f64> {
            let mut seen = Vec::new();
            for k in from..to {
                if is_input {
                    assert_eq!(api.set(c, &[input], &[0.3 + 0.01 * k as f64]), OK);
                }
                assert_eq!(api.step(c, k as f64 * 1e-3, 1e-3).0, OK, "{id}: step {k}");
                seen.extend(api.get(c, &outputs).1);
            }
            seen
        };
        // The reference: an instance that never sees an error.
        let clean = api.instance_in(&log, St3::StepMode);
        let first = drive(clean, 0, 20);
        let rest = drive(clean, 20, 60);
        unsafe { (api.free_instance)(clean) };

        let c = api.instance_in(&log, St3::StepMode);
        assert_eq!(drive(c, 0, 20), first);
        let mut saved = std::ptr::null_mut();
        assert_eq!(unsafe { (api.get_fmu_state)(c, &mut saved) }, OK);
        let at_error = api.get(c, &outputs).1;
        log.take();
        // An unknown value reference in Step Mode.
        let unknown = md.model_variables.variables.len() as Vr + 7;
        assert_eq!(api.get(c, &[unknown]).0, ERROR);
        let lines = log.take();
        assert!(
            lines
                .iter()
                .any(|l| l.contains("fmi3GetFloat64: unknown Real value reference")),
            "{lines:?}"
        );
        assert!(
            lines.iter().any(|l| l.contains("now in state Terminated")),
            "{lines:?}"
        );
        // Stepping, terminating and setting are refused now, saying how the state was entered.
        assert_eq!(
            api.step(c, 20e-3, 1e-3).0,
            ERROR,
            "{id}: fmi3DoStep after fmi3Error"
        );
        assert!(log.take().iter().any(|l| {
            l.contains("fmi3DoStep: illegal call sequence: not allowed in state Terminated")
                && l.contains("when a call returns fmi3Error")
        }));
        assert_eq!(
            unsafe { (api.terminate)(c) },
            ERROR,
            "{id}: fmi3Terminate after fmi3Error"
        );
        assert_eq!(
            api.set(c, &[input], &[1.0]),
            ERROR,
            "{id}: fmi3SetFloat64 after fmi3Error"
        );
        // Getters still work and show the values at the error.
        assert_eq!(api.get(c, &outputs), (OK, at_error.clone()));
        // The state saved before the error reruns as the clean instance did.
        assert_eq!(unsafe { (api.set_fmu_state)(c, saved) }, OK);
        assert_eq!(drive(c, 20, 60), rest, "{id}: rerun from the saved state");
        assert_eq!(unsafe { (api.free_fmu_state)(c, &mut saved) }, OK);
        // An error in Instantiated leads to Terminated too; fmi3Reset starts afresh.
        assert_eq!(unsafe { (api.reset)(c) }, OK);
        assert_eq!(api.step(c, 0.0, 1e-3).0, ERROR);
        assert_eq!(
            api.enter_init(c),
            ERROR,
            "{id}: Terminated after the refused step"
        );
        assert_eq!(unsafe { (api.reset)(c) }, OK);
        assert_eq!(api.enter_init(c), OK);
        assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
        let mut again = drive(c, 0, 20);
        again.extend(drive(c, 20, 60));
        assert_eq!(again, [first, rest].concat(), "{id}: rerun after fmi3Reset");
        unsafe { (api.free_instance)(c) };
    }
}

/// FMI 3.0 section 2.3.2: in Instantiated, fmi3Get* reads the start values of the model
/// description (or the values set since); a variable without one (a calculated output, the
/// independent variable) is refused by name.
#[test]
fn start_values_are_read_in_instantiated() {
    for id in IDS {
        let md = description(id);
        let api = Api3::of(id);
        let log = Log3::default();
        let c = api.instance_in(&log, St3::Instantiated);
        let mut read = 0;
        for v in &md.model_variables.variables {
            let vr = v.value_reference;
            let (status, start) = match &v.kind {
                VariableKind::Real(r) => {
                    let (s, x) = api.get(c, &[vr]);
                    (
                        s,
                        r.start
                            .map(|start| assert_eq!(x[0], start, "{id}: {}", v.name)),
                    )
                }
                VariableKind::Integer(i) => {
                    let mut x = 0;
                    let s = unsafe { (api.get_int32)(c, &vr, 1, &mut x, 1) };
                    (
                        s,
                        i.start
                            .map(|start| assert_eq!(x, start, "{id}: {}", v.name)),
                    )
                }
                VariableKind::Boolean(b) => {
                    let mut x = 9u8;
                    let s = unsafe { (api.get_boolean)(c, &vr, 1, &mut x, 1) };
                    (
                        s,
                        b.start
                            .map(|start| assert_eq!(x, start as u8, "{id}: {}", v.name)),
                    )
                }
                VariableKind::String(_) => continue,
            };
            if start.is_some() {
                assert_eq!(
                    status,
                    OK,
                    "{id}: {} in Instantiated: {:?}",
                    v.name,
                    log.take()
                );
                read += 1;
            } else {
                assert_eq!(status, ERROR, "{id}: {} has no start value", v.name);
                let want = format!(
                    "`{}` has no start value to read in state Instantiated",
                    v.name
                );
                assert_logged(&log, true, &want);
                assert_eq!(unsafe { (api.reset)(c) }, OK);
            }
        }
        assert!(read >= 3, "{id}: only {read} start values read");
        // The independent variable has no start value either.
        let time = md.model_variables.variables.len() as Vr;
        assert_eq!(api.get(c, &[time]).0, ERROR);
        assert_logged(&log, true, "`time` has no start value");
        assert_eq!(unsafe { (api.reset)(c) }, OK);
        // A value set in Instantiated is read back as set.
        let input = real_input(id);
        assert_eq!(api.set(c, &[input], &[0.75]), OK);
        assert_eq!(api.get(c, &[input]), (OK, vec![0.75]));
        unsafe { (api.free_instance)(c) };
    }
}

/// Logging off is off (FMI 3.0 section 2.3.1, and section 2.2.4: messages "respecting the
/// current logging settings"): with loggingOn = false at instantiation, after
/// fmi3SetDebugLogging(false, 0, NULL), and with a category switched off, no message of it
/// reaches logMessage, errors included; the status code still says what happened.
#[test]
fn logging_off_calls_no_log_message_and_a_category_off_silences_it() {
    for id in IDS {
        let api = Api3::of(id);
        let log = Log3::default();
        let refused = |c: Inst| {
            assert_eq!(api.step(c, 0.0, 1e-3).0, ERROR);
            assert_eq!(unsafe { (api.reset)(c) }, OK);
        };
        let set = |c: Inst, on: bool, cats: &[&std::ffi::CStr]| {
            let ptrs: Vec<*const c_char> = cats.iter().map(|c| c.as_ptr()).collect();
            let p = if ptrs.is_empty() {
                std::ptr::null()
            } else {
                ptrs.as_ptr()
            };
            unsafe { (api.set_debug_logging)(c, on, ptrs.len(), p) }
        };
        // loggingOn = false at instantiation: nothing, not even an error.
        let c = api.new_instance_logging(c"quiet", &log, false);
        assert!(!c.is_null());
        refused(c);
        assert!(log.take().is_empty(), "{id}: loggingOn = false");
        // A category switched on later logs; the others stay off.
        assert_eq!(set(c, true, &[c"logStatusError"]), OK);
        refused(c);
        let lines = log.take();
        assert!(
            lines.iter().any(|l| l.starts_with("3: fmi3DoStep")),
            "{id}: {lines:?}"
        );
        assert!(
            lines.iter().all(|l| l.starts_with("3: ")),
            "{id}: only errors: {lines:?}"
        );
        // All on, then the error category off: events still arrive, errors not.
        assert_eq!(set(c, true, &[]), OK);
        assert_eq!(set(c, false, &[c"logStatusError"]), OK);
        refused(c);
        let lines = log.take();
        assert!(
            lines.iter().any(|l| l.starts_with("0: ")),
            "{id}: events: {lines:?}"
        );
        assert!(
            !lines.iter().any(|l| l.starts_with("3: ")),
            "{id}: errors off: {lines:?}"
        );
        // fmi3SetDebugLogging(false, 0, NULL): nothing at all.
        assert_eq!(set(c, false, &[]), OK);
        refused(c);
        assert_eq!(set(c, true, &[c"logNonsense"]), ERROR);
        assert!(log.take().is_empty(), "{id}: everything off");
        // logAll switches every category.
        assert_eq!(unsafe { (api.reset)(c) }, OK);
        assert_eq!(set(c, true, &[c"logAll"]), OK);
        refused(c);
        let lines = log.take();
        assert!(
            lines.iter().any(|l| l.starts_with("3: "))
                && lines.iter().any(|l| l.starts_with("0: ")),
            "{id}: {lines:?}"
        );
        unsafe { (api.free_instance)(c) };
        // A refused instantiation with loggingOn = false says nothing either.
        let foreign = |logging_on: bool| {
            api.instantiate_with_token(c"bad", c"{not-the-token}", &log, logging_on)
        };
        assert!(foreign(false).is_null());
        assert!(
            log.take().is_empty(),
            "{id}: a refused instantiation with loggingOn = false"
        );
        assert!(foreign(true).is_null());
        assert_logged(
            &log,
            true,
            "instantiationToken {not-the-token} does not match",
        );
    }
}

#[test]
fn functions_the_fmus_do_not_provide_say_why_and_change_nothing() {
    for id in IDS {
        let api = Api3::of(id);
        let log = Log3::default();
        for st in [St3::Instantiated, St3::StepMode] {
            let c = api.instance_in(&log, st);
            let before = api.serialized(c).unwrap();
            let cases: Vec<Case> = vec![
                (
                    "fmi3EnterEventMode: this FMU has no event mode",
                    Box::new(|| unsafe { (api.enter_event_mode)(c) }),
                ),
                (
                    "fmi3EnterStepMode: not needed",
                    Box::new(|| unsafe { (api.enter_step_mode)(c) }),
                ),
                (
                    "fmi3EnterConfigurationMode: this FMU has no structural parameters",
                    Box::new(|| unsafe { (api.enter_configuration_mode)(c) }),
                ),
                (
                    "fmi3UpdateDiscreteStates: this FMU has no event mode",
                    Box::new(|| unsafe {
                        let [mut a, mut b, mut d, mut e, mut f] = [false; 5];
                        let mut t = 0.0;
                        (api.update_discrete_states)(
                            c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut t,
                        )
                    }),
                ),
                (
                    "fmi3SetTime: illegal call: a Model Exchange function, and this instance was instantiated for Co-Simulation",
                    Box::new(|| unsafe { (api.set_time)(c, 1.0) }),
                ),
                (
                    "fmi3GetDirectionalDerivative: not provided",
                    Box::new(|| unsafe {
                        let mut s = 0.0;
                        (api.get_directional_derivative)(c, &0, 1, &1, 1, &1.0, 1, &mut s, 1)
                    }),
                ),
            ];
            for (want, call) in cases {
                assert_eq!(call(), ERROR, "{id}: {want}");
                assert_logged(&log, true, want);
                assert_terminated_then_restore(&api, c, &before, &format!("{id}: {want}"));
            }
            // A type the FMU has no variable of: fine for no references (a getter is allowed
            // in both states), an error for one.
            let mut f = 0f32;
            assert_eq!(
                unsafe { (api.get_float32)(c, std::ptr::null(), 0, &mut f, 0) },
                OK
            );
            assert_eq!(unsafe { (api.set_uint64)(c, &0, 1, &7, 1) }, ERROR);
            assert_logged(
                &log,
                true,
                "fmi3SetUInt64: this FMU has no variable of this type",
            );
            assert_terminated_then_restore(&api, c, &before, &format!("{id} in {st:?}"));
            unsafe { (api.free_instance)(c) };
        }
    }
}

/// Calls with bad values, counts, pointers and steps on the controller instance `c` in Step
/// Mode, each with the words its refusal must log.
fn refusals_at(api: &Api3, c: Inst) -> Vec<Case<'_>> {
    let md = description("wmr_controller");
    let l1 = vr(&md, "l1");
    let x = vr(&md, "x");
    let observer = vr(&md, "observer");
    vec![
        (
            "`x` = NaN is not a finite number",
            Box::new(move || api.set(c, &[x], &[f64::NAN])),
        ),
        (
            "fixed parameter",
            Box::new(move || api.set(c, &[l1], &[20.0])),
        ),
        (
            "nValues = 2 differs from nValueReferences = 1",
            Box::new(move || unsafe { (api.set_float64)(c, &x, 1, [0.0, 0.0].as_ptr(), 2) }),
        ),
        (
            "valueReferences or values is NULL",
            Box::new(move || unsafe {
                (api.set_float64)(c, std::ptr::null(), 1, std::ptr::null(), 1)
            }),
        ),
        (
            "unknown Integer value reference",
            Box::new(move || unsafe { (api.set_int32)(c, &x, 1, &2, 1) }),
        ),
        (
            "`observer`",
            Box::new(move || unsafe { (api.set_int32)(c, &observer, 1, &2, 1) }),
        ),
        (
            "does not match the FMU's time",
            Box::new(move || api.step(c, 0.5, 1e-3).0),
        ),
        (
            "communicationStepSize = -0.001 must be > 0",
            Box::new(move || api.step(c, 0.0, -1e-3).0),
        ),
        (
            "must be finite",
            Box::new(move || api.step(c, 0.0, f64::NAN).0),
        ),
        (
            "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
            Box::new(move || unsafe {
                let mut last = 0.0;
                let null = std::ptr::null_mut();
                (api.do_step)(c, 0.0, 1e-3, true, null, null, null, &mut last)
            }),
        ),
    ]
}

#[test]
fn bad_values_counts_pointers_and_steps_are_refused_and_change_nothing() {
    let id = "wmr_controller";
    let api = Api3::of(id);
    let log = Log3::default();
    let c = api.instance_in(&log, St3::StepMode);
    let before = api.serialized(c).unwrap();
    let refusals = refusals_at(&api, c);
    for (want, call) in refusals {
        assert_eq!(call(), ERROR, "{want}");
        let lines = log.take();
        assert!(
            lines.iter().any(|l| l.contains(want) && l.contains("fmi3")),
            "{want}: {lines:?}"
        );
        assert_terminated_then_restore(&api, c, &before, want);
    }
    // The same refusals with logging off: the statuses alone, no callback.
    let quiet_log = Log3::default();
    let quiet = api.instance_in_logging(&quiet_log, St3::StepMode, false);
    let quiet_before = api.serialized(quiet).unwrap();
    for (want, call) in refusals_at(&api, quiet) {
        assert_eq!(call(), ERROR, "{want}");
        assert_logged(&quiet_log, false, want);
        assert_terminated_then_restore(&api, quiet, &quiet_before, want);
    }
    unsafe { (api.free_instance)(quiet) };
    // A Boolean byte other than 0 or 1 (the plant's `saturate`).
    let pmd = description("wmr_plant");
    let papi = Api3::of("wmr_plant");
    let p = papi.instance_in(&log, St3::Instantiated);
    assert_eq!(
        unsafe { (papi.set_boolean)(p, &vr(&pmd, "saturate"), 1, &2u8, 1) },
        ERROR
    );
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("fmi3SetBoolean") && l.contains("neither true (1) nor false (0)"))
    );
    unsafe { (papi.free_instance)(p) };
    // Still usable.
    let (s, terminate, last) = api.step(c, 0.0, 1e-3);
    assert_eq!((s, terminate, last), (OK, false, 1e-3));
    unsafe { (api.free_instance)(c) };
}

#[test]
fn corrupted_or_foreign_state_buffers_are_refused() {
    let api = Api3::of("wmr_plant");
    let log = Log3::default();
    let c = api.instance_in(&log, St3::StepMode);
    for k in 0..10 {
        assert_eq!(api.step(c, k as f64 * 1e-3, 1e-3).0, OK);
    }
    let good = api.serialized(c).unwrap();
    let mut bad = good.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    let cases: [(&str, &[u8]); 3] = [
        ("flipped", &bad),
        ("truncated", &good[..good.len() - 3]),
        ("empty", &[]),
    ];
    for (what, bytes) in cases {
        let mut st = std::ptr::null_mut();
        assert_eq!(
            unsafe { (api.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut st) },
            ERROR,
            "{what}"
        );
        assert!(st.is_null(), "{what}");
        assert!(
            log.take()
                .iter()
                .any(|l| l.contains("fmi3DeserializeFMUState")),
            "{what}"
        );
        assert_terminated_then_restore(&api, c, &good, what);
    }
    // The buffer of another model (the controller) is refused too, naming the mismatch.
    let capi = Api3::of("wmr_controller");
    let cc = capi.instance_in(&log, St3::StepMode);
    let foreign = capi.serialized(cc).unwrap();
    let mut st = std::ptr::null_mut();
    assert_eq!(
        unsafe { (api.deserialize_fmu_state)(c, foreign.as_ptr(), foreign.len(), &mut st) },
        ERROR
    );
    log.take();
    assert_terminated_then_restore(&api, c, &good, "a foreign buffer");
    // The good one restores.
    assert_eq!(
        unsafe { (api.deserialize_fmu_state)(c, good.as_ptr(), good.len(), &mut st) },
        OK
    );
    assert_eq!(unsafe { (api.set_fmu_state)(c, st) }, OK);
    assert_eq!(unsafe { (api.free_fmu_state)(c, &mut st) }, OK);
    assert_eq!(api.serialized(c).unwrap(), good);
    unsafe { (capi.free_instance)(cc) };
    unsafe { (api.free_instance)(c) };
}

#[test]
fn instances_in_parallel_threads_give_the_results_of_one_thread() {
    let api = Api3::of("wmr_plant");
    let md = description("wmr_plant");
    let (u1, x) = (vr(&md, "u1"), vr(&md, "x"));
    let run = |volts: f64| {
        let log = Log3::default();
        let c = api.instance_in(&log, St3::StepMode);
        assert_eq!(api.set(c, &[u1], &[volts]), OK);
        for k in 0..2000 {
            assert_eq!(api.step(c, k as f64 * 1e-3, 1e-3).0, OK);
        }
        let out = api.get(c, &[x]).1[0];
        unsafe { (api.free_instance)(c) };
        out
    };
    let alone: Vec<f64> = (0..4).map(|k| run(k as f64)).collect();
    let together: Vec<f64> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4).map(|k| s.spawn(move || run(k as f64))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(alone, together);
    assert!(alone[3] != alone[0]);
}

#[test]
fn an_injected_panic_in_fmi3_do_step_is_fatal_and_the_host_survives() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../target/panic-injection/debug");
    let lib = dir.join("libwmr_controller.so");
    assert!(
        lib.is_file(),
        "{} is missing (scripts/test builds it)",
        lib.display()
    );
    let (token, _) = wmr_fmu_tests::raw3::extract3("wmr_controller");
    let api = Api3::load(&lib, &token);
    let md = description("wmr_controller");
    let log = Log3::default();
    let c = api.new_instance(c"victim", &log);
    assert!(!c.is_null());
    assert_eq!(api.set(c, &[vr(&md, "eta1")], &[0.123456]), OK);
    assert_eq!(api.enter_init(c), OK);
    assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    assert_eq!(api.step(c, 0.0, 1e-3).0, FATAL);
    assert!(
        log.take()
            .iter()
            .any(|l| l.starts_with("4: fmi3DoStep: internal error (panic): injected fault"))
    );
    assert_eq!(api.step(c, 0.0, 1e-3).0, ERROR);
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("state Fatal") && l.contains("fmi3FreeInstance"))
    );
    unsafe { (api.free_instance)(c) };
    let c = api.new_instance(c"next", &log);
    assert_eq!(api.enter_init(c), OK);
    assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    assert_eq!(api.step(c, 0.0, 1e-3).0, OK);
    unsafe { (api.free_instance)(c) };
}
