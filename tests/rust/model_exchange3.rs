//! FMI 3.0 Model Exchange through the raw C ABI of the built FMI 3.0 archives: the table's FMI
//! 3.0 column of the Model Exchange rows against the FMI 3.0 text, every function in every state
//! of a Model Exchange instance where FMI 3.0 forbids it (fmi3Error, then Terminated, and the FMU
//! state saved before restores to the byte), what FMI 3.0 says differently from FMI 2.0 (no
//! fmi3SetTime in Event Mode or back past the last event, fmi3Discard for rejected states,
//! continuous states set with fmi3SetFloat64, the counts), bad vectors and pointers, the same
//! derivatives as the FMI 2.0 build, and FMU states. Random call sequences are in
//! tests/rust/model_exchange3_sequences.rs.
use std::ffi::c_int;

use fmu_core::{FmiState, Function, Interface, states::Version};
use wmr_fmu_tests::abi::Abi;
use wmr_fmu_tests::me::{CALLED, Me, allowed, call, count, me3_in, nx, update, vector};
use wmr_fmu_tests::raw::Api;
use wmr_fmu_tests::raw3::{Api3, DISCARD, ERROR, Log3, OK};
use wmr_fmu_tests::{IDS, description, vr};

/// A call and the words its refusal must log.
type Case<'a> = (&'static str, Box<dyn Fn() -> c_int + 'a>);

/// Spot checks of the FMI 3.0 column against FMI 3.0 sections 2.3 and 3.2.1, where it differs
/// from FMI 2.0's.
#[test]
fn the_fmi3_model_exchange_rows_say_what_fmi3_says() {
    use Me::*;
    assert_eq!(
        allowed(Version::Fmi3, Function::SetTime),
        [ContinuousTimeMode]
    );
    assert_eq!(
        allowed(Version::Fmi3, Function::EnterEventMode),
        [ContinuousTimeMode]
    );
    assert_eq!(
        Function::SetTime.allowed_in(Version::Fmi2),
        [FmiState::EventMode, FmiState::ContinuousTimeMode]
    );
    assert_eq!(
        allowed(Version::Fmi3, Function::GetDerivatives),
        [
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated
        ]
    );
    assert_eq!(
        allowed(Version::Fmi3, Function::GetNominalsOfContinuousStates),
        [
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated
        ]
    );
    assert_eq!(
        allowed(Version::Fmi3, Function::GetNumberOfContinuousStates),
        [Instantiated, EventMode]
    );
    assert_eq!(
        allowed(Version::Fmi3, Function::NewDiscreteStates),
        [EventMode]
    );
    assert_eq!(
        allowed(Version::Fmi3, Function::Terminate),
        [EventMode, ContinuousTimeMode]
    );
    let mut set = allowed(Version::Fmi3, Function::SetReal);
    set.sort();
    assert_eq!(
        set,
        [
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode
        ]
    );
    assert!(allowed(Version::Fmi3, Function::DoStep).is_empty());
    assert_eq!(
        Function::NewDiscreteStates.name_in(Version::Fmi3),
        "fmi3UpdateDiscreteStates"
    );
    assert_eq!(
        Function::GetDerivatives.name_in(Version::Fmi3),
        "fmi3GetContinuousStateDerivatives"
    );
}

/// Every called function in every state of a Model Exchange instance of the plant and the
/// controller where FMI 3.0 forbids it: fmi3Error, a log line naming it and the state, the
/// instance in Terminated with nothing else changed, and the saved state restores it.
#[test]
fn forbidden_calls_are_refused_in_every_fmi3_model_exchange_state() {
    for id in ["wmr_plant", "wmr_controller"] {
        let api = Api3::of(id);
        let input = wmr_fmu_tests::settable_real(id).0;
        let n = nx(id);
        let log = Log3::default();
        let mut checked = 0;
        for st in Me::ALL {
            let c = me3_in(&api, &log, st);
            let before = api.serialized(c).expect("fmi3GetFMUState in every state");
            for f in CALLED {
                if allowed(Version::Fmi3, f).contains(&st) {
                    continue;
                }
                assert_eq!(call(&api, c, f, input, n), ERROR, "{id}: {f:?} in {st:?}");
                checked += 1;
                let lines = log.take();
                let name = f.name_in(Version::Fmi3);
                let want = match f.interface() {
                    Some(Interface::CoSimulation) => {
                        format!("{name}: illegal call: a Co-Simulation function")
                    }
                    _ => format!(
                        "{name}: illegal call sequence: not allowed in state {}",
                        st.name()
                    ),
                };
                assert!(
                    lines.iter().any(|l| l.contains(&want)),
                    "{id}: {f:?} in {st:?}: {lines:?}"
                );
                let after = api.serialized(c).unwrap();
                let (code, rest) = wmr_fmu_tests::abi::split_state(&after);
                assert_eq!(
                    code,
                    FmiState::Terminated.code() as u32,
                    "{id}: {f:?} in {st:?}"
                );
                assert_eq!(
                    rest,
                    wmr_fmu_tests::abi::split_state(&before).1,
                    "{id}: {f:?} in {st:?} changed a value"
                );
                api.restore(c, &before);
            }
            unsafe { (api.free_instance)(c) };
        }
        assert!(
            checked >= 50,
            "{id}: only {checked} forbidden calls checked"
        );
    }
}

/// A Co-Simulation instance refuses the Model Exchange functions by what they are; only the
/// plant and the controller can be instantiated for Model Exchange.
#[test]
fn model_exchange_is_the_plants_and_the_controllers_in_fmi3_too() {
    for id in IDS {
        let api = Api3::of(id);
        let log = Log3::default();
        let me = api.new_me_instance(c"me3", &log);
        let lines = log.take();
        if id == "wmr_plant" || id == "wmr_controller" {
            assert!(!me.is_null(), "{id}: {lines:?}");
            assert_eq!(
                count(&api, me, Function::GetNumberOfContinuousStates),
                (OK, nx(id))
            );
            assert_eq!(
                count(&api, me, Function::GetNumberOfEventIndicators),
                (OK, 0)
            );
            unsafe { (api.free_instance)(me) };
        } else {
            assert!(me.is_null(), "{id}");
            assert!(
                lines
                    .iter()
                    .any(|l| l.contains("fmi3InstantiateModelExchange")
                        && (l.contains("provides Co-Simulation only")
                            || id == "wmr_baseline"
                                && l.contains(
                                    "provides Co-Simulation and Scheduled Execution only"
                                ))),
                "{id}: {lines:?}"
            );
        }
        let cs = api.instance_in(&log, wmr_fmu_tests::raw3::St3::StepMode);
        let before = api.serialized(cs).unwrap();
        for f in [
            Function::SetTime,
            Function::GetNumberOfContinuousStates,
            Function::EnterContinuousTimeMode,
        ] {
            assert_eq!(call(&api, cs, f, 0, 0), ERROR, "{id}: {f:?}");
            let lines = log.take();
            assert!(
                lines.iter().any(|l| l.contains("illegal call: a Model Exchange function, and this instance was instantiated for Co-Simulation")),
                "{id}: {f:?}: {lines:?}"
            );
            api.restore(cs, &before);
        }
        unsafe { (api.free_instance)(cs) };
    }
}

/// In Continuous-Time Mode: the event iteration's results, fmi3SetFloat64 of continuous states,
/// fmi3Discard for states the model rejects, and bad vectors, counts and pointers refused
/// naming what is wrong.
#[test]
fn fmi3_states_values_and_pointers_in_continuous_time_mode() {
    let api = Api3::of("wmr_plant");
    let md = description("wmr_plant");
    let log = Log3::default();
    let c = me3_in(&api, &log, Me::EventMode);
    assert_eq!(update(&api, c), (OK, [false; 5], 0.0));
    assert_eq!(unsafe { (api.enter_continuous_time_mode)(c) }, OK);
    let (x, v, u1) = (vr(&md, "x"), vr(&md, "v"), vr(&md, "u1"));
    // fmi3SetFloat64 of two states and an input together, as the vector would set them.
    assert_eq!(api.set(c, &[v, u1, x], &[0.5, 3.0, 0.25]), OK);
    assert_eq!(
        vector(&api, c, Function::GetContinuousStates, 5),
        (OK, vec![0.25, 0.2, 0.0, 0.5, 0.0])
    );
    assert_eq!(api.get(c, &[x, v, u1]), (OK, vec![0.25, 0.5, 3.0]));
    let (s, dx) = vector(&api, c, Function::GetDerivatives, 5);
    assert_eq!(s, OK);
    assert_eq!(dx[0], 0.5, "eq. (1) at phi = 0, omega = 0: x' = v");
    let good = api.serialized(c).unwrap();
    // Rejected by the model: fmi3Discard, nothing changed, still in Continuous-Time Mode.
    assert_eq!(api.set(c, &[u1, x], &[1.0, 2e9]), DISCARD);
    let far = [2e9, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        unsafe { (api.set_continuous_states)(c, far.as_ptr(), 5) },
        DISCARD
    );
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("fmi3SetContinuousStates: the states are refused"))
    );
    assert_eq!(
        api.serialized(c).unwrap(),
        good,
        "a discarded call changed the instance"
    );
    // Bad input: fmi3Error naming it, then Terminated (restored each time).
    let nan = [0.0, f64::NAN, 0.0, 0.0, 0.0];
    let mut sink = [0.0; 5];
    let sink = sink.as_mut_ptr();
    let mut flag = false;
    let flag: *mut bool = &mut flag;
    let cases: Vec<Case> = vec![
        (
            "nContinuousStates = 4, and this FMU has 5 continuous states",
            Box::new(|| unsafe { (api.set_continuous_states)(c, nan.as_ptr(), 4) }),
        ),
        (
            "x[1] (`y`) = NaN is not finite",
            Box::new(|| unsafe { (api.set_continuous_states)(c, nan.as_ptr(), 5) }),
        ),
        (
            "`x` = NaN is not a finite number",
            Box::new(|| api.set(c, &[x], &[f64::NAN])),
        ),
        (
            "the state vector is NULL or misaligned",
            Box::new(|| unsafe { (api.set_continuous_states)(c, std::ptr::null(), 5) }),
        ),
        (
            "the vector is NULL or misaligned",
            Box::new(|| unsafe {
                (api.get_continuous_state_derivatives)(c, std::ptr::null_mut(), 5)
            }),
        ),
        (
            "nEventIndicators = 1, and this FMU has no event indicators",
            Box::new(|| unsafe { (api.get_event_indicators)(c, sink, 1) }),
        ),
        (
            "enterEventMode or terminateSimulation is NULL",
            Box::new(|| unsafe {
                (api.completed_integrator_step)(c, true, std::ptr::null_mut(), flag)
            }),
        ),
        (
            "time = inf is not a finite number",
            Box::new(|| unsafe { (api.set_time)(c, f64::INFINITY) }),
        ),
        (
            "`c_v` is not a continuous-time input: in ContinuousTimeMode only those and continuous states can be set (FMI 3.0 section 3.2.1)",
            Box::new(|| api.set(c, &[vr(&md, "c_v")], &[1.0])),
        ),
    ];
    for (want, f) in cases {
        assert_eq!(f(), ERROR, "{want}");
        let lines = log.take();
        assert!(lines.iter().any(|l| l.contains(want)), "{want}: {lines:?}");
        api.restore(c, &good);
    }
    // In Event Mode the counts and the iteration answer; NULL or misaligned results are refused
    // (and not written through).
    assert_eq!(unsafe { (api.enter_event_mode)(c) }, OK);
    assert_eq!(
        count(&api, c, Function::GetNumberOfContinuousStates),
        (OK, 5)
    );
    let in_event_mode = api.serialized(c).unwrap();
    let mut bytes = [0xAAu8; 16];
    let misaligned = bytes.as_mut_ptr().wrapping_add(1) as *mut usize;
    for n in [std::ptr::null_mut(), misaligned] {
        assert_eq!(
            unsafe { (api.get_number_of_continuous_states)(c, n) },
            ERROR
        );
        assert!(
            log.take()
                .iter()
                .any(|l| l.contains("the count is NULL or misaligned")),
        );
        api.restore(c, &in_event_mode);
    }
    assert_eq!(bytes, [0xAA; 16], "a misaligned result was written through");
    let mut next = [0.0f64; 2];
    let next = (next.as_mut_ptr() as *mut u8).wrapping_add(3) as *mut f64;
    let mut flags = [true; 5];
    let [a, b, d, e, f] = &mut flags;
    assert_eq!(
        unsafe { (api.update_discrete_states)(c, a, b, d, e, f, next) },
        ERROR
    );
    assert_eq!(
        flags, [true; 5],
        "results written although the call was refused"
    );
    unsafe { (api.free_instance)(c) };
}

/// fmi3SetTime goes back no further than FMI 3.0 section 3.2.1 allows: the start time, the
/// second-last completed integrator step, the last event. FMI 2.0's build states no bound.
#[test]
fn fmi3_set_time_does_not_go_back_past_the_second_last_step_or_the_last_event() {
    let api = Api3::of("wmr_plant");
    let log = Log3::default();
    let c = api.new_me_instance(c"me3", &log);
    assert_eq!(
        unsafe { (api.enter_initialization_mode)(c, false, 0.0, 1.0, false, 0.0) },
        OK
    );
    assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    assert_eq!(unsafe { (api.enter_continuous_time_mode)(c) }, OK);
    let set_time = |t: f64| unsafe { (api.set_time)(c, t) };
    let completed = || {
        let (mut e, mut t) = (true, true);
        assert_eq!(
            unsafe { (api.completed_integrator_step)(c, false, &mut e, &mut t) },
            OK
        );
        assert!(!e && !t);
    };
    let refused = |t: f64, bound: &str| {
        let before = api.serialized(c).unwrap();
        assert_eq!(set_time(t), ERROR, "{t}");
        let lines = log.take();
        assert!(
            lines
                .iter()
                .any(|l| l.contains(&format!("time = {t} is before {bound},"))),
            "{t}: {lines:?}"
        );
        api.restore(c, &before);
    };
    refused(0.5, "1");
    for t in [1.2, 1.4] {
        assert_eq!(set_time(t), OK);
        completed();
    }
    assert_eq!(set_time(1.2), OK, "back to the second-last completed step");
    refused(1.1, "1.2");
    assert_eq!(set_time(1.6), OK);
    completed();
    refused(1.3, "1.4");
    let before_event = api.serialized(c).unwrap();
    assert_eq!(unsafe { (api.enter_event_mode)(c) }, OK);
    assert_eq!(unsafe { (api.enter_continuous_time_mode)(c) }, OK);
    refused(1.5, "1.6");
    // An FMU state carries the bound: restored to before the event, the instance may go back
    // as far as it could then.
    api.restore(c, &before_event);
    assert_eq!(set_time(1.5), OK);
    unsafe { (api.free_instance)(c) };
    let fmi2 = Api::of("wmr_plant");
    let log2 = wmr_fmu_tests::raw::Log::default();
    let cb = log2.callbacks();
    let c2 = fmi2.new_instance_of(0, c"me2", &cb, false);
    fmi2.enter_init(c2);
    assert_eq!(unsafe { (fmi2.exit_initialization_mode)(c2) }, OK);
    assert_eq!(unsafe { (fmi2.enter_continuous_time_mode)(c2) }, OK);
    assert_eq!(unsafe { (fmi2.set_time)(c2, 1.0) }, OK);
    assert_eq!(unsafe { (fmi2.enter_event_mode)(c2) }, OK);
    assert_eq!(
        unsafe { (fmi2.set_time)(c2, 0.5) },
        OK,
        "FMI 2.0: fmi2SetTime in eventMode, back in time"
    );
    unsafe { (fmi2.free_instance)(c2) };
}

/// One core under both versions: the controller's FMI 3.0 and FMI 2.0 Model Exchange instances
/// give the same derivatives, to the bit, for the same time, states and pose; an FMU state
/// serialised in Continuous-Time Mode brings the instance back whole.
#[test]
fn the_fmi3_controller_is_the_fmi2_controller_and_its_state_round_trips() {
    let id = "wmr_controller";
    let md = description(id);
    let n = nx(id);
    let (api3, api2) = (Api3::of(id), Api::of(id));
    let log3 = Log3::default();
    let log2 = wmr_fmu_tests::raw::Log::default();
    let cb = log2.callbacks();
    let c3 = me3_in(&api3, &log3, Me::EventMode);
    let c2 = api2.new_instance_of(0, c"me2", &cb, false);
    api2.enter_init(c2);
    assert_eq!(unsafe { (api2.exit_initialization_mode)(c2) }, OK);
    assert_eq!(unsafe { (api3.enter_continuous_time_mode)(c3) }, OK);
    assert_eq!(unsafe { (api2.enter_continuous_time_mode)(c2) }, OK);
    let (s, mut x) = vector(&api3, c3, Function::GetContinuousStates, n);
    assert_eq!(s, OK);
    for (k, xk) in x.iter_mut().enumerate() {
        *xk += 1e-3 * ((k * 37 % 11) as f64 - 5.0);
    }
    let pose = ["x", "y", "phi"].map(|v| vr(&md, v));
    let mut dx2 = vec![0.0; n];
    assert_eq!(unsafe { (api3.set_time)(c3, 0.25) }, OK);
    assert_eq!(
        unsafe { (api3.set_continuous_states)(c3, x.as_ptr(), n) },
        OK
    );
    assert_eq!(api3.set(c3, &pose, &[0.12, 0.18, 0.05]), OK);
    assert_eq!(unsafe { (api2.set_time)(c2, 0.25) }, OK);
    assert_eq!(
        unsafe { (api2.set_continuous_states)(c2, x.as_ptr(), n) },
        OK
    );
    assert_eq!(api2.set(c2, &pose, &[0.12, 0.18, 0.05]), OK);
    assert_eq!(
        unsafe { (api2.get_derivatives)(c2, dx2.as_mut_ptr(), n) },
        OK
    );
    let (s, dx3) = vector(&api3, c3, Function::GetDerivatives, n);
    assert_eq!(s, OK);
    assert_eq!(dx3, dx2, "the FMI 3.0 and FMI 2.0 derivatives differ");
    assert!(dx3.iter().any(|d| *d != 0.0));
    // Serialised in Continuous-Time Mode and loaded into a fresh instance in Instantiated.
    let bytes = api3.serialized(c3).unwrap();
    let fresh = me3_in(&api3, &log3, Me::Instantiated);
    api3.restore(fresh, &bytes);
    assert_eq!(api3.serialized(fresh).unwrap(), bytes);
    assert_eq!(vector(&api3, fresh, Function::GetDerivatives, n), (OK, dx3));
    assert_eq!(
        vector(&api3, fresh, Function::GetContinuousStates, n),
        (OK, x)
    );
    // A Co-Simulation instance has no Continuous-Time Mode: it refuses the buffer.
    let cs = api3.instance_in(&log3, wmr_fmu_tests::raw3::St3::Instantiated);
    let mut st = std::ptr::null_mut();
    let status = unsafe { (api3.deserialize_fmu_state)(cs, bytes.as_ptr(), bytes.len(), &mut st) };
    assert_eq!(status, ERROR);
    assert!(
        log3.take()
            .iter()
            .any(|l| l.contains("which a Co-Simulation instance does not have"))
    );
    for c in [c3, fresh, cs] {
        unsafe { (api3.free_instance)(c) };
    }
    unsafe { (api2.free_instance)(c2) };
}
