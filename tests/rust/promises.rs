//! What docs/tools.md promises about the built FMUs and no other test holds them to, through the
//! raw C ABI: the long-step warning, the stability limit at its exact boundary for each of its
//! branches, the plant's sub-step bound, the physical rules refused at initialisation with the
//! parameter's name, fmi2SetDebugLogging's filter, and pointers from another model or already
//! freed.
use std::ffi::c_char;

use wmr_fmu_tests::raw::{Api, Comp, DISCARD, ERROR, Log, OK, State, WARNING};
use wmr_fmu_tests::{description, vr};

/// An instance of `id` with the Real parameters `params` (and Integer `ints`) set, initialised.
fn running(api: &Api, id: &str, log: &Log, params: &[(&str, f64)], ints: &[(&str, i32)]) -> Comp {
    let md = description(id);
    let cb = log.callbacks();
    let c = api.new_instance(c"promise", &cb, false);
    assert!(!c.is_null());
    for (n, v) in params {
        assert_eq!(api.set(c, &[vr(&md, n)], &[*v]), OK, "{n}");
    }
    for (n, v) in ints {
        assert_eq!(api.set_int(c, &[vr(&md, n)], &[*v]), OK, "{n}");
    }
    api.enter_init(c);
    assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    log.take();
    c
}

fn last_successful_time(api: &Api, c: Comp) -> f64 {
    let mut t = f64::NAN;
    assert_eq!(unsafe { (api.get_real_status)(c, 2, &mut t) }, OK);
    t
}

#[test]
fn steps_longer_than_5_ms_warn_once() {
    let api = Api::of("wmr_controller");
    let log = Log::default();
    let c = running(&api, "wmr_controller", &log, &[], &[]);
    assert_eq!(api.step(c, 0.0, 5e-3), OK, "5 ms itself is not long");
    assert_eq!(api.step(c, 5e-3, 6e-3), WARNING);
    let lines = log.take();
    assert!(
        lines.iter().any(
            |l| l.starts_with("1: fmi2DoStep: communicationStepSize = 0.006 s exceeds 0.005 s")
        ),
        "{lines:?}"
    );
    assert_eq!(api.step(c, 11e-3, 6e-3), OK, "the warning comes once");
    assert!(log.take().is_empty());
    unsafe { (api.free_instance)(c) };
}

/// For each branch of the limit min(2 alpha_i, 2 / l1, 2 hgo_eps): just below it the step is
/// taken, at it and just above it is not (fmi2Discard, time unchanged), and a shorter step
/// follows.
#[test]
fn the_stability_limit_is_refused_exactly_at_its_boundary_in_each_branch() {
    let api = Api::of("wmr_controller");
    let log = Log::default();
    type Case<'a> = (&'a str, f64, &'a [(&'a str, f64)], &'a [(&'a str, i32)]);
    let cases: [Case; 4] = [
        ("2 alpha1", 2.0 * 0.01, &[], &[]),
        ("2 alpha2", 2.0 * 0.004, &[("alpha2", 0.004)], &[]),
        ("2 / l1", 2.0 / 400.0, &[("l1", 400.0)], &[]),
        (
            "2 hgo_eps",
            2.0 * 0.003,
            &[("hgo_eps", 0.003)],
            &[("observer", 2)],
        ),
    ];
    for (branch, limit, params, ints) in cases {
        let c = running(&api, "wmr_controller", &log, params, ints);
        let below = limit * (1.0 - 1e-9);
        let s = api.step(c, 0.0, below);
        assert!(s == OK || s == WARNING, "{branch}: just below {limit}: {s}");
        let t = below;
        for h in [limit, limit * (1.0 + 1e-9)] {
            assert_eq!(api.step(c, t, h), DISCARD, "{branch}: h = {h}");
            let lines = log.take();
            assert!(
                lines.iter().any(|l| l.contains("stability limit")),
                "{branch}: {lines:?}"
            );
            assert_eq!(last_successful_time(&api, c), t, "{branch}");
        }
        assert_eq!(
            api.step(c, t, 1e-3),
            OK,
            "{branch}: a shorter step after the refusal"
        );
        unsafe { (api.free_instance)(c) };
    }
}

#[test]
fn the_plant_refuses_a_step_of_more_than_a_million_sub_steps_and_goes_on() {
    let api = Api::of("wmr_plant");
    let log = Log::default();
    let c = running(&api, "wmr_plant", &log, &[("internal_step", 1e-6)], &[]);
    assert_eq!(
        api.step(c, 0.0, 1.0),
        OK,
        "exactly 1,000,000 sub-steps are allowed"
    );
    assert_eq!(api.step(c, 1.0, 2.0), DISCARD, "2,000,000 are not");
    let lines = log.take();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("more than 1000000 RK4 sub-steps of internal_step = 1e-6 s")),
        "{lines:?}"
    );
    assert_eq!(last_successful_time(&api, c), 1.0);
    assert_eq!(api.step(c, 1.0, 1e-3), OK);
    unsafe { (api.free_instance)(c) };
}

/// Rules no declared range can express, refused at fmi2ExitInitializationMode with the
/// parameter's name; the instance stays in initialisation mode and a fixed value goes through.
#[test]
fn physical_rules_are_refused_at_initialisation_naming_the_parameter() {
    let cases: [(&str, &str, f64, f64, &str); 6] = [
        ("wmr_plant", "I", 2.0, 19.455, "`I` = 2: must exceed m*d^2"),
        (
            "wmr_plant",
            "d",
            0.9,
            0.3,
            "`I` = 19.455: must exceed m*d^2",
        ),
        (
            "wmr_controller",
            "I",
            2.0,
            19.455,
            "`I` = 2: must exceed m*d^2",
        ),
        (
            "wmr_controller",
            "gamma1",
            1.0,
            0.8,
            "`gamma1` = 1: must satisfy 0 < value < 1",
        ),
        (
            "wmr_controller",
            "rho",
            1.0,
            0.3,
            "`rho` = 1: must satisfy 0 < value < 1",
        ),
        (
            "wmr_controller",
            "l2",
            0.5,
            50.0,
            "`l2` = 0.5: must be > 1/2 (Theorem 1)",
        ),
    ];
    for (id, name, bad, good, want) in cases {
        let api = Api::of(id);
        let md = description(id);
        let log = Log::default();
        let cb = log.callbacks();
        let c = api.new_instance(c"rules", &cb, false);
        assert_eq!(
            api.set(c, &[vr(&md, name)], &[bad]),
            OK,
            "{id}.{name} is inside its range"
        );
        api.enter_init(c);
        // Reading an output in initialisation mode checks the rules too, and says so.
        let output = vr(&md, if id == "wmr_plant" { "x" } else { "u1" });
        assert_eq!(api.get(c, &[output]).0, ERROR, "{id}.{name}");
        let lines = log.take();
        assert!(
            lines.iter().any(|l| l.starts_with(
                "3: fmi2GetReal: the outputs cannot be calculated in initialisation mode: parameter "
            ) && l.contains(want)
                && l.contains("checked when an output is read here and at fmi2ExitInitializationMode")),
            "{id}.{name}: {lines:?}"
        );
        assert_eq!(
            unsafe { (api.exit_initialization_mode)(c) },
            ERROR,
            "{id}.{name}"
        );
        let lines = log.take();
        assert!(
            lines.iter().any(
                |l| l.starts_with("3: fmi2ExitInitializationMode: parameter ") && l.contains(want)
            ),
            "{id}.{name}: {lines:?}"
        );
        assert_eq!(
            api.set(c, &[vr(&md, name)], &[good]),
            OK,
            "still in initialisation mode"
        );
        assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
        unsafe { (api.free_instance)(c) };
    }
}

/// FMI 2.0's logging, by its text (section 2.1.5): with loggingOn = fmi2False at instantiation
/// the FMU chooses the categories ("which LogCategories the FMU sets is unspecified"): this one
/// keeps the statuses other than fmi2OK, so errors arrive and events do not. After that "logger
/// should only be called for log categories that were enabled": a category switched off by
/// fmi2SetDebugLogging is silent, errors included, and fmi2SetDebugLogging(fmi2False, 0) silences
/// all. An unknown category is refused.
#[test]
fn debug_logging_filters_by_category_errors_included() {
    let api = Api::of("wmr_plant");
    let log = Log::default();
    let cb = log.callbacks();
    let c = api.new_instance(c"logging", &cb, false);
    let set = |on: bool, cats: &[&std::ffi::CStr]| {
        let ptrs: Vec<*const c_char> = cats.iter().map(|c| c.as_ptr()).collect();
        unsafe { (api.set_debug_logging)(c, on as i32, ptrs.len(), ptrs.as_ptr()) }
    };
    let reset = || assert_eq!(unsafe { (api.reset)(c) }, OK);
    let refused = || assert_eq!(api.step(c, 0.0, 1e-3), ERROR);
    reset();
    assert!(
        log.take().is_empty(),
        "logEvents is off with loggingOn = false"
    );
    refused();
    assert!(
        log.take()
            .iter()
            .any(|l| l.starts_with("3: fmi2DoStep: illegal call sequence")),
        "errors arrive with loggingOn = false"
    );
    assert_eq!(set(true, &[c"logEvents"]), OK);
    reset();
    assert!(
        log.take()
            .iter()
            .any(|l| l.starts_with("0: reset to the instantiated state"))
    );
    assert_eq!(set(false, &[c"logEvents", c"logStatusError"]), OK);
    reset();
    refused();
    assert!(
        log.take().is_empty(),
        "logEvents and logStatusError switched off: no event, no error"
    );
    assert_eq!(set(true, &[c"logNonsense"]), ERROR);
    assert!(log.take().is_empty(), "an error with logStatusError off");
    assert_eq!(set(true, &[c"logStatusError"]), OK);
    assert_eq!(set(true, &[c"logNonsense"]), ERROR);
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("unknown log category `logNonsense`"))
    );
    assert_eq!(set(true, &[]), OK, "all categories on");
    reset();
    assert!(!log.take().is_empty());
    assert_eq!(set(false, &[]), OK, "all categories off");
    reset();
    refused();
    assert!(log.take().is_empty(), "fmi2SetDebugLogging(fmi2False, 0)");
    assert_eq!(
        set(true, &[c"logAll"]),
        OK,
        "logAll switches every category on"
    );
    reset();
    refused();
    let lines = log.take();
    assert!(
        lines.iter().any(|l| l.starts_with("0: ")) && lines.iter().any(|l| l.starts_with("3: "))
    );
    unsafe { (api.free_instance)(c) };
}

/// A component or an FMU state of the other model, or one already freed, is refused (the
/// handle's tag), never used.
#[test]
fn pointers_from_the_other_model_or_already_freed_are_refused() {
    let (plant, ctrl) = (Api::of("wmr_plant"), Api::of("wmr_controller"));
    let log = Log::default();
    let p = running(&plant, "wmr_plant", &log, &[], &[]);
    let c = running(&ctrl, "wmr_controller", &log, &[], &[]);
    // The controller's component given to the plant's functions.
    assert_eq!(plant.step(c, 0.0, 1e-3), ERROR);
    assert_eq!(plant.get(c, &[0]).0, ERROR);
    assert_eq!(unsafe { (plant.reset)(c) }, ERROR);
    // A controller state given to the plant.
    let mut cs: State = std::ptr::null_mut();
    assert_eq!(unsafe { (ctrl.get_fmu_state)(c, &mut cs) }, OK);
    assert_eq!(unsafe { (plant.set_fmu_state)(p, cs) }, ERROR);
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("not a state of this model"))
    );
    let mut n = 0usize;
    assert_eq!(
        unsafe { (plant.serialized_fmu_state_size)(p, cs, &mut n) },
        ERROR
    );
    let mut foreign = cs;
    assert_eq!(unsafe { (plant.free_fmu_state)(p, &mut foreign) }, ERROR);
    assert_eq!(unsafe { (ctrl.free_fmu_state)(c, &mut cs) }, OK);
    assert!(cs.is_null(), "fmi2FreeFMUstate sets the state to NULL");
    // A plant state freed, then used: its tag was cleared before the memory went back.
    let mut ps: State = std::ptr::null_mut();
    assert_eq!(unsafe { (plant.get_fmu_state)(p, &mut ps) }, OK);
    let dangling = ps;
    assert_eq!(unsafe { (plant.free_fmu_state)(p, &mut ps) }, OK);
    assert_eq!(unsafe { (plant.set_fmu_state)(p, dangling) }, ERROR);
    // Both instances are unharmed.
    assert_eq!(plant.step(p, 0.0, 1e-3), OK);
    assert_eq!(ctrl.step(c, 0.0, 1e-3), OK);
    unsafe {
        (plant.free_instance)(p);
        (ctrl.free_instance)(c);
    }
}
