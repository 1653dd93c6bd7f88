//! The FMUs' log, routed into this master's errors: the `fmi` crate hands every FMU message to
//! the `log` crate with the instance name as target.

use std::collections::BTreeMap;
use std::sync::Mutex;

use crate::UsageError;

/// The FMUs' log messages: the `fmi` crate hands each to the `log` crate with the instance
/// name as target. Warnings go to stderr at once; errors and discards are kept, per instance,
/// for the error that follows them.
struct FmuLog {
    last: Mutex<BTreeMap<String, String>>,
}

static FMU_LOG: FmuLog = FmuLog {
    last: Mutex::new(BTreeMap::new()),
};

impl FmuLog {
    /// A warning goes to stderr at once; anything worse is kept for the error that follows.
    fn note(&self, instance: &str, warning: bool, msg: &str) {
        if warning {
            eprintln!("warning: {instance}: {msg}");
        } else if let Ok(mut m) = self.last.lock() {
            m.insert(instance.to_string(), msg.to_string());
        }
    }
}

impl log::Log for FmuLog {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() != log::Level::Info && m.level() != log::Level::Debug
    }
    fn log(&self, r: &log::Record) {
        if r.module_path() != Some("logger") || !self.enabled(r.metadata()) {
            return;
        }
        let warning = r.level() == log::Level::Warn;
        self.note(r.target(), warning, &r.args().to_string());
    }
    fn flush(&self) {}
}

/// Routes the FMUs' log messages into the errors of this master (call once; later calls and
/// a logger installed by the host are left alone).
pub fn capture_fmu_log() {
    if log::set_logger(&FMU_LOG).is_ok() {
        // The fmi crate hands FMU messages to `log::logger()` directly, whatever the level;
        // the level only filters its own trace lines, which cost time in the loop.
        log::set_max_level(log::LevelFilter::Warn);
    }
}

/// A message of an FMU this master loads itself (FMI 3.0: [`crate::fmi3`]) with its status
/// code: kept or shown as the `fmi` crate's messages are (warnings to stderr, discards and
/// worse kept for the error that follows).
pub(crate) fn keep(instance: &str, status: std::ffi::c_int, msg: &str) {
    // FMI 3.0 statuses: 0 OK (not kept, as the fmi crate's info lines), 1 Warning, 2 Discard
    // and worse.
    if status >= 1 {
        FMU_LOG.note(instance, status == 1, msg);
    }
}

pub(crate) fn fmu_message(instance: &str) -> Option<String> {
    FMU_LOG.last.lock().ok()?.remove(instance)
}

/// The error of `call` on `instance`: the FMU's logged reason if it gave one.
pub(crate) fn fmi_error(instance: &str, call: &str, e: impl std::fmt::Display) -> UsageError {
    match fmu_message(instance) {
        Some(m) => UsageError(format!("{instance}: {m}")),
        None => UsageError(format!("{instance}: {call} returned {e}")),
    }
}
