//! The logger of one instance: the importer's callback (or a Rust closure in tests), the log
//! categories every model description declares, and fmi2SetDebugLogging's filter.

use std::ffi::{CString, c_void};

use crate::types::{CallbackLogger, Status};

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
                "Calls that returned an error (bad input, illegal call sequence); always logged"
            }
            LogCategory::StatusFatal => {
                "Calls that returned fatal (an internal error); always logged"
            }
            LogCategory::All => "Every message of every category",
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

/// The logger of one instance with its enabled categories.
pub struct Logger {
    sink: LogSink,
    name: CString,
    enabled: [bool; 6],
}

impl Logger {
    pub fn new(sink: LogSink, instance_name: &str, logging_on: bool) -> Self {
        let name = CString::new(instance_name.replace('\0', "?")).unwrap_or_default();
        let mut l = Self {
            sink,
            name,
            enabled: [false; 6],
        };
        l.set_all(logging_on);
        l
    }

    /// loggingOn for all categories; warnings and discards stay on by default (errors and
    /// fatals are always on).
    pub fn set_all(&mut self, on: bool) {
        self.enabled = [on; 6];
        if !on {
            self.enabled[LogCategory::StatusWarning as usize] = true;
            self.enabled[LogCategory::StatusDiscard as usize] = true;
        }
    }

    /// fmi2SetDebugLogging with a list of categories: unknown names are refused, naming the
    /// declared ones, and nothing changes.
    pub fn set_categories(&mut self, on: bool, names: &[&str]) -> Result<(), String> {
        let mut idx = Vec::with_capacity(names.len());
        for name in names {
            match LogCategory::ALL.iter().find(|c| c.name() == *name) {
                Some(c) => idx.push(*c as usize),
                None => {
                    let known = LogCategory::ALL.map(|c| c.name()).join(", ");
                    return Err(format!("unknown log category `{name}` (declared: {known})"));
                }
            }
        }
        for i in idx {
            self.enabled[i] = on;
        }
        Ok(())
    }

    pub fn is_enabled(&self, status: Status) -> bool {
        let c = LogCategory::of(status);
        matches!(c, LogCategory::StatusError | LogCategory::StatusFatal)
            || self.enabled[c as usize]
            || self.enabled[LogCategory::All as usize]
    }

    /// Logs `message` (errors and fatals always, the rest if enabled).
    pub fn log(&mut self, status: Status, message: &str) {
        if !self.is_enabled(status) {
            return;
        }
        let category = LogCategory::of(status).name();
        match &mut self.sink {
            LogSink::Rust(f) => f(status, category, message),
            LogSink::C3 { logger, env } => {
                let msg = CString::new(message.replace('\0', "?")).unwrap_or_default();
                let cat = CString::new(category).unwrap_or_default();
                unsafe { logger(*env, status as i32, cat.as_ptr(), msg.as_ptr()) };
            }
            LogSink::C { logger, env } => {
                let msg = CString::new(message.replace('\0', "?")).unwrap_or_default();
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
