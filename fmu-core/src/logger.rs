//! The logger of one instance: the importer's callback (or a Rust closure in tests), the log
//! categories every model description declares, and the filter that loggingOn and
//! SetDebugLogging set, as each FMI version's text says. A message whose category is off never
//! reaches the callback, whatever its status: the status code the call returns is then the
//! importer's only news of it.

use std::borrow::Cow;
use std::ffi::{CString, c_void};

use crate::states::Version;
use crate::status::Status;

/// The log categories declared in every model description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogCategory {
    Events = 0,
    StatusWarning = 1,
    StatusDiscard = 2,
    StatusError = 3,
    StatusFatal = 4,
    All = 5,
}

impl LogCategory {
    pub const ALL: [LogCategory; 6] = [
        LogCategory::Events,
        LogCategory::StatusWarning,
        LogCategory::StatusDiscard,
        LogCategory::StatusError,
        LogCategory::StatusFatal,
        LogCategory::All,
    ];

    pub fn name(self) -> &'static str {
        match self {
            LogCategory::Events => "logEvents",
            LogCategory::StatusWarning => "logStatusWarning",
            LogCategory::StatusDiscard => "logStatusDiscard",
            LogCategory::StatusError => "logStatusError",
            LogCategory::StatusFatal => "logStatusFatal",
            LogCategory::All => "logAll",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            LogCategory::Events => {
                "Life-cycle events: instantiation, initialisation, reset, termination, snapshots"
            }
            LogCategory::StatusWarning => {
                "Calls that returned a warning (e.g. a step longer than the model recommends)"
            }
            LogCategory::StatusDiscard => {
                "Calls that returned discard (a step the model could not take, rolled back)"
            }
            LogCategory::StatusError => {
                "Calls that returned an error (bad input, illegal call sequence)"
            }
            LogCategory::StatusFatal => "Calls that returned fatal (an internal error)",
            LogCategory::All => "Every category above: switching it on or off switches them all",
        }
    }

    pub fn of(status: Status) -> Self {
        match status {
            Status::Ok | Status::Pending => LogCategory::Events,
            Status::Warning => LogCategory::StatusWarning,
            Status::Discard => LogCategory::StatusDiscard,
            Status::Error => LogCategory::StatusError,
            Status::Fatal => LogCategory::StatusFatal,
        }
    }
}

/// fmi2CallbackLogger: `void (*)(env, instanceName, status, category, message, ...)`.
pub type CallbackLogger = unsafe extern "C" fn(
    *mut c_void,
    *const std::ffi::c_char,
    std::ffi::c_int,
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    ...
);

/// A Rust log callback: (status, category, message).
pub type RustLogger = Box<dyn FnMut(Status, &str, &str) + Send>;

/// Where log messages go.
pub enum LogSink {
    /// The importer's fmi2CallbackLogger.
    C {
        logger: CallbackLogger,
        env: *mut c_void,
    },
    /// The importer's fmi3LogMessageCallback: (env, status, category, message), no format.
    C3 {
        logger: LogMessage3,
        env: *mut c_void,
    },
    /// A Rust closure (tests).
    Rust(RustLogger),
}

/// fmi3LogMessageCallback.
pub type LogMessage3 = unsafe extern "C" fn(
    *mut c_void,
    std::ffi::c_int,
    *const std::ffi::c_char,
    *const std::ffi::c_char,
);

/// The categories a message can be logged in (all but [`LogCategory::All`], which names them
/// together).
const MESSAGE_CATEGORIES: usize = LogCategory::All as usize;

/// The logger of one instance with its enabled categories.
pub struct Logger {
    sink: LogSink,
    name: CString,
    enabled: [bool; MESSAGE_CATEGORIES],
}

impl Logger {
    /// A logger with the categories that `logging_on`, as an instantiation function of
    /// `version` received it, enables:
    /// - FMI 3.0 (section 2.3.1): "If loggingOn = fmi3False, then any logging is disabled and
    ///   the logMessage callback function must not be called by the FMU. If loggingOn =
    ///   fmi3True, then all LogCategories are enabled."
    /// - FMI 2.0 (section 2.1.5): loggingOn = fmi2False disables debug logging, and "which
    ///   LogCategories the FMU sets is unspecified"; this FMU keeps the categories of the
    ///   statuses other than fmi2OK (warning, discard, error, fatal) on, so that a call that
    ///   fails says why, and switches events off. fmi2True enables every category.
    pub fn new(version: Version, sink: LogSink, instance_name: &str, logging_on: bool) -> Self {
        let name = CString::new(instance_name.replace('\0', "?")).unwrap_or_default();
        let mut l = Self {
            sink,
            name,
            enabled: [logging_on; MESSAGE_CATEGORIES],
        };
        if !logging_on && version == Version::Fmi2 {
            l.enabled = [true; MESSAGE_CATEGORIES];
            l.enabled[LogCategory::Events as usize] = false;
        }
        l
    }

    /// SetDebugLogging without categories: "loggingOn applies to all log categories" (FMI 2.0
    /// section 2.1.5, FMI 3.0 section 2.3.1), each switched on or off.
    pub fn set_all(&mut self, on: bool) {
        self.enabled = [on; MESSAGE_CATEGORIES];
    }

    /// SetDebugLogging with a list of categories (`logAll` stands for all of them): unknown
    /// names are refused, naming the declared ones, and nothing changes.
    pub fn set_categories(&mut self, on: bool, names: &[&str]) -> Result<(), String> {
        let mut chosen = Vec::with_capacity(names.len());
        for name in names {
            match LogCategory::ALL.iter().find(|c| c.name() == *name) {
                Some(c) => chosen.push(*c),
                None => {
                    let known = LogCategory::ALL.map(|c| c.name()).join(", ");
                    return Err(format!("unknown log category `{name}` (declared: {known})"));
                }
            }
        }
        for c in chosen {
            match c {
                LogCategory::All => self.set_all(on),
                c => self.enabled[c as usize] = on,
            }
        }
        Ok(())
    }

    /// Whether a message of `status` would reach the callback now.
    pub fn is_enabled(&self, status: Status) -> bool {
        self.enabled[LogCategory::of(status) as usize]
    }

    /// Logs `message` in the category of `status`, if that category is on, escaped as both
    /// versions' text asks ([`escape`]): every message of every FMU passes here.
    pub fn log(&mut self, status: Status, message: &str) {
        if !self.is_enabled(status) {
            return;
        }
        let category = LogCategory::of(status).name();
        let message = escape(message);
        match &mut self.sink {
            LogSink::Rust(f) => f(status, category, &message),
            LogSink::C3 { logger, env } => {
                let msg = CString::new(message.into_owned()).unwrap_or_default();
                let cat = CString::new(category).unwrap_or_default();
                unsafe { logger(*env, status as i32, cat.as_ptr(), msg.as_ptr()) };
            }
            LogSink::C { logger, env } => {
                let msg = CString::new(message.into_owned()).unwrap_or_default();
                let cat = CString::new(category).unwrap_or_default();
                // The message goes through "%s" so a '%' in it is never read as a format.
                unsafe {
                    logger(
                        *env,
                        self.name.as_ptr(),
                        status as i32,
                        cat.as_ptr(),
                        c"%s".as_ptr(),
                        msg.as_ptr(),
                    );
                }
            }
        }
    }
}

/// A message as the importer's callback receives it. In both versions '#' is the escape
/// character of a log message: `#<valueReference>#` stands for a variable's name, and a literal
/// '#' is written "##" (FMI 2.0 section 2.1.5, the logger function; FMI 3.0 section 2.3.1,
/// logMessage). These FMUs name variables by their names and write no references, so every '#'
/// of a message is literal: the instance names, paths, URIs, file names and contents, String
/// values an importer or a file supplied that messages quote. A NUL, which would end the C
/// string early, becomes '?'.
pub fn escape(message: &str) -> Cow<'_, str> {
    if message.contains(['#', '\0']) {
        Cow::Owned(message.replace('#', "##").replace('\0', "?"))
    } else {
        Cow::Borrowed(message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_hash_is_doubled_and_a_nul_replaced() {
        assert_eq!(escape("plain"), "plain");
        assert!(matches!(escape("plain"), Cow::Borrowed(_)));
        assert_eq!(escape("res#dir#/a##b"), "res##dir##/a####b");
        assert_eq!(escape("a\0b#"), "a?b##");
    }

    #[test]
    fn a_rust_sink_receives_the_escaped_message() {
        use std::sync::{Arc, Mutex};
        let seen: Arc<Mutex<Vec<String>>> = Arc::default();
        let sink = seen.clone();
        let rust = LogSink::Rust(Box::new(move |_, _, m| sink.lock().unwrap().push(m.into())));
        let mut l = Logger::new(Version::Fmi3, rust, "i#1", true);
        l.log(Status::Error, "file c:/t#1.csv");
        assert_eq!(*seen.lock().unwrap(), ["file c:/t##1.csv"]);
    }
}
