//! The FMI 3.0 C ABI of every built FMU as a careless or hostile importer calls it: the FMI 3.0
//! column of the one state table against the standard, every function in every state the table
//! forbids, the functions the FMUs do not provide, bad values, counts and pointers, bad steps,
//! corrupted state buffers, instances in parallel threads, and an injected panic. Each refused
//! call returns fmi3Error with a message naming the fmi3 function, and changes nothing.
use std::ffi::{c_char, c_int};

use fmi2_cs::{FmiState, Function, states::Version};
use wmr_fmu_tests::abi::Abi;
use wmr_fmu_tests::raw3::{Api3, ERROR, FATAL, Inst, Log3, OK, St3, Vr};
use wmr_fmu_tests::{IDS, description, vr};

/// The states in which the table allows `f` under FMI 3.0.
fn allowed3(f: Function) -> Vec<St3> {
    f.allowed_in(Version::Fmi3)
        .iter()
        .map(|s| match s {
            FmiState::Instantiated => St3::Instantiated,
            FmiState::InitializationMode => St3::InitializationMode,
            FmiState::StepComplete => St3::StepMode,
            FmiState::Terminated => St3::Terminated,
            FmiState::Fatal => unreachable!("no function is allowed in Fatal"),
        })
        .collect()
}

/// Spot checks of the FMI 3.0 column against the FMI 3.0 text (section 4.2.1, the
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
    assert_eq!(
        allowed3(Function::GetReal),
        [InitializationMode, StepMode, Terminated]
    );
    assert_eq!(
        allowed3(Function::SetReal),
        [Instantiated, InitializationMode, StepMode, Terminated]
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
    vr(&description(id), if id == "wmr_plant" { "u1" } else { "x" })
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
        for st in [
            St3::Instantiated,
            St3::InitializationMode,
            St3::StepMode,
            St3::Terminated,
        ] {
            let c = api.instance_in(&log, st);
            for (f, call) in calls() {
                if allowed3(f).contains(&st) {
                    continue;
                }
                let name = f.name_in(Version::Fmi3);
                let before = api
                    .serialized(c)
                    .expect("fmi3GetFMUState works in every live state");
                assert_eq!(call(&api, c, input), ERROR, "{id}: {name} in {st:?}");
                checked += 1;
                let want = format!(
                    "{name}: illegal call sequence: not allowed in state {}",
                    state_name(st)
                );
                let lines = log.take();
                assert!(lines.iter().any(|l| l.contains(&want)), "{id}: {lines:?}");
                assert_eq!(
                    api.serialized(c).unwrap(),
                    before,
                    "{id}: {name} in {st:?} changed the instance"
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
        assert!(
            checked >= 15,
            "{id}: only {checked} forbidden calls checked"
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
            type Case<'a> = (&'static str, Box<dyn Fn() -> c_int + 'a>);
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
                    "fmi3SetTime: this FMU provides Co-Simulation only",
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
                let lines = log.take();
                assert!(
                    lines.iter().any(|l| l.contains(want)),
                    "{id}: {want}: {lines:?}"
                );
            }
            // A type the FMU has no variable of: fine for no references, an error for one.
            let mut f = 0f32;
            assert_eq!(
                unsafe { (api.get_float32)(c, std::ptr::null(), 0, &mut f, 0) },
                if st == St3::Instantiated { ERROR } else { OK }
            );
            log.take();
            assert_eq!(unsafe { (api.set_uint64)(c, &0, 1, &7, 1) }, ERROR);
            assert!(
                log.take()
                    .iter()
                    .any(|l| l.contains("fmi3SetUInt64: this FMU has no variable of this type"))
            );
            assert_eq!(api.serialized(c).unwrap(), before, "{id} in {st:?}");
            unsafe { (api.free_instance)(c) };
        }
    }
}

#[test]
fn bad_values_counts_pointers_and_steps_are_refused_and_change_nothing() {
    let id = "wmr_controller";
    let md = description(id);
    let api = Api3::of(id);
    let log = Log3::default();
    let c = api.instance_in(&log, St3::StepMode);
    let before = api.serialized(c).unwrap();
    let l1 = vr(&md, "l1");
    let x = vr(&md, "x");
    let observer = vr(&md, "observer");
    type Case<'a> = (&'static str, Box<dyn Fn() -> c_int + 'a>);
    let refusals: Vec<Case> = vec![
        (
            "`x` = NaN is not a finite number",
            Box::new(|| api.set(c, &[x], &[f64::NAN])),
        ),
        ("fixed parameter", Box::new(|| api.set(c, &[l1], &[20.0]))),
        (
            "nValues = 2 differs from nValueReferences = 1",
            Box::new(|| unsafe { (api.set_float64)(c, &x, 1, [0.0, 0.0].as_ptr(), 2) }),
        ),
        (
            "valueReferences or values is NULL",
            Box::new(|| unsafe { (api.set_float64)(c, std::ptr::null(), 1, std::ptr::null(), 1) }),
        ),
        (
            "unknown Integer value reference",
            Box::new(|| unsafe { (api.set_int32)(c, &x, 1, &2, 1) }),
        ),
        (
            "`observer`",
            Box::new(|| unsafe { (api.set_int32)(c, &observer, 1, &2, 1) }),
        ),
        (
            "does not match the FMU's time",
            Box::new(|| api.step(c, 0.5, 1e-3).0),
        ),
        (
            "communicationStepSize = -0.001 must be > 0",
            Box::new(|| api.step(c, 0.0, -1e-3).0),
        ),
        ("must be finite", Box::new(|| api.step(c, 0.0, f64::NAN).0)),
        (
            "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
            Box::new(|| unsafe {
                let mut last = 0.0;
                let null = std::ptr::null_mut();
                (api.do_step)(c, 0.0, 1e-3, true, null, null, null, &mut last)
            }),
        ),
    ];
    for (want, call) in refusals {
        assert_eq!(call(), ERROR, "{want}");
        let lines = log.take();
        assert!(
            lines.iter().any(|l| l.contains(want) && l.contains("fmi3")),
            "{want}: {lines:?}"
        );
        assert_eq!(
            api.serialized(c).unwrap(),
            before,
            "{want} changed the instance"
        );
    }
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
