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
