//! FMI 2.0 Model Exchange through the raw C ABI of the built FMUs: the table's Model Exchange
//! rows against section 3.2.3, every function called in every state of a Model Exchange
//! instance where the standard forbids it, the Model Exchange functions refused on every
//! Co-Simulation instance, which FMUs can be instantiated for Model Exchange, bad vectors and
//! values, and FMU states. Random call sequences are in tests/rust/model_exchange_sequences.rs.
use std::ffi::c_int;

use fmu_core::{Function, Interface, states::Version};
use wmr_fmu_tests::abi::Abi;
use wmr_fmu_tests::me::{Me, allowed, me2_in};
use wmr_fmu_tests::raw::{Api, Comp, ERROR, EventInfo, Log, OK, St, Vr, instance_in};
use wmr_fmu_tests::{IDS, description};

fn plant_vr(name: &str) -> Vr {
    wmr_fmu_tests::vr(&description("wmr_plant"), name)
}

/// Spot checks of the table against FMI 2.0 section 3.2.3.
#[test]
fn the_model_exchange_rows_say_what_section_3_2_3_says() {
    use Me::*;
    assert_eq!(
        allowed(Version::Fmi2, Function::SetTime),
        [EventMode, ContinuousTimeMode]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::SetContinuousStates),
        [ContinuousTimeMode]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::NewDiscreteStates),
        [EventMode]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::EnterContinuousTimeMode),
        [EventMode]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::CompletedIntegratorStep),
        [ContinuousTimeMode]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::GetDerivatives),
        [EventMode, ContinuousTimeMode, Terminated]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::GetContinuousStates),
        [
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated
        ]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::GetNominalsOfContinuousStates),
        [Instantiated, EventMode, ContinuousTimeMode, Terminated]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::Terminate),
        [EventMode, ContinuousTimeMode]
    );
    assert_eq!(
        allowed(Version::Fmi2, Function::GetReal),
        [
            InitializationMode,
            Terminated,
            EventMode,
            ContinuousTimeMode
        ]
    );
    assert!(allowed(Version::Fmi2, Function::DoStep).is_empty());
}

type Call = fn(&Api, Comp, Vr) -> c_int;

/// (function, a call with valid arguments for the plant's 5 states). `input` is a Real input.
fn calls() -> Vec<(Function, Call)> {
    vec![
        (Function::SetupExperiment, |a, c, _| unsafe {
            (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0)
        }),
        (Function::EnterInitializationMode, |a, c, _| unsafe {
            (a.enter_initialization_mode)(c)
        }),
        (Function::ExitInitializationMode, |a, c, _| unsafe {
            (a.exit_initialization_mode)(c)
        }),
        (Function::Terminate, |a, c, _| unsafe { (a.terminate)(c) }),
        (Function::GetReal, |a, c, vr| a.get(c, &[vr]).0),
        (Function::SetReal, |a, c, vr| a.set(c, &[vr], &[0.0])),
        (Function::DoStep, |a, c, _| a.step(c, 0.0, 1e-3)),
        (Function::EnterEventMode, |a, c, _| unsafe {
            (a.enter_event_mode)(c)
        }),
        (Function::NewDiscreteStates, |a, c, _| {
            let mut info = EventInfo::default();
            unsafe { (a.new_discrete_states)(c, &mut info) }
        }),
        (Function::EnterContinuousTimeMode, |a, c, _| unsafe {
            (a.enter_continuous_time_mode)(c)
        }),
        (Function::CompletedIntegratorStep, |a, c, _| {
            let (mut e, mut t) = (0, 0);
            unsafe { (a.completed_integrator_step)(c, 1, &mut e, &mut t) }
        }),
        (Function::SetTime, |a, c, _| unsafe { (a.set_time)(c, 0.0) }),
        (Function::SetContinuousStates, |a, c, _| {
            let x = [0.1, 0.2, 0.0, 0.0, 0.0];
            unsafe { (a.set_continuous_states)(c, x.as_ptr(), 5) }
        }),
        (Function::GetEventIndicators, |a, c, _| unsafe {
            (a.get_event_indicators)(c, std::ptr::null_mut(), 0)
        }),
        (Function::GetContinuousStates, |a, c, _| {
            let mut x = [0.0; 5];
            unsafe { (a.get_continuous_states)(c, x.as_mut_ptr(), 5) }
        }),
        (Function::GetDerivatives, |a, c, _| {
            let mut x = [0.0; 5];
            unsafe { (a.get_derivatives)(c, x.as_mut_ptr(), 5) }
        }),
        (Function::GetNominalsOfContinuousStates, |a, c, _| {
            let mut x = [0.0; 5];
            unsafe { (a.get_nominals_of_continuous_states)(c, x.as_mut_ptr(), 5) }
        }),
    ]
}

/// Every function called in every state of a Model Exchange instance where the standard
/// forbids it: fmi2Error, a log line naming the function, nothing changed, and the instance
/// still does what the standard allows next.
#[test]
fn forbidden_calls_are_refused_in_every_model_exchange_state() {
    let api = Api::of("wmr_plant");
    let input = plant_vr("u1");
    let log = Log::default();
    let mut checked = 0;
    for st in [
        Me::Instantiated,
        Me::InitializationMode,
        Me::EventMode,
        Me::ContinuousTimeMode,
        Me::Terminated,
    ] {
        let c = me2_in(&api, &log, st);
        for (f, call) in calls() {
            if allowed(Version::Fmi2, f).contains(&st) {
                continue;
            }
            let before = api
                .serialized(c)
                .expect("fmi2GetFMUstate works in every state");
            let status = call(&api, c, input);
            checked += 1;
            assert_eq!(status, ERROR, "{f:?} in {st:?}");
            let lines = log.take();
            assert!(
                lines
                    .iter()
                    .any(|l| l.contains(&format!("{}: illegal call", f.name()))),
                "{f:?} in {st:?}: {lines:?}"
            );
            assert_eq!(
                api.serialized(c).unwrap(),
                before,
                "{f:?} in {st:?} changed the instance"
            );
        }
        let next = match st {
            Me::Instantiated => unsafe { (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0) },
            Me::InitializationMode => unsafe { (api.exit_initialization_mode)(c) },
            Me::EventMode => unsafe { (api.enter_continuous_time_mode)(c) },
            Me::ContinuousTimeMode => unsafe { (api.enter_event_mode)(c) },
            Me::Terminated => unsafe { (api.reset)(c) },
        };
        assert_eq!(next, OK, "next legal call after {st:?}");
        unsafe { (api.free_instance)(c) };
    }
    assert!(checked >= 40, "only {checked} forbidden calls checked");
}

/// The plant and the controller offer Model Exchange; every FMU refuses the Model Exchange
/// functions on a Co-Simulation instance, and the others refuse to be instantiated for Model
/// Exchange.
#[test]
fn model_exchange_is_the_plants_and_the_controllers_and_refused_elsewhere() {
    for id in IDS {
        let api = Api::of(id);
        let log = Log::default();
        let cb = log.callbacks();
        let me = api.new_instance_of(0, c"me", &cb, true);
        let offers = description(id).model_exchange.is_some();
        assert_eq!(!me.is_null(), offers, "{id}");
        assert_eq!(
            offers,
            ["wmr_plant", "wmr_controller"].contains(&id),
            "{id}"
        );
        if me.is_null() {
            let lines = log.take();
            assert!(
                lines
                    .iter()
                    .any(|l| l.contains("supports only fmi2CoSimulation")),
                "{id}: {lines:?}"
            );
        } else {
            unsafe { (api.free_instance)(me) };
        }
        let c = instance_in(&api, &log, St::StepComplete);
        for (f, call) in calls() {
            if f.interface() != Some(Interface::ModelExchange) {
                continue;
            }
            assert_eq!(call(&api, c, 0), ERROR, "{id}: {f:?}");
            let lines = log.take();
            assert!(
                lines.iter().any(|l| l.contains("a Model Exchange function, and this instance was instantiated for Co-Simulation")),
                "{id}: {f:?}: {lines:?}"
            );
        }
        unsafe { (api.free_instance)(c) };
    }
}

/// Bad vectors and values are refused with the reason, and change nothing.
#[test]
fn bad_vectors_and_values_are_refused_and_change_nothing() {
    let api = Api::of("wmr_plant");
    let log = Log::default();
    let c = me2_in(&api, &log, Me::ContinuousTimeMode);
    let before = api.serialized(c).unwrap();
    type Case<'a> = (&'a str, Box<dyn Fn() -> c_int + 'a>);
    let cases: Vec<Case> = vec![
        (
            "nx = 4, and this FMU has 5 continuous states",
            Box::new(|| {
                let x = [0.0; 4];
                unsafe { (api.set_continuous_states)(c, x.as_ptr(), 4) }
            }),
        ),
        (
            "x[3] (`v`) = NaN is not finite",
            Box::new(|| {
                let bad = [0.0, 0.0, 0.0, f64::NAN, 0.0];
                unsafe { (api.set_continuous_states)(c, bad.as_ptr(), 5) }
            }),
        ),
        (
            "exceeds 1e9",
            Box::new(|| {
                let far = [0.0, 0.0, 0.0, 1e12, 0.0];
                unsafe { (api.set_continuous_states)(c, far.as_ptr(), 5) }
            }),
        ),
        (
            "time = inf is not a finite number",
            Box::new(|| unsafe { (api.set_time)(c, f64::INFINITY) }),
        ),
        (
            "the vector is NULL or misaligned",
            Box::new(|| unsafe { (api.get_derivatives)(c, std::ptr::null_mut(), 5) }),
        ),
        (
            "ni = 2, and this FMU has no event indicators",
            Box::new(|| {
                let mut z = [0.0; 2];
                unsafe { (api.get_event_indicators)(c, z.as_mut_ptr(), 2) }
            }),
        ),
        (
            "not a continuous-time input",
            Box::new(|| api.set(c, &[plant_vr("c_v")], &[1.0])),
        ),
        (
            "cannot be set",
            Box::new(|| api.set(c, &[plant_vr("der(x)")], &[1.0])),
        ),
    ];
    for (want, call) in &cases {
        assert_eq!(call(), ERROR, "{want}");
        let lines = log.take();
        assert!(lines.iter().any(|l| l.contains(want)), "{want}: {lines:?}");
        assert_eq!(api.serialized(c).unwrap(), before, "{want}");
    }
    let mut x = [0.0; 5];
    assert_eq!(
        unsafe { (api.get_continuous_states)(c, x.as_mut_ptr(), 5) },
        OK
    );
    // Voltages so large that eq. (4) overflows: the derivatives are refused, not handed on.
    let u = [plant_vr("u1"), plant_vr("u2")];
    assert_eq!(api.set(c, &u, &[f64::MAX, f64::MAX]), OK);
    let mut dx = [0.0; 5];
    assert_eq!(
        unsafe { (api.get_derivatives)(c, dx.as_mut_ptr(), 5) },
        ERROR
    );
    let lines = log.take();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("`der(v)` = inf is not finite")),
        "{lines:?}"
    );
    assert_eq!(x, [0.1, 0.2, 0.0, 0.0, 0.0]);
    unsafe { (api.free_instance)(c) };
}

/// An FMU state serialised by a Co-Simulation instance in StepComplete is refused by a Model
/// Exchange instance (a state it does not have), which stays as it was.
#[test]
fn a_co_simulation_state_is_refused_by_a_model_exchange_instance() {
    let api = Api::of("wmr_plant");
    let log = Log::default();
    let cs = instance_in(&api, &log, St::StepComplete);
    let bytes = api.serialized(cs).unwrap();
    let me = me2_in(&api, &log, Me::ContinuousTimeMode);
    let before = api.serialized(me).unwrap();
    let mut state = std::ptr::null_mut();
    let read =
        unsafe { (api.deserialize_fmu_state)(me, bytes.as_ptr().cast(), bytes.len(), &mut state) };
    assert_eq!(read, ERROR);
    let lines = log.take();
    let want = "taken in state StepComplete, which a Model Exchange instance does not have";
    assert!(lines.iter().any(|l| l.contains(want)), "{lines:?}");
    assert_eq!(api.serialized(me).unwrap(), before);
    unsafe {
        (api.free_instance)(me);
        (api.free_instance)(cs);
    }
}

/// The controller's 995 continuous states through the raw ABI: they round trip through an FMU
/// state and its serialised form, a state that is not finite is refused naming it, and the
/// derivatives are the bits fmi2GetReal reads from `der(...)`.
#[test]
fn the_controllers_states_round_trip_and_a_bad_one_is_named() {
    let api = Api::of("wmr_controller");
    let md = description("wmr_controller");
    let nx = md
        .model_structure
        .derivatives
        .as_ref()
        .unwrap()
        .unknowns
        .len();
    assert_eq!(nx, 995);
    let log = Log::default();
    let c = me2_in(&api, &log, Me::ContinuousTimeMode);
    let (mut x, mut dx) = (vec![0.0; nx], vec![0.0; nx]);
    assert_eq!(
        unsafe { (api.get_continuous_states)(c, x.as_mut_ptr(), nx) },
        OK
    );
    let mut saved = std::ptr::null_mut();
    assert_eq!(api.get_state(c, &mut saved), OK);
    let moved: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * i as f64)
        .collect();
    assert_eq!(
        unsafe { (api.set_continuous_states)(c, moved.as_ptr(), nx) },
        OK
    );
    let bytes = api.serialized(c).unwrap();
    assert_eq!(api.set_state(c, saved), OK);
    let mut back = vec![0.0; nx];
    assert_eq!(
        unsafe { (api.get_continuous_states)(c, back.as_mut_ptr(), nx) },
        OK
    );
    assert_eq!(back, x, "fmi2SetFMUstate brings the states back");
    let mut restored = std::ptr::null_mut();
    let read = unsafe {
        (api.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut restored)
    };
    assert_eq!(read, OK);
    assert_eq!(api.set_state(c, restored), OK);
    assert_eq!(
        unsafe { (api.get_continuous_states)(c, back.as_mut_ptr(), nx) },
        OK
    );
    assert_eq!(back, moved, "the serialised state holds the moved states");
    // The derivatives, and the same bits through fmi2GetReal of der(...).
    assert_eq!(unsafe { (api.get_derivatives)(c, dx.as_mut_ptr(), nx) }, OK);
    let ders: Vec<Vr> = md
        .model_structure
        .derivatives
        .as_ref()
        .unwrap()
        .unknowns
        .iter()
        .map(|u| md.model_variables.variables[u.index as usize - 1].value_reference)
        .collect();
    let (status, read) = api.get_reals(c, &ders);
    assert_eq!((status, read), (OK, dx.clone()));
    let mut bad = moved.clone();
    bad[500] = f64::NAN;
    log.take();
    assert_eq!(
        unsafe { (api.set_continuous_states)(c, bad.as_ptr(), nx) },
        ERROR
    );
    let lines = log.take();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("x[500] (`fuzzy.theta1[478]`) = NaN is not finite")),
        "{lines:?}"
    );
    assert_eq!(
        unsafe { (api.get_continuous_states)(c, back.as_mut_ptr(), nx) },
        OK
    );
    assert_eq!(back, moved, "a refused vector changes nothing");
    for mut s in [saved, restored] {
        assert_eq!(api.free_state(c, &mut s), OK);
    }
    unsafe { (api.free_instance)(c) };
}

/// An FMU state serialised in Continuous-Time Mode, after the solver moved the states and the
/// time, brings back exactly that instance: the same bytes, states, derivatives and mode.
#[test]
fn a_serialised_model_exchange_state_round_trips() {
    let api = Api::of("wmr_plant");
    let log = Log::default();
    let c = me2_in(&api, &log, Me::ContinuousTimeMode);
    let u = [plant_vr("u1"), plant_vr("u2")];
    assert_eq!(api.set(c, &u, &[3.0, 2.0]), OK);
    let x = [1.0, 2.0, 0.5, 0.4, 0.1];
    unsafe {
        assert_eq!((api.set_time)(c, 1.5), OK);
        assert_eq!((api.set_continuous_states)(c, x.as_ptr(), 5), OK);
    }
    let derivatives = |c: Comp| {
        let mut dx = [0.0; 5];
        assert_eq!(unsafe { (api.get_derivatives)(c, dx.as_mut_ptr(), 5) }, OK);
        dx
    };
    let (bytes, dx) = (api.serialized(c).unwrap(), derivatives(c));
    // Move on, then come back through the bytes.
    let y = [9.0, 9.0, 9.0, 9.0, 9.0];
    unsafe {
        assert_eq!((api.set_time)(c, 3.0), OK);
        assert_eq!((api.set_continuous_states)(c, y.as_ptr(), 5), OK);
        assert_eq!((api.enter_event_mode)(c), OK);
    }
    let mut state = std::ptr::null_mut();
    unsafe {
        let read = (api.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut state);
        assert_eq!(read, OK, "{:?}", log.take());
        assert_eq!((api.set_fmu_state)(c, state), OK);
        assert_eq!((api.free_fmu_state)(c, &mut state), OK);
    }
    assert_eq!(api.serialized(c).unwrap(), bytes);
    assert_eq!(derivatives(c), dx);
    let mut back = [0.0; 5];
    assert_eq!(
        unsafe { (api.get_continuous_states)(c, back.as_mut_ptr(), 5) },
        OK
    );
    assert_eq!(back, x);
    // Back in Continuous-Time Mode: the solver's calls are allowed again.
    assert_eq!(unsafe { (api.set_continuous_states)(c, x.as_ptr(), 5) }, OK);
    unsafe { (api.free_instance)(c) };
}
