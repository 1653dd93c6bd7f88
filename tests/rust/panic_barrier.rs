//! A deliberately injected panic inside doStep (the test-only `panic-injection` feature, built by
//! scripts/test into target/panic-injection/) becomes fmi2Fatal with the panic message logged;
//! the host process survives, the instance refuses everything but fmi2FreeInstance, and a new
//! instance works.
use std::path::PathBuf;

use wmr_fmu_tests::raw::{Api, ERROR, FATAL, Log, OK};
use wmr_fmu_tests::{description, vr};

fn library(id: &str) -> PathBuf {
    let dir = std::env::var_os("WMR_PANIC_LIB_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/panic-injection/debug")
        });
    let p = dir.join(format!("lib{id}.so"));
    assert!(
        p.is_file(),
        "{} is missing: build it with `cargo build --features panic-injection -p fmu-plant -p fmu-controller --target-dir target/panic-injection` (scripts/test does)",
        p.display()
    );
    p
}

#[test]
fn injected_panic_in_do_step_becomes_fatal_and_the_host_survives() {
    for (id, trigger) in [("wmr_plant", "internal_step"), ("wmr_controller", "eta1")] {
        let md = description(id);
        let api = Api::load(&library(id), &md.guid);
        let log = Log::default();
        let cb = log.callbacks();
        let c = api.new_instance(c"victim", &cb, false);
        assert!(!c.is_null());
        assert_eq!(api.set(c, &[vr(&md, trigger)], &[0.123456]), OK);
        api.enter_init(c);
        assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
        assert_eq!(api.step(c, 0.0, 1e-3), FATAL, "{id}");
        let lines = log.take();
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with("4: fmi2DoStep: internal error (panic): injected fault")),
            "{id}: {lines:?}"
        );
        // Fatal: everything but fmi2FreeInstance is refused, with a reason.
        assert_eq!(api.step(c, 0.0, 1e-3), ERROR);
        assert_eq!(unsafe { (api.reset)(c) }, ERROR);
        assert!(log.take().iter().any(|l| l.contains("state Fatal")));
        unsafe { (api.free_instance)(c) };
        // The process and the library are fine: a new instance runs.
        let c = api.new_instance(c"next", &cb, false);
        api.enter_init(c);
        assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
        assert_eq!(api.step(c, 0.0, 1e-3), OK);
        unsafe { (api.free_instance)(c) };
    }
}

static HELD_BY_A_FATAL_INSTANCE: std::sync::Mutex<Vec<usize>> = std::sync::Mutex::new(Vec::new());

/// The barrier is in every entry point, not only fmi2DoStep: a panic in a getter, a setter or
/// a state function is fmi2Fatal with its message, and the host goes on.
#[test]
fn injected_panics_in_getters_setters_and_state_functions_become_fatal() {
    type Case = (&'static str, &'static str, f64, &'static str);
    let cases: [Case; 4] = [
        ("wmr_plant", "internal_step", 0.234567, "fmi2GetReal"),
        ("wmr_plant", "internal_step", 0.345678, "fmi2GetFMUstate"),
        ("wmr_controller", "eta1", 0.234567, "fmi2SetReal"),
        ("wmr_controller", "eta1", 0.345678, "fmi2SetFMUstate"),
    ];
    for (id, trigger, marker, function) in cases {
        let md = description(id);
        let api = Api::load(&library(id), &md.guid);
        let log = Log::default();
        let cb = log.callbacks();
        let c = api.new_instance(c"victim", &cb, false);
        let set = api.set(c, &[vr(&md, trigger)], &[marker]);
        let status = if function == "fmi2SetReal" {
            set
        } else {
            assert_eq!(set, OK);
            api.enter_init(c);
            assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
            let mut s: wmr_fmu_tests::raw::State = std::ptr::null_mut();
            match function {
                "fmi2GetReal" => api.get(c, &[vr(&md, "x")]).0,
                "fmi2GetFMUstate" => unsafe { (api.get_fmu_state)(c, &mut s) },
                _ => unsafe {
                    // fmi2SetFMUstate: get a state (no panic there), then set it. A fatal
                    // instance refuses fmi2FreeFMUstate too, so the state stays allocated; it is
                    // kept reachable for valgrind's leak check (scripts/memcheck).
                    assert_eq!((api.get_fmu_state)(c, &mut s), OK);
                    HELD_BY_A_FATAL_INSTANCE.lock().unwrap().push(s as usize);
                    (api.set_fmu_state)(c, s)
                },
            }
        };
        assert_eq!(status, FATAL, "{id}: {function}");
        let want = format!("4: {function}: internal error (panic): injected fault in {function}");
        assert!(
            log.take().iter().any(|l| l.starts_with(&want)),
            "{id}: {function}"
        );
        assert_eq!(
            api.step(c, 0.0, 1e-3),
            ERROR,
            "{id}: fatal after {function}"
        );
        unsafe { (api.free_instance)(c) };
    }
}
