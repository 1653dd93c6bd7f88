//! The raw FMI 3.0 C ABI of one shared library (the FMI 3.0 archive's `binaries/x86_64-linux/`),
//! for the tests that call it the way a careless or hostile importer would. Like [`crate::raw`],
//! the helpers hand instance pointers to the FMU unchecked on purpose.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{CStr, c_char, c_int, c_void};
use std::io::Read;
use std::path::PathBuf;
use std::sync::Mutex;

pub use crate::raw::{DISCARD, ERROR, FATAL, OK, WARNING};

pub type Inst = *mut c_void;
pub type State = *mut c_void;
pub type Vr = u32;
pub type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// Log lines "<status>: <message>" recorded by [`Log3::logger`].
#[derive(Default)]
pub struct Log3(pub Mutex<Vec<String>>);

impl Log3 {
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.0.lock().unwrap())
    }
    pub fn env(&self) -> *mut c_void {
        self as *const Log3 as *mut c_void
    }
}

unsafe extern "C" fn record(
    env: *mut c_void,
    status: c_int,
    _cat: *const c_char,
    msg: *const c_char,
) {
    let msg = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    if !env.is_null() {
        let log = unsafe { &*(env as *const Log3) };
        log.0.lock().unwrap().push(format!("{status}: {msg}"));
    }
}

c_api! { Api3, token;
    get_version: "fmi3GetVersion" => fn() -> *const c_char;
    set_debug_logging: "fmi3SetDebugLogging" => fn(Inst, bool, usize, *const *const c_char) -> c_int;
    instantiate_me: "fmi3InstantiateModelExchange" => fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Option<LogMessage>) -> Inst;
    instantiate_cs: "fmi3InstantiateCoSimulation" => fn(*const c_char, *const c_char, *const c_char, bool, bool, bool, bool, *const Vr, usize, *mut c_void, Option<LogMessage>, *const c_void) -> Inst;
    free_instance: "fmi3FreeInstance" => fn(Inst);
    enter_initialization_mode: "fmi3EnterInitializationMode" => fn(Inst, bool, f64, f64, bool, f64) -> c_int;
    exit_initialization_mode: "fmi3ExitInitializationMode" => fn(Inst) -> c_int;
    terminate: "fmi3Terminate" => fn(Inst) -> c_int;
    reset: "fmi3Reset" => fn(Inst) -> c_int;
    get_float64: "fmi3GetFloat64" => fn(Inst, *const Vr, usize, *mut f64, usize) -> c_int;
    set_float64: "fmi3SetFloat64" => fn(Inst, *const Vr, usize, *const f64, usize) -> c_int;
    get_int32: "fmi3GetInt32" => fn(Inst, *const Vr, usize, *mut i32, usize) -> c_int;
    set_int32: "fmi3SetInt32" => fn(Inst, *const Vr, usize, *const i32, usize) -> c_int;
    get_boolean: "fmi3GetBoolean" => fn(Inst, *const Vr, usize, *mut u8, usize) -> c_int;
    set_boolean: "fmi3SetBoolean" => fn(Inst, *const Vr, usize, *const u8, usize) -> c_int;
    get_string: "fmi3GetString" => fn(Inst, *const Vr, usize, *mut *const c_char, usize) -> c_int;
    set_string: "fmi3SetString" => fn(Inst, *const Vr, usize, *const *const c_char, usize) -> c_int;
    get_float32: "fmi3GetFloat32" => fn(Inst, *const Vr, usize, *mut f32, usize) -> c_int;
    set_uint64: "fmi3SetUInt64" => fn(Inst, *const Vr, usize, *const u64, usize) -> c_int;
    get_fmu_state: "fmi3GetFMUState" => fn(Inst, *mut State) -> c_int;
    set_fmu_state: "fmi3SetFMUState" => fn(Inst, State) -> c_int;
    free_fmu_state: "fmi3FreeFMUState" => fn(Inst, *mut State) -> c_int;
    serialized_fmu_state_size: "fmi3SerializedFMUStateSize" => fn(Inst, State, *mut usize) -> c_int;
    serialize_fmu_state: "fmi3SerializeFMUState" => fn(Inst, State, *mut u8, usize) -> c_int;
    deserialize_fmu_state: "fmi3DeserializeFMUState" => fn(Inst, *const u8, usize, *mut State) -> c_int;
    do_step: "fmi3DoStep" => fn(Inst, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int;
    enter_event_mode: "fmi3EnterEventMode" => fn(Inst) -> c_int;
    enter_step_mode: "fmi3EnterStepMode" => fn(Inst) -> c_int;
    enter_configuration_mode: "fmi3EnterConfigurationMode" => fn(Inst) -> c_int;
    update_discrete_states: "fmi3UpdateDiscreteStates" => fn(Inst, *mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int;
    set_time: "fmi3SetTime" => fn(Inst, f64) -> c_int;
    enter_continuous_time_mode: "fmi3EnterContinuousTimeMode" => fn(Inst) -> c_int;
    completed_integrator_step: "fmi3CompletedIntegratorStep" => fn(Inst, bool, *mut bool, *mut bool) -> c_int;
    set_continuous_states: "fmi3SetContinuousStates" => fn(Inst, *const f64, usize) -> c_int;
    get_continuous_states: "fmi3GetContinuousStates" => fn(Inst, *mut f64, usize) -> c_int;
    get_continuous_state_derivatives: "fmi3GetContinuousStateDerivatives" => fn(Inst, *mut f64, usize) -> c_int;
    get_event_indicators: "fmi3GetEventIndicators" => fn(Inst, *mut f64, usize) -> c_int;
    get_nominals_of_continuous_states: "fmi3GetNominalsOfContinuousStates" => fn(Inst, *mut f64, usize) -> c_int;
    get_number_of_continuous_states: "fmi3GetNumberOfContinuousStates" => fn(Inst, *mut usize) -> c_int;
    get_number_of_event_indicators: "fmi3GetNumberOfEventIndicators" => fn(Inst, *mut usize) -> c_int;
    get_directional_derivative: "fmi3GetDirectionalDerivative" => fn(Inst, *const Vr, usize, *const Vr, usize, *const f64, usize, *mut f64, usize) -> c_int;
    get_output_derivatives: "fmi3GetOutputDerivatives" => fn(Inst, *const Vr, usize, *const i32, *mut f64, usize) -> c_int;
    instantiate_se: "fmi3InstantiateScheduledExecution" => fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Option<LogMessage>, *const c_void, *const c_void, *const c_void) -> Inst;
    activate_model_partition: "fmi3ActivateModelPartition" => fn(Inst, Vr, f64) -> c_int;
    set_interval_decimal: "fmi3SetIntervalDecimal" => fn(Inst, *const Vr, usize, *const f64) -> c_int;
    get_interval_decimal: "fmi3GetIntervalDecimal" => fn(Inst, *const Vr, usize, *mut f64, *mut c_int) -> c_int;
    set_clock: "fmi3SetClock" => fn(Inst, *const Vr, usize, *const bool) -> c_int;
}

// Raw function pointers and a loaded library are safe to share between threads.
unsafe impl Sync for Api3 {}
unsafe impl Send for Api3 {}

/// The FMI 3.0 archive of `id` (target/fmu/fmi3/<id>.fmu).
pub fn fmu3_path(id: &str) -> PathBuf {
    crate::fmu_path(&format!("fmi3/{id}"))
}

/// The instantiation token and the library of the FMI 3.0 archive of `id`, extracted.
pub fn extract3(id: &str) -> (String, PathBuf) {
    let xml = model_description::xml_in_fmu(&fmu3_path(id)).unwrap();
    let md = model_description::fmi3::ModelDescription::from_xml(&xml).unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu3_path(id)).unwrap()).unwrap();
    let mut so = Vec::new();
    zip.by_name(&format!("binaries/x86_64-linux/{id}.so"))
        .unwrap()
        .read_to_end(&mut so)
        .unwrap();
    let dir = std::env::temp_dir().join(format!(
        "wmr-fmu3-test-{id}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let lib = dir.join(format!("{id}.so"));
    std::fs::write(&lib, so).unwrap();
    (md.instantiation_token, lib)
}

/// The states of the FMI 3.0 Co-Simulation state machine (without event mode) a test drives an
/// instance into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum St3 {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
}

impl Api3 {
    pub fn of(id: &str) -> Self {
        let (token, lib) = extract3(id);
        Self::load(&lib, &token)
    }

    /// An instance with loggingOn = true (every category on), so refusals can be read.
    pub fn new_instance(&self, name: &CStr, log: &Log3) -> Inst {
        self.new_instance_logging(name, log, true)
    }

    /// An instance with `logging_on` as fmi3InstantiateCoSimulation's loggingOn.
    pub fn new_instance_logging(&self, name: &CStr, log: &Log3, logging_on: bool) -> Inst {
        self.instantiate_with_token(name, &self.token, log, logging_on)
    }

    /// fmi3InstantiateCoSimulation with the instantiation token `token` (this build's, or
    /// another to be refused).
    pub fn instantiate_with_token(
        &self,
        name: &CStr,
        token: &CStr,
        log: &Log3,
        logging_on: bool,
    ) -> Inst {
        unsafe {
            (self.instantiate_cs)(
                name.as_ptr(),
                token.as_ptr(),
                c"/tmp/".as_ptr(),
                false,
                logging_on,
                false,
                false,
                std::ptr::null(),
                0,
                log.env(),
                Some(record),
                std::ptr::null(),
            )
        }
    }

    /// fmi3InstantiateModelExchange with this build's token (loggingOn = true).
    pub fn new_me_instance(&self, name: &CStr, log: &Log3) -> Inst {
        unsafe {
            (self.instantiate_me)(
                name.as_ptr(),
                self.token.as_ptr(),
                c"/tmp/".as_ptr(),
                false,
                true,
                log.env(),
                Some(record),
            )
        }
    }

    /// fmi3InstantiateScheduledExecution with this build's token (loggingOn = true), no
    /// clockUpdate or preemption callbacks.
    pub fn new_se_instance(&self, name: &CStr, log: &Log3) -> Inst {
        unsafe {
            (self.instantiate_se)(
                name.as_ptr(),
                self.token.as_ptr(),
                c"/tmp/".as_ptr(),
                false,
                true,
                log.env(),
                Some(record),
                std::ptr::null(),
                std::ptr::null(),
                std::ptr::null(),
            )
        }
    }

    pub fn get(&self, c: Inst, vrs: &[Vr]) -> (c_int, Vec<f64>) {
        let mut v = vec![0.0; vrs.len()];
        let s = unsafe { (self.get_float64)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
        (s, v)
    }

    pub fn set(&self, c: Inst, vrs: &[Vr], v: &[f64]) -> c_int {
        unsafe { (self.set_float64)(c, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len()) }
    }

    /// fmi3DoStep; the status and (terminateSimulation, lastSuccessfulTime).
    pub fn step(&self, c: Inst, t: f64, h: f64) -> (c_int, bool, f64) {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        let s = unsafe {
            (self.do_step)(
                c,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s <= WARNING {
            assert!(!event && !early, "no event handling, no early return");
        }
        (s, terminate, last)
    }

    pub fn enter_init(&self, c: Inst) -> c_int {
        unsafe { (self.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0) }
    }

    /// fmi3DeserializeFMUState of `bytes`, then fmi3SetFMUState: the instance becomes what the
    /// buffer holds.
    pub fn restore(&self, c: Inst, bytes: &[u8]) {
        let mut st: State = std::ptr::null_mut();
        unsafe {
            assert_eq!(
                (self.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut st),
                OK
            );
            assert_eq!((self.set_fmu_state)(c, st), OK);
            assert_eq!((self.free_fmu_state)(c, &mut st), OK);
        }
    }

    /// A fresh instance driven legally into `st` (loggingOn = true).
    pub fn instance_in(&self, log: &Log3, st: St3) -> Inst {
        self.instance_in_logging(log, st, true)
    }

    /// [`Api3::instance_in`] with `logging_on` at instantiation.
    pub fn instance_in_logging(&self, log: &Log3, st: St3, logging_on: bool) -> Inst {
        let c = self.new_instance_logging(c"inst", log, logging_on);
        assert!(!c.is_null(), "{:?}", log.take());
        if st >= St3::InitializationMode {
            assert_eq!(self.enter_init(c), OK);
        }
        if st >= St3::StepMode {
            assert_eq!(unsafe { (self.exit_initialization_mode)(c) }, OK);
        }
        if st >= St3::Terminated {
            assert_eq!(self.step(c, 0.0, 1e-3).0, OK);
            assert_eq!(unsafe { (self.terminate)(c) }, OK);
        }
        log.take();
        c
    }
}
