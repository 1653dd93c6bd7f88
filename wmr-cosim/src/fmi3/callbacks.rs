//! What an FMI 3.0 instance calls back: its log messages and, under Scheduled Execution, its
//! clock updates, each given the instance's [`Env`].

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::atomic::{AtomicBool, Ordering};

/// The instance environment the FMU's callbacks receive: boxed, so it stays where it is while
/// the instance lives.
pub(super) struct Env {
    /// The instance name, under which its log messages are kept.
    pub(super) name: CString,
    /// Scheduled Execution: the FMU called fmi3ClockUpdateCallback since the master last looked.
    pub(super) clock_update: AtomicBool,
}

impl Env {
    pub(super) fn new(name: &str) -> Result<Box<Env>, String> {
        Ok(Box::new(Env {
            name: CString::new(name).map_err(|e| e.to_string())?,
            clock_update: AtomicBool::new(false),
        }))
    }

    pub(super) fn pointer(&self) -> *mut c_void {
        self as *const Env as *mut c_void
    }
}

/// fmi3LogMessageCallback: the message kept for the instance whose [`Env`] is `env`.
pub(super) unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() || message.is_null() {
        return;
    }
    let env = unsafe { &*(env as *const Env) };
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    crate::fmu_log::keep(&env.name.to_string_lossy(), status, &text);
}

/// fmi3ClockUpdateCallback (FMI 3.0 section 5.2.2): the FMU says an output clock ticked or a
/// countdown clock's interval became known; noted in its [`Env`] for the activation that caused
/// it ([`Instance::activate_due`]).
pub(super) unsafe extern "C" fn clock_update(env: *mut c_void) {
    if !env.is_null() {
        unsafe { &*(env as *const Env) }
            .clock_update
            .store(true, Ordering::Relaxed);
    }
}
