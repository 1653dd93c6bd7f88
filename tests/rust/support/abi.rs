//! One interface over the raw FMI 2.0 ([`crate::raw::Api`]) and FMI 3.0 ([`crate::raw3::Api3`])
//! C ABIs of a library, for the tests that drive both versions with the same call sequences
//! (tests/rust/hostile.rs). Each method is one C call (or, where a version has no such call,
//! `None`); the statuses are the C statuses, which both versions number alike.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{c_char, c_int, c_void};

use crate::raw::{Api, Log, OK, State, Vr};
use crate::raw3::{Api3, Log3};

pub type Handle = *mut c_void;

pub trait Abi: Sync {
    type Log: Default;
    const VERSION: &'static str;
    /// A new instance logging into `log`, with `logging_on` as the instantiation's loggingOn.
    fn create(&self, log: &Self::Log, logging_on: bool) -> Handle;
    /// Whether a fresh instance with `logging_on` may call the logger for a refused call:
    /// FMI 3.0 not at all with loggingOn = false (section 2.3.1); this FMU's FMI 2.0 build keeps
    /// the status categories on (FMI 2.0 section 2.1.5 leaves the choice to the FMU).
    fn logs_errors_when_created(logging_on: bool) -> bool;
    fn take(log: &Self::Log) -> Vec<String>;
    /// fmi2SetupExperiment; `None` in FMI 3.0, where fmi3EnterInitializationMode takes its
    /// arguments.
    fn setup(&self, c: Handle, start: f64, stop: Option<f64>) -> Option<c_int>;
    /// Enter initialisation mode (FMI 3.0 with the experiment `start`, `stop`; FMI 2.0 ignores
    /// them: fmi2SetupExperiment gave them).
    fn enter_init(&self, c: Handle, start: f64, stop: Option<f64>) -> c_int;
    fn exit_init(&self, c: Handle) -> c_int;
    fn terminate(&self, c: Handle) -> c_int;
    fn reset(&self, c: Handle) -> c_int;
    fn set_real(&self, c: Handle, vr: Vr, x: f64) -> c_int;
    fn get_reals(&self, c: Handle, vrs: &[Vr]) -> (c_int, Vec<f64>);
    fn set_int(&self, c: Handle, vr: Vr, x: i32) -> c_int;
    fn get_int(&self, c: Handle, vr: Vr) -> c_int;
    fn get_bool(&self, c: Handle, vr: Vr) -> c_int;
    /// The FMU's own time (0 where it cannot be read); the model has `n` declared variables.
    fn time(&self, c: Handle, n: usize) -> f64;
    fn step(&self, c: Handle, t: f64, h: f64) -> c_int;
    fn get_state(&self, c: Handle, s: &mut State) -> c_int;
    fn set_state(&self, c: Handle, s: State) -> c_int;
    fn free_state(&self, c: Handle, s: &mut State) -> c_int;
    fn state_size(&self, c: Handle, s: State, n: &mut usize) -> c_int;
    fn serialize(&self, c: Handle, s: State, buf: &mut [u8], n: usize) -> c_int;
    fn deserialize(&self, c: Handle, buf: &[u8], s: &mut State) -> c_int;
    /// fmi2GetRealStatus; `None` in FMI 3.0 (fmi3DoStep returns the last successful time).
    fn real_status(&self, c: Handle, kind: c_int) -> Option<(c_int, f64)>;
    /// fmi2GetBooleanStatus; `None` in FMI 3.0 (fmi3DoStep returns terminateSimulation).
    fn boolean_status(&self, c: Handle, kind: c_int) -> Option<c_int>;
    fn debug_logging(&self, c: Handle, on: bool) -> c_int;
    fn free(&self, c: Handle);

    /// The serialised FMU state of `c` (its complete state), or None if unavailable.
    fn serialized(&self, c: Handle) -> Option<Vec<u8>> {
        let mut st: State = std::ptr::null_mut();
        if self.get_state(c, &mut st) != OK {
            return None;
        }
        let mut n = 0usize;
        let mut out = None;
        if self.state_size(c, st, &mut n) == OK {
            let mut buf = vec![0u8; n];
            if self.serialize(c, st, &mut buf, n) == OK {
                out = Some(buf);
            }
        }
        assert_eq!(self.free_state(c, &mut st), OK);
        out
    }
}

impl Abi for Api {
    type Log = Log;
    const VERSION: &'static str = "fmi2";
    fn create(&self, log: &Log, logging_on: bool) -> Handle {
        // fmi2-export copies the callback functions at fmi2Instantiate (src/ffi.rs), so they need
        // not outlive this call.
        let cb = log.callbacks();
        self.new_instance(c"prop", &cb, logging_on)
    }
    fn logs_errors_when_created(_: bool) -> bool {
        true
    }
    fn take(log: &Log) -> Vec<String> {
        log.take()
    }
    fn setup(&self, c: Handle, start: f64, stop: Option<f64>) -> Option<c_int> {
        let (defined, stop) = (stop.is_some() as c_int, stop.unwrap_or(0.0));
        Some(unsafe { (self.setup_experiment)(c, 0, 0.0, start, defined, stop) })
    }
    fn enter_init(&self, c: Handle, _: f64, _: Option<f64>) -> c_int {
        unsafe { (self.enter_initialization_mode)(c) }
    }
    fn exit_init(&self, c: Handle) -> c_int {
        unsafe { (self.exit_initialization_mode)(c) }
    }
    fn terminate(&self, c: Handle) -> c_int {
        unsafe { (self.terminate)(c) }
    }
    fn reset(&self, c: Handle) -> c_int {
        unsafe { (self.reset)(c) }
    }
    fn set_real(&self, c: Handle, vr: Vr, x: f64) -> c_int {
        self.set(c, &[vr], &[x])
    }
    fn get_reals(&self, c: Handle, vrs: &[Vr]) -> (c_int, Vec<f64>) {
        self.get(c, vrs)
    }
    fn set_int(&self, c: Handle, vr: Vr, x: i32) -> c_int {
        Api::set_int(self, c, &[vr], &[x])
    }
    fn get_int(&self, c: Handle, vr: Vr) -> c_int {
        let mut x = 0;
        unsafe { (self.get_integer)(c, &vr, 1, &mut x) }
    }
    fn get_bool(&self, c: Handle, vr: Vr) -> c_int {
        let mut x = 0;
        unsafe { (self.get_boolean)(c, &vr, 1, &mut x) }
    }
    fn time(&self, c: Handle, _: usize) -> f64 {
        let mut t = 0.0;
        unsafe { (self.get_real_status)(c, 2, &mut t) };
        t
    }
    fn step(&self, c: Handle, t: f64, h: f64) -> c_int {
        Api::step(self, c, t, h)
    }
    fn get_state(&self, c: Handle, s: &mut State) -> c_int {
        unsafe { (self.get_fmu_state)(c, s) }
    }
    fn set_state(&self, c: Handle, s: State) -> c_int {
        unsafe { (self.set_fmu_state)(c, s) }
    }
    fn free_state(&self, c: Handle, s: &mut State) -> c_int {
        unsafe { (self.free_fmu_state)(c, s) }
    }
    fn state_size(&self, c: Handle, s: State, n: &mut usize) -> c_int {
        unsafe { (self.serialized_fmu_state_size)(c, s, n) }
    }
    fn serialize(&self, c: Handle, s: State, buf: &mut [u8], n: usize) -> c_int {
        unsafe { (self.serialize_fmu_state)(c, s, buf.as_mut_ptr() as *mut c_char, n) }
    }
    fn deserialize(&self, c: Handle, buf: &[u8], s: &mut State) -> c_int {
        unsafe { (self.deserialize_fmu_state)(c, buf.as_ptr() as *const c_char, buf.len(), s) }
    }
    fn real_status(&self, c: Handle, kind: c_int) -> Option<(c_int, f64)> {
        let mut x = 0.0;
        let s = unsafe { (self.get_real_status)(c, kind, &mut x) };
        Some((s, x))
    }
    fn boolean_status(&self, c: Handle, kind: c_int) -> Option<c_int> {
        let mut x = 0;
        Some(unsafe { (self.get_boolean_status)(c, kind, &mut x) })
    }
    fn debug_logging(&self, c: Handle, on: bool) -> c_int {
        unsafe { (self.set_debug_logging)(c, on as c_int, 0, std::ptr::null()) }
    }
    fn free(&self, c: Handle) {
        unsafe { (self.free_instance)(c) }
    }
}

impl Abi for Api3 {
    type Log = Log3;
    const VERSION: &'static str = "fmi3";
    fn create(&self, log: &Log3, logging_on: bool) -> Handle {
        self.new_instance_logging(c"prop", log, logging_on)
    }
    fn logs_errors_when_created(logging_on: bool) -> bool {
        logging_on
    }
    fn take(log: &Log3) -> Vec<String> {
        log.take()
    }
    fn setup(&self, _: Handle, _: f64, _: Option<f64>) -> Option<c_int> {
        None
    }
    fn enter_init(&self, c: Handle, start: f64, stop: Option<f64>) -> c_int {
        let (defined, stop) = (stop.is_some(), stop.unwrap_or(0.0));
        unsafe { (self.enter_initialization_mode)(c, false, 0.0, start, defined, stop) }
    }
    fn exit_init(&self, c: Handle) -> c_int {
        unsafe { (self.exit_initialization_mode)(c) }
    }
    fn terminate(&self, c: Handle) -> c_int {
        unsafe { (self.terminate)(c) }
    }
    fn reset(&self, c: Handle) -> c_int {
        unsafe { (self.reset)(c) }
    }
    fn set_real(&self, c: Handle, vr: Vr, x: f64) -> c_int {
        self.set(c, &[vr], &[x])
    }
    fn get_reals(&self, c: Handle, vrs: &[Vr]) -> (c_int, Vec<f64>) {
        self.get(c, vrs)
    }
    fn set_int(&self, c: Handle, vr: Vr, x: i32) -> c_int {
        unsafe { (self.set_int32)(c, &vr, 1, &x, 1) }
    }
    fn get_int(&self, c: Handle, vr: Vr) -> c_int {
        let mut x = 0;
        unsafe { (self.get_int32)(c, &vr, 1, &mut x, 1) }
    }
    fn get_bool(&self, c: Handle, vr: Vr) -> c_int {
        let mut x = 0u8;
        unsafe { (self.get_boolean)(c, &vr, 1, &mut x, 1) }
    }
    fn time(&self, c: Handle, n: usize) -> f64 {
        // The independent variable `time`, the value reference after the declared ones.
        match self.get(c, &[n as Vr]) {
            (OK, t) => t[0],
            _ => 0.0,
        }
    }
    fn step(&self, c: Handle, t: f64, h: f64) -> c_int {
        Api3::step(self, c, t, h).0
    }
    fn get_state(&self, c: Handle, s: &mut State) -> c_int {
        unsafe { (self.get_fmu_state)(c, s) }
    }
    fn set_state(&self, c: Handle, s: State) -> c_int {
        unsafe { (self.set_fmu_state)(c, s) }
    }
    fn free_state(&self, c: Handle, s: &mut State) -> c_int {
        unsafe { (self.free_fmu_state)(c, s) }
    }
    fn state_size(&self, c: Handle, s: State, n: &mut usize) -> c_int {
        unsafe { (self.serialized_fmu_state_size)(c, s, n) }
    }
    fn serialize(&self, c: Handle, s: State, buf: &mut [u8], n: usize) -> c_int {
        unsafe { (self.serialize_fmu_state)(c, s, buf.as_mut_ptr(), n) }
    }
    fn deserialize(&self, c: Handle, buf: &[u8], s: &mut State) -> c_int {
        unsafe { (self.deserialize_fmu_state)(c, buf.as_ptr(), buf.len(), s) }
    }
    fn real_status(&self, _: Handle, _: c_int) -> Option<(c_int, f64)> {
        None
    }
    fn boolean_status(&self, _: Handle, _: c_int) -> Option<c_int> {
        None
    }
    fn debug_logging(&self, c: Handle, on: bool) -> c_int {
        unsafe { (self.set_debug_logging)(c, on, 0, std::ptr::null()) }
    }
    fn free(&self, c: Handle) {
        unsafe { (self.free_instance)(c) }
    }
}

/// The instance state stored in a serialised FMU state (its code: 0 Instantiated, 1
/// InitializationMode, 2 StepComplete / Step Mode, 3 Terminated) and every other byte of it
/// but the checksum, read by the layout `fmu_core::snapshot` documents.
pub fn split_state(buf: &[u8]) -> (u32, Vec<u8>) {
    let u32_at = |i: usize| u32::from_le_bytes(buf[i..i + 4].try_into().unwrap());
    assert_eq!(&buf[..8], fmu_core::snapshot::MAGIC);
    let at = 16 + u32_at(12) as usize;
    let rest = [&buf[..at], &buf[at + 4..buf.len() - 8]].concat();
    (u32_at(at), rest)
}
