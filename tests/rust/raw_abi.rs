//! The raw C ABI through libloading, for what an importer library cannot express: wrong GUID,
//! an fmuType the FMU lacks, NULL callbacks, wrong call order, unknown value references, NaN inputs, NULL
//! arrays. Every rejected call returns fmi2Error, logs a line naming the problem, and changes
//! nothing.
use std::ffi::{CStr, c_char};

use wmr_fmu_tests::raw::{Api, Callbacks, DISCARD, ERROR, Log, OK};
use wmr_fmu_tests::{description, vr};

#[test]
fn hostile_calls_are_refused_with_a_named_reason_and_change_nothing() {
    let fmu = Api::of("wmr_controller");
    let md = description("wmr_controller");
    let log = Log::default();
    let cb = log.callbacks();
    let inst = |name: Option<&CStr>, ty, guid: &CStr, cb: *const Callbacks| unsafe {
        (fmu.instantiate)(
            name.map_or(std::ptr::null(), |n| n.as_ptr()),
            ty,
            guid.as_ptr(),
            c"file:///tmp/".as_ptr(),
            cb,
            0,
            0,
        )
    };

    // fmi2Instantiate: wrong GUID, ModelExchange, NULL/empty name, NULL callbacks, NULL logger.
    assert!(
        inst(
            Some(c"c"),
            1,
            c"{00000000-0000-0000-0000-000000000000}",
            &cb
        )
        .is_null()
    );
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("GUID") && l.contains("does not match"))
    );
    // fmuType = 0 (Model Exchange) of an FMU that has Co-Simulation only: the sensor.
    let sensor = Api::of("wmr_sensor");
    assert!(sensor.new_instance_of(0, c"c", &cb, false).is_null());
    assert!(log.take().iter().any(|l| l.contains("fmuType = 0")));
    assert!(inst(None, 1, &fmu.guid, &cb).is_null());
    assert!(inst(Some(c""), 1, &fmu.guid, &cb).is_null());
    let lines = log.take();
    assert_eq!(lines.len(), 2);
    assert!(lines.iter().all(|l| l.contains("instanceName")));
    assert!(inst(Some(c"c"), 1, &fmu.guid, std::ptr::null()).is_null());
    let no_logger = Callbacks {
        logger: None,
        ..log.callbacks()
    };
    assert!(inst(Some(c"c"), 1, &fmu.guid, &no_logger).is_null());

    let c = fmu.new_instance(c"ctrl", &cb, false);
    assert!(!c.is_null());
    // NULL component.
    assert_eq!(
        unsafe { (fmu.enter_initialization_mode)(std::ptr::null_mut()) },
        ERROR
    );
    // Wrong call order: doStep and exit before initialisation.
    assert_eq!(fmu.step(c, 0.0, 1e-3), ERROR);
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("fmi2DoStep: illegal call sequence") && l.contains("Instantiated"))
    );
    assert_eq!(unsafe { (fmu.exit_initialization_mode)(c) }, ERROR);
    fmu.enter_init(c);
    let pose = [vr(&md, "x"), vr(&md, "y"), vr(&md, "phi")];
    assert_eq!(fmu.set(c, &pose, &[0.1, 0.2, 0.0]), OK);
    assert_eq!(unsafe { (fmu.exit_initialization_mode)(c) }, OK);
    log.take();

    let outs = [vr(&md, "u1"), vr(&md, "u2"), vr(&md, "v_hat")];
    let (s, before) = fmu.get(c, &outs);
    assert_eq!(s, OK);

    // Unknown value reference, NaN input, output set, fixed parameter after init: all refused
    // and nothing changes (the first, valid, element of a rejected call is not applied either).
    assert_eq!(fmu.set(c, &[pose[0], 9999], &[0.5, 1.0]), ERROR);
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("unknown Real value reference 9999"))
    );
    assert_eq!(fmu.set(c, &[pose[0], pose[1]], &[0.5, f64::NAN]), ERROR);
    assert!(log.take().iter().any(|l| l.contains("`y` = NaN")));
    assert_eq!(fmu.set(c, &[outs[0]], &[1.0]), ERROR);
    assert!(log.take().iter().any(|l| l.contains("`u1` is an output")));
    assert_eq!(fmu.set(c, &[vr(&md, "l1")], &[2.0]), ERROR);
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("`l1` is a fixed parameter"))
    );
    assert_eq!(fmu.get(c, &outs), (OK, before.clone()));

    // NULL arrays with n > 0, a non-positive step, a communication point that is not the FMU's time.
    let mut out = [0.0; 2];
    assert_eq!(
        unsafe { (fmu.get_real)(c, std::ptr::null(), 2, out.as_mut_ptr()) },
        ERROR
    );
    assert_eq!(fmu.step(c, 0.0, 0.0), ERROR);
    assert_eq!(fmu.step(c, 0.0, f64::NAN), ERROR);
    assert_eq!(fmu.step(c, 0.5, 1e-3), ERROR);
    assert!(
        log.take()
            .iter()
            .any(|l| l.contains("does not match the FMU's time"))
    );
    // A step at the controller's stability limit is not taken (fmi2Discard, the FMU stays at
    // t = 0 and is not terminated), then normal steps work.
    assert_eq!(fmu.step(c, 0.0, 0.05), DISCARD);
    assert!(log.take().iter().any(|l| l.contains("stability limit")));
    let (mut last, mut terminated) = (-1.0, 1);
    assert_eq!(unsafe { (fmu.get_real_status)(c, 2, &mut last) }, OK);
    assert_eq!(
        unsafe { (fmu.get_boolean_status)(c, 3, &mut terminated) },
        OK
    );
    assert_eq!((last, terminated), (0.0, 0));
    assert_eq!(fmu.get(c, &outs), (OK, before));
    assert_eq!(fmu.step(c, 0.0, 1e-3), OK);
    assert_eq!(unsafe { (fmu.terminate)(c) }, OK);
    assert_eq!(fmu.step(c, 1e-3, 1e-3), ERROR);
    unsafe { (fmu.free_instance)(c) };
}

#[test]
fn every_fmi2_function_is_exported() {
    for id in ["wmr_plant", "wmr_controller"] {
        // Api::of resolves all 34 functions and panics naming any that is missing.
        let fmu = Api::of(id);
        let v: *const c_char = unsafe { (fmu.get_version)() };
        assert_eq!(unsafe { CStr::from_ptr(v) }.to_str().unwrap(), "2.0");
        let p: *const c_char = unsafe { (fmu.get_types_platform)() };
        assert_eq!(unsafe { CStr::from_ptr(p) }.to_str().unwrap(), "default");
    }
}
