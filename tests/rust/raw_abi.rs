//! The raw C ABI through libloading, for what an importer library cannot express: wrong GUID,
//! wrong fmuType, NULL callbacks, wrong call order, unknown value references, NaN inputs, NULL
//! arrays. Every rejected call returns fmi2Error, logs a line naming the problem, and changes
//! nothing.
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::sync::Mutex;

use libloading::{Library, Symbol};
use wmr_fmu_tests::{description, extract_library, vr};

type Comp = *mut c_void;
type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

#[repr(C)]
struct Callbacks {
    logger: Option<Logger>,
    alloc: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    env: *mut c_void,
}

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// A logger that records the message. The FMU always calls its logger as
/// `logger(env, name, status, category, "%s", message)`; stable Rust cannot define a C-variadic
/// function, so this one takes the single variadic argument as a sixth fixed argument, which the
/// x86-64 System V ABI passes in the same register (this test is linux64-only, as the FMUs are).
unsafe extern "C" fn logger_fixed(
    _env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _cat: *const c_char,
    fmt: *const c_char,
    msg: *const c_char,
) {
    let fmt = unsafe { CStr::from_ptr(fmt) }
        .to_string_lossy()
        .into_owned();
    assert_eq!(fmt, "%s", "the FMU must never pass a message as the format");
    let msg = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    LOG.lock().unwrap().push(format!("{status}: {msg}"));
}

fn logger() -> Logger {
    type Fixed = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    unsafe { std::mem::transmute::<Fixed, Logger>(logger_fixed) }
}

fn take_log() -> Vec<String> {
    std::mem::take(&mut *LOG.lock().unwrap())
}

struct Fmu {
    lib: Library,
    guid: CString,
    _dir: std::path::PathBuf,
}

const OK: c_int = 0;
const ERROR: c_int = 3;

impl Fmu {
    fn load(id: &str) -> Self {
        let (dir, path) = extract_library(id);
        let lib = unsafe { Library::new(&path) }.unwrap();
        let guid = CString::new(description(id).guid).unwrap();
        Self {
            lib,
            guid,
            _dir: dir,
        }
    }
    fn sym<T>(&self, name: &str) -> Symbol<'_, T> {
        unsafe { self.lib.get(name.as_bytes()) }.unwrap_or_else(|e| panic!("{name}: {e}"))
    }
    fn instantiate_with(
        &self,
        name: Option<&CStr>,
        ty: c_int,
        guid: &CStr,
        cb: *const Callbacks,
    ) -> Comp {
        let f: Symbol<
            unsafe extern "C" fn(
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const Callbacks,
                c_int,
                c_int,
            ) -> Comp,
        > = self.sym("fmi2Instantiate");
        unsafe {
            f(
                name.map_or(std::ptr::null(), |n| n.as_ptr()),
                ty,
                guid.as_ptr(),
                c"file:///tmp/".as_ptr(),
                cb,
                0,
                0,
            )
        }
    }
    fn call(&self, name: &str, c: Comp) -> c_int {
        let f: Symbol<unsafe extern "C" fn(Comp) -> c_int> = self.sym(name);
        unsafe { f(c) }
    }
    fn setup(&self, c: Comp) -> c_int {
        let f: Symbol<unsafe extern "C" fn(Comp, c_int, f64, f64, c_int, f64) -> c_int> =
            self.sym("fmi2SetupExperiment");
        unsafe { f(c, 0, 0.0, 0.0, 0, 0.0) }
    }
    fn set_real(&self, c: Comp, vr: &[c_uint], v: &[f64]) -> c_int {
        let f: Symbol<unsafe extern "C" fn(Comp, *const c_uint, usize, *const f64) -> c_int> =
            self.sym("fmi2SetReal");
        unsafe { f(c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }
    fn get_real(&self, c: Comp, vr: &[c_uint], v: &mut [f64]) -> c_int {
        let f: Symbol<unsafe extern "C" fn(Comp, *const c_uint, usize, *mut f64) -> c_int> =
            self.sym("fmi2GetReal");
        unsafe { f(c, vr.as_ptr(), vr.len(), v.as_mut_ptr()) }
    }
    fn do_step(&self, c: Comp, t: f64, h: f64) -> c_int {
        let f: Symbol<unsafe extern "C" fn(Comp, f64, f64, c_int) -> c_int> =
            self.sym("fmi2DoStep");
        unsafe { f(c, t, h, 1) }
    }
    fn free(&self, c: Comp) {
        let f: Symbol<unsafe extern "C" fn(Comp)> = self.sym("fmi2FreeInstance");
        unsafe { f(c) }
    }
}

fn callbacks() -> Callbacks {
    Callbacks {
        logger: Some(logger()),
        alloc: None,
        free: None,
        step_finished: None,
        env: std::ptr::null_mut(),
    }
}

/// One test so the shared log is read by one thread at a time.
#[test]
fn hostile_calls_are_refused_with_a_named_reason_and_change_nothing() {
    let fmu = Fmu::load("wmr_controller");
    let md = description("wmr_controller");
    let cb = callbacks();
    take_log();

    // fmi2Instantiate: wrong GUID, ModelExchange, NULL/empty name, NULL callbacks, NULL logger.
    assert!(
        fmu.instantiate_with(
            Some(c"c"),
            1,
            c"{00000000-0000-0000-0000-000000000000}",
            &cb
        )
        .is_null()
    );
    assert!(
        take_log()
            .iter()
            .any(|l| l.contains("GUID") && l.contains("does not match"))
    );
    assert!(
        fmu.instantiate_with(Some(c"c"), 0, &fmu.guid, &cb)
            .is_null()
    );
    assert!(take_log().iter().any(|l| l.contains("fmuType = 0")));
    assert!(fmu.instantiate_with(None, 1, &fmu.guid, &cb).is_null());
    assert!(fmu.instantiate_with(Some(c""), 1, &fmu.guid, &cb).is_null());
    assert!(take_log().iter().all(|l| l.contains("instanceName")));
    assert!(
        fmu.instantiate_with(Some(c"c"), 1, &fmu.guid, std::ptr::null())
            .is_null()
    );
    let no_logger = Callbacks {
        logger: None,
        ..callbacks()
    };
    assert!(
        fmu.instantiate_with(Some(c"c"), 1, &fmu.guid, &no_logger)
            .is_null()
    );

    let c = fmu.instantiate_with(Some(c"ctrl"), 1, &fmu.guid, &cb);
    assert!(!c.is_null());
    // NULL component.
    assert_eq!(
        fmu.call("fmi2EnterInitializationMode", std::ptr::null_mut()),
        ERROR
    );
    // Wrong call order: doStep and exit before initialisation.
    assert_eq!(fmu.do_step(c, 0.0, 1e-3), ERROR);
    assert!(
        take_log()
            .iter()
            .any(|l| l.contains("fmi2DoStep: illegal call sequence") && l.contains("Instantiated"))
    );
    assert_eq!(fmu.call("fmi2ExitInitializationMode", c), ERROR);
    assert_eq!(fmu.setup(c), OK);
    assert_eq!(fmu.call("fmi2EnterInitializationMode", c), OK);
    let pose = [vr(&md, "x"), vr(&md, "y"), vr(&md, "phi")];
    assert_eq!(fmu.set_real(c, &pose, &[0.1, 0.2, 0.0]), OK);
    assert_eq!(fmu.call("fmi2ExitInitializationMode", c), OK);
    take_log();

    let outs = [vr(&md, "u1"), vr(&md, "u2"), vr(&md, "v_hat")];
    let mut before = [0.0; 3];
    assert_eq!(fmu.get_real(c, &outs, &mut before), OK);

    // Unknown value reference, NaN input, output set, fixed parameter after init: all refused
    // and nothing changes (the first, valid, element of a rejected call is not applied either).
    assert_eq!(fmu.set_real(c, &[pose[0], 9999], &[0.5, 1.0]), ERROR);
    assert!(
        take_log()
            .iter()
            .any(|l| l.contains("unknown Real value reference 9999"))
    );
    assert_eq!(
        fmu.set_real(c, &[pose[0], pose[1]], &[0.5, f64::NAN]),
        ERROR
    );
    assert!(take_log().iter().any(|l| l.contains("`y` = NaN")));
    assert_eq!(fmu.set_real(c, &[outs[0]], &[1.0]), ERROR);
    assert!(take_log().iter().any(|l| l.contains("`u1` is an output")));
    assert_eq!(fmu.set_real(c, &[vr(&md, "k1")], &[2.0]), ERROR);
    assert!(
        take_log()
            .iter()
            .any(|l| l.contains("`k1` is a fixed parameter"))
    );
    let mut after = [0.0; 3];
    assert_eq!(fmu.get_real(c, &outs, &mut after), OK);
    assert_eq!(before, after);

    // NULL arrays with n > 0, a non-positive step, a communication point that is not the FMU's time.
    let f: Symbol<unsafe extern "C" fn(Comp, *const c_uint, usize, *mut f64) -> c_int> =
        fmu.sym("fmi2GetReal");
    assert_eq!(
        unsafe { f(c, std::ptr::null(), 2, after.as_mut_ptr()) },
        ERROR
    );
    assert_eq!(fmu.do_step(c, 0.0, 0.0), ERROR);
    assert_eq!(fmu.do_step(c, 0.0, f64::NAN), ERROR);
    assert_eq!(fmu.do_step(c, 0.5, 1e-3), ERROR);
    assert!(
        take_log()
            .iter()
            .any(|l| l.contains("does not match the FMU's time"))
    );
    // A step at the controller's stability limit is refused, then normal steps work.
    assert_eq!(fmu.do_step(c, 0.0, 0.05), ERROR);
    assert!(take_log().iter().any(|l| l.contains("stability limit")));
    assert_eq!(fmu.get_real(c, &outs, &mut after), OK);
    assert_eq!(before, after);
    assert_eq!(fmu.do_step(c, 0.0, 1e-3), OK);
    assert_eq!(fmu.call("fmi2Terminate", c), OK);
    assert_eq!(fmu.do_step(c, 1e-3, 1e-3), ERROR);
    fmu.free(c);
}

#[test]
fn every_fmi2_function_is_exported() {
    const NAMES: [&str; 34] = [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2SetDebugLogging",
        "fmi2Instantiate",
        "fmi2FreeInstance",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetReal",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetDirectionalDerivative",
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2DoStep",
        "fmi2CancelStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
    ];
    for id in ["wmr_plant", "wmr_controller"] {
        let fmu = Fmu::load(id);
        for n in NAMES {
            let _: Symbol<unsafe extern "C" fn()> = fmu.sym(n);
        }
        let v: Symbol<unsafe extern "C" fn() -> *const c_char> = fmu.sym("fmi2GetVersion");
        assert_eq!(unsafe { CStr::from_ptr(v()) }.to_str().unwrap(), "2.0");
    }
}
