//! One FMU instance: the FMI 2.0 Co-Simulation state machine over a [`Model`], in safe Rust.
//! [`crate::ffi`] turns C calls into calls of these methods.
//!
//! Policy for bad input (a value reference that does not exist, a NaN, a parameter outside its
//! bounds, a call in the wrong state, a step that does not start at the FMU's time): the call
//! returns fmi2Error, logs "<function>: <reason>" naming the variable, and changes nothing, so the
//! instance stays usable. A step whose result leaves the model's healthy range returns
//! fmi2Discard and is rolled back. Only a panic (a bug) makes the instance fatal.

use std::ffi::{CString, c_void};

use crate::Model;
use crate::snapshot::Snapshot;
use crate::types::{CallbackLogger, Status};
use crate::variables::{Causality, Start, Variability, Variable};

/// The values of all variables, indexed by value reference per type.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
}

impl Values {
    /// The start values of a model's table (calculated outputs start at 0).
    pub fn start(variables: &[Variable]) -> Self {
        let mut v = Values {
            real: Vec::new(),
            integer: Vec::new(),
        };
        for var in variables {
            match var.start {
                Start::Real(s) => {
                    let i = var.vr as usize;
                    if v.real.len() <= i {
                        v.real.resize(i + 1, 0.0);
                    }
                    v.real[i] = s.unwrap_or(0.0);
                }
                Start::Integer(s) => {
                    let i = var.vr as usize;
                    if v.integer.len() <= i {
                        v.integer.resize(i + 1, 0);
                    }
                    v.integer[i] = s;
                }
            }
        }
        v
    }
}

/// A variable type with its own value references and store: fmi2Real or fmi2Integer.
pub trait Scalar: Copy + 'static {
    const IS_REAL: bool;
    const TYPE: &'static str;
    const GET: &'static str;
    const SET: &'static str;
    fn store(v: &Values) -> &[Self];
    fn store_mut(v: &mut Values) -> &mut [Self];
    /// For range checks against the table's bounds.
    fn as_f64(self) -> f64;
}

impl Scalar for f64 {
    const IS_REAL: bool = true;
    const TYPE: &'static str = "Real";
    const GET: &'static str = "fmi2GetReal";
    const SET: &'static str = "fmi2SetReal";
    fn store(v: &Values) -> &[Self] {
        &v.real
    }
    fn store_mut(v: &mut Values) -> &mut [Self] {
        &mut v.real
    }
    fn as_f64(self) -> f64 {
        self
    }
}

impl Scalar for i32 {
    const IS_REAL: bool = false;
    const TYPE: &'static str = "Integer";
    const GET: &'static str = "fmi2GetInteger";
    const SET: &'static str = "fmi2SetInteger";
    fn store(v: &Values) -> &[Self] {
        &v.integer
    }
    fn store_mut(v: &mut Values) -> &mut [Self] {
        &mut v.integer
    }
    fn as_f64(self) -> f64 {
        self as f64
    }
}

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
                "Calls that returned fmi2Warning (e.g. a step longer than the model recommends)"
            }
            LogCategory::StatusDiscard => {
                "Calls that returned fmi2Discard (a diverged step, rolled back)"
            }
            LogCategory::StatusError => {
                "Calls that returned fmi2Error (bad input, illegal call sequence); always logged"
            }
            LogCategory::StatusFatal => {
                "Calls that returned fmi2Fatal (an internal error); always logged"
            }
            LogCategory::All => "Every message of every category",
        }
    }

    fn of(status: Status) -> Self {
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
    /// A Rust closure (tests).
    Rust(RustLogger),
}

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

    /// loggingOn for all categories; warnings, discards, errors and fatals stay on by default.
    fn set_all(&mut self, on: bool) {
        self.enabled = [on; 6];
        if !on {
            self.enabled[LogCategory::StatusWarning as usize] = true;
            self.enabled[LogCategory::StatusDiscard as usize] = true;
        }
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

/// The states of the FMI 2.0 Co-Simulation state machine that an instance can be in. There is
/// no Error state: a call refused for bad input changes nothing (the instance stays where it
/// was), a diverged step is rolled back with fmi2Discard, and only a panic ends in Fatal.
/// The numbers are the codes of the serialised format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiState {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    Fatal = 5,
}

impl FmiState {
    pub fn name(self) -> &'static str {
        match self {
            FmiState::Instantiated => "Instantiated",
            FmiState::InitializationMode => "InitializationMode",
            FmiState::StepComplete => "StepComplete",
            FmiState::Terminated => "Terminated",
            FmiState::Fatal => "Fatal",
        }
    }

    pub(crate) fn code(self) -> u8 {
        self as u8
    }

    pub(crate) fn from_code(c: u8) -> Option<Self> {
        // Fatal is never serialised (fmi2GetFMUstate is refused in it).
        [
            FmiState::Instantiated,
            FmiState::InitializationMode,
            FmiState::StepComplete,
            FmiState::Terminated,
        ]
        .into_iter()
        .find(|s| s.code() == c)
    }
}

use FmiState::*;

/// States in which values may be read.
const GETTABLE: &[FmiState] = &[InitializationMode, StepComplete, Terminated];
/// States in which values may be written (which ones, the variable decides).
const SETTABLE: &[FmiState] = &[Instantiated, InitializationMode, StepComplete];
pub(crate) const NOT_FATAL: &[FmiState] =
    &[Instantiated, InitializationMode, StepComplete, Terminated];

/// Relative and absolute tolerance on a communication point (libcosim counts time in integer
/// nanoseconds, so its points differ from accumulated doubles by up to ~1e-9 s).
pub fn time_tolerance(t: f64) -> f64 {
    1e-9 * (1.0 + t.abs())
}

pub struct Instance<M: Model> {
    pub(crate) log: Logger,
    pub(crate) state: FmiState,
    pub(crate) guid: String,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    pub(crate) time: f64,
    pub(crate) values: Values,
    start_values: Values,
    pub(crate) model: Option<Box<M>>,
    /// Pre-allocated copy of the model, so a failed step is rolled back without allocating.
    backup: Option<Box<M>>,
    /// Outputs in `values` are stale (an input or the state changed since the last calculate).
    outputs_dirty: bool,
    /// In initialisation mode: a parameter or input changed since the model was configured.
    config_dirty: bool,
    pub(crate) terminated: bool,
    pub(crate) last_successful_time: f64,
    reals: Vec<&'static Variable>,
    ints: Vec<&'static Variable>,
    /// Pre-allocated copy of the Real values, to undo a calculation that failed.
    saved_reals: Vec<f64>,
}

fn describe_states(allowed: &[FmiState]) -> String {
    allowed
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}

impl<M: Model> Instance<M> {
    pub fn new(log: Logger, guid: String) -> Self {
        let info = M::info();
        let (reals, ints) = info.by_type();
        let values = Values::start(info.variables);
        let saved_reals = vec![0.0; values.real.len()];
        let mut i = Self {
            saved_reals,
            log,
            state: Instantiated,
            guid,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            start_values: values.clone(),
            values,
            model: None,
            backup: None,
            outputs_dirty: true,
            config_dirty: true,
            terminated: false,
            last_successful_time: 0.0,
            reals,
            ints,
        };
        i.event(&format!(
            "instantiated {} ({})",
            info.model_name, info.model_identifier
        ));
        i
    }

    pub fn state(&self) -> FmiState {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn values(&self) -> &Values {
        &self.values
    }

    pub(crate) fn event(&mut self, msg: &str) {
        if self.log.is_enabled(Status::Ok) {
            self.log.log(Status::Ok, msg);
        }
    }

    /// Logs "<func>: <msg>" with `status` and returns it.
    pub fn fail(&mut self, status: Status, func: &str, msg: &str) -> Status {
        self.log.log(status, &format!("{func}: {msg}"));
        status
    }

    /// Err(fmi2Error) with "illegal call sequence" unless the instance is in one of `allowed`.
    pub fn require(&mut self, func: &str, allowed: &[FmiState]) -> Result<(), Status> {
        if allowed.contains(&self.state) {
            return Ok(());
        }
        let msg = if self.state == Fatal {
            "illegal call sequence: the instance is in state Fatal after an internal error; only fmi2FreeInstance is allowed".to_string()
        } else {
            format!(
                "illegal call sequence: not allowed in state {} (allowed in: {})",
                self.state.name(),
                describe_states(allowed)
            )
        };
        Err(self.fail(Status::Error, func, &msg))
    }

    /// Called by the panic barrier: the instance becomes fatal.
    pub fn on_panic(&mut self, func: &str, message: &str) -> Status {
        self.state = Fatal;
        self.fail(
            Status::Fatal,
            func,
            &format!("internal error (panic): {message}; the instance is unusable, free it"),
        )
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        if categories.is_empty() {
            self.log.set_all(on);
            return Status::Ok;
        }
        let mut idx = Vec::with_capacity(categories.len());
        for name in categories {
            match LogCategory::ALL.iter().find(|c| c.name() == *name) {
                Some(c) => idx.push(*c as usize),
                None => {
                    let known = LogCategory::ALL.map(|c| c.name()).join(", ");
                    return self.fail(
                        Status::Error,
                        "fmi2SetDebugLogging",
                        &format!("unknown log category `{name}` (declared: {known})"),
                    );
                }
            }
        }
        for i in idx {
            self.log.enabled[i] = on;
        }
        Status::Ok
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        const F: &str = "fmi2SetupExperiment";
        if let Err(s) = self.require(F, &[Instantiated]) {
            return s;
        }
        if !start.is_finite() {
            return self.fail(
                Status::Error,
                F,
                &format!("startTime = {start} is not a finite number"),
            );
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return self.fail(
                Status::Error,
                F,
                &format!("stopTime = {stop} must be finite and >= startTime = {start}"),
            );
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return self.fail(
                Status::Error,
                F,
                &format!("tolerance = {tol} must be a positive number"),
            );
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        self.config_dirty = true;
        self.outputs_dirty = true;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.require("fmi2EnterInitializationMode", &[Instantiated]) {
            return s;
        }
        self.state = InitializationMode;
        self.time = self.start_time;
        self.config_dirty = true;
        self.outputs_dirty = true;
        Status::Ok
    }

    /// A model built from the present values, or the logged error naming the parameter.
    fn configured(&mut self, func: &str) -> Result<Box<M>, Status> {
        match M::configure(&self.values, self.start_time) {
            Ok(m) => Ok(Box::new(m)),
            Err(e) => Err(self.fail(Status::Error, func, &e.0)),
        }
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        const F: &str = "fmi2ExitInitializationMode";
        if let Err(s) = self.require(F, &[InitializationMode]) {
            return s;
        }
        // Always configure from the final values: the state at the start of the run. If that
        // fails, the instance stays in initialisation mode exactly as it was.
        let fresh = match self.configured(F) {
            Ok(m) => m,
            Err(s) => return s,
        };
        let flags = (self.config_dirty, self.outputs_dirty);
        let previous = self.model.replace(fresh);
        self.config_dirty = false;
        self.outputs_dirty = true;
        if let Err(s) = self.refresh_outputs(F) {
            self.model = previous;
            (self.config_dirty, self.outputs_dirty) = flags;
            return s;
        }
        self.backup = self.model.clone();
        self.state = StepComplete;
        self.time = self.start_time;
        self.last_successful_time = self.start_time;
        self.terminated = false;
        self.event("initialized");
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.require("fmi2Terminate", &[StepComplete]) {
            return s;
        }
        self.state = Terminated;
        self.event("terminated");
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.require("fmi2Reset", NOT_FATAL) {
            return s;
        }
        self.state = Instantiated;
        self.values = self.start_values.clone();
        self.model = None;
        self.backup = None;
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.terminated = false;
        self.last_successful_time = 0.0;
        self.outputs_dirty = true;
        self.config_dirty = true;
        self.event("reset to the instantiated state with start values");
        Status::Ok
    }

    /// Makes the outputs in `values` current: in initialisation mode from a model configured
    /// with the present values, later from the running model. Outputs must come out finite.
    /// On failure nothing changes: the previous provisional model and output values come back.
    fn refresh_outputs(&mut self, func: &str) -> Result<(), Status> {
        let reconfigure =
            self.state == InitializationMode && (self.config_dirty || self.model.is_none());
        if !reconfigure && !self.outputs_dirty {
            return Ok(());
        }
        let previous = if reconfigure {
            let fresh = self.configured(func)?;
            Some(self.model.replace(fresh))
        } else {
            None
        };
        let Some(model) = self.model.as_mut() else {
            return Err(self.fail(
                Status::Error,
                func,
                "outputs are not available before initialisation",
            ));
        };
        self.saved_reals.copy_from_slice(&self.values.real);
        model.calculate(&mut self.values);
        if let Some(v) = self.reals.iter().find(|v| {
            v.causality == Causality::Output && !self.values.real[v.vr as usize].is_finite()
        }) {
            let msg = format!(
                "output `{}` evaluated to {} for the present inputs; not handed on",
                v.name, self.values.real[v.vr as usize]
            );
            self.values.real.copy_from_slice(&self.saved_reals);
            if let Some(previous) = previous {
                self.model = previous;
            }
            return Err(self.fail(Status::Error, func, &msg));
        }
        if reconfigure {
            self.config_dirty = false;
        }
        self.outputs_dirty = false;
        Ok(())
    }

    fn lookup(table: &[&'static Variable], vr: u32) -> Option<&'static Variable> {
        table.get(vr as usize).copied()
    }

    fn table<T: Scalar>(&self) -> &[&'static Variable] {
        if T::IS_REAL { &self.reals } else { &self.ints }
    }

    /// fmi2GetReal / fmi2GetInteger: every reference is checked before anything is written.
    pub fn get<T: Scalar>(&mut self, vrs: &[u32], out: &mut [T]) -> Status {
        if let Err(s) = self.require(T::GET, GETTABLE) {
            return s;
        }
        let table = self.table::<T>();
        if let Some(&vr) = vrs.iter().find(|&&vr| Self::lookup(table, vr).is_none()) {
            let msg = format!("unknown {} value reference {vr}", T::TYPE);
            return self.fail(Status::Error, T::GET, &msg);
        }
        let needs_outputs = vrs
            .iter()
            .any(|&vr| table[vr as usize].causality == Causality::Output);
        if needs_outputs && let Err(s) = self.refresh_outputs(T::GET) {
            return s;
        }
        let store = T::store(&self.values);
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = store[vr as usize];
        }
        Status::Ok
    }

    /// The reason why `var` may not be set to `value` now, if any.
    fn settable(&self, var: &Variable, value: f64) -> Option<String> {
        match var.causality {
            Causality::Output => {
                return Some(format!("`{}` is an output and cannot be set", var.name));
            }
            Causality::Parameter
                if var.variability == Variability::Fixed
                    && !matches!(self.state, Instantiated | InitializationMode) =>
            {
                return Some(format!(
                    "`{}` is a fixed parameter: set it before fmi2ExitInitializationMode (or after fmi2Reset)",
                    var.name
                ));
            }
            _ => {}
        }
        if !value.is_finite() {
            return Some(format!("`{}` = {value} is not a finite number", var.name));
        }
        let below = var.min.is_some_and(|m| value < m);
        let above = var.max.is_some_and(|m| value > m);
        if below || above {
            let lo = var.min.map_or("-inf".into(), |m| m.to_string());
            let hi = var.max.map_or("inf".into(), |m| m.to_string());
            return Some(format!(
                "`{}` = {value} is outside its range [{lo}, {hi}]",
                var.name
            ));
        }
        None
    }

    fn after_set(&mut self, touched_parameter: bool) {
        self.outputs_dirty = true;
        if self.state == InitializationMode || touched_parameter {
            self.config_dirty = true;
        }
    }

    /// fmi2SetReal / fmi2SetInteger; all or nothing.
    pub fn set<T: Scalar>(&mut self, vrs: &[u32], vals: &[T]) -> Status {
        if let Err(s) = self.require(T::SET, SETTABLE) {
            return s;
        }
        let mut parameter = false;
        for (&vr, &v) in vrs.iter().zip(vals) {
            let Some(var) = Self::lookup(self.table::<T>(), vr) else {
                let msg = format!("unknown {} value reference {vr}", T::TYPE);
                return self.fail(Status::Error, T::SET, &msg);
            };
            if let Some(why) = self.settable(var, v.as_f64()) {
                return self.fail(Status::Error, T::SET, &why);
            }
            parameter |= var.causality == Causality::Parameter;
        }
        let store = T::store_mut(&mut self.values);
        for (&vr, &v) in vrs.iter().zip(vals) {
            store[vr as usize] = v;
        }
        self.after_set(parameter);
        Status::Ok
    }

    /// Boolean and String variables: these models have none, so any reference is unknown.
    pub fn no_such_type(
        &mut self,
        func: &str,
        ty: &str,
        vrs: &[u32],
        allowed: &[FmiState],
    ) -> Status {
        if let Err(s) = self.require(func, allowed) {
            return s;
        }
        match vrs.first() {
            None => Status::Ok,
            Some(vr) => self.fail(
                Status::Error,
                func,
                &format!("unknown {ty} value reference {vr} (this model has no {ty} variables)"),
            ),
        }
    }

    pub fn getter_states() -> &'static [FmiState] {
        GETTABLE
    }

    pub fn setter_states() -> &'static [FmiState] {
        SETTABLE
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        const F: &str = "fmi2DoStep";
        if let Err(s) = self.require(F, &[StepComplete]) {
            return s;
        }
        if !t.is_finite() || !h.is_finite() {
            return self.fail(
                Status::Error,
                F,
                &format!(
                    "currentCommunicationPoint = {t} and communicationStepSize = {h} must be finite"
                ),
            );
        }
        if h <= 0.0 {
            return self.fail(
                Status::Error,
                F,
                &format!("communicationStepSize = {h} must be > 0"),
            );
        }
        if (t - self.time).abs() > time_tolerance(self.time) {
            let msg = format!(
                "currentCommunicationPoint = {t} does not match the FMU's time {} (steps must be contiguous; use fmi2SetFMUstate to go back)",
                self.time
            );
            return self.fail(Status::Error, F, &msg);
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + time_tolerance(stop)
        {
            return self.fail(
                Status::Error,
                F,
                &format!("a step to {} goes beyond stopTime = {stop}", t + h),
            );
        }
        if M::injected_panic(&self.values) {
            panic!("injected fault in doStep (test feature)");
        }
        let (Some(model), Some(backup)) = (self.model.as_mut(), self.backup.as_mut()) else {
            return self.fail(Status::Error, F, "the instance has no initialised model");
        };
        backup.clone_from(model);
        let outcome = match model.do_step(&self.values, t, h) {
            Err(e) => Err((Status::Error, e.0)),
            Ok(report) => match model.health() {
                Ok(()) => Ok(report),
                Err(why) => Err((Status::Discard, why)),
            },
        };
        match outcome {
            Ok(report) => {
                self.time = t + h;
                self.last_successful_time = self.time;
                self.outputs_dirty = true;
                match report.warning {
                    None => Status::Ok,
                    Some(w) => self.fail(Status::Warning, F, &w),
                }
            }
            Err((status, why)) => {
                // Roll back: the state is exactly what it was before the call.
                model.clone_from(backup);
                if status == Status::Discard {
                    // The model diverged: it cannot go on from here with these parameters.
                    self.terminated = true;
                    let msg = format!(
                        "step from t = {t} by h = {h} rejected: {why}; state rolled back to t = {t}"
                    );
                    self.fail(status, F, &msg)
                } else {
                    self.fail(status, F, &why)
                }
            }
        }
    }

    /// fmi2GetRealStatus.
    pub fn real_status(&mut self, kind: i32, out: &mut f64) -> Status {
        const F: &str = "fmi2GetRealStatus";
        if let Err(s) = self.require(F, &[StepComplete, Terminated]) {
            return s;
        }
        if kind == crate::types::FMI2_LAST_SUCCESSFUL_TIME {
            *out = self.last_successful_time;
            Status::Ok
        } else {
            self.fail(
                Status::Discard,
                F,
                &format!("status kind {kind} is not provided (only fmi2LastSuccessfulTime)"),
            )
        }
    }

    /// fmi2GetBooleanStatus.
    pub fn boolean_status(&mut self, kind: i32, out: &mut bool) -> Status {
        const F: &str = "fmi2GetBooleanStatus";
        if let Err(s) = self.require(F, &[StepComplete, Terminated]) {
            return s;
        }
        if kind == crate::types::FMI2_TERMINATED {
            *out = self.terminated;
            Status::Ok
        } else {
            self.fail(
                Status::Discard,
                F,
                &format!("status kind {kind} is not provided (only fmi2Terminated)"),
            )
        }
    }

    /// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: this FMU never steps
    /// asynchronously, so none of their kinds is provided.
    pub fn no_status(&mut self, func: &str, kind: i32) -> Status {
        if let Err(s) = self.require(func, &[StepComplete, Terminated]) {
            return s;
        }
        self.fail(
            Status::Discard,
            func,
            &format!("status kind {kind} is not provided (doStep is synchronous)"),
        )
    }

    pub fn snapshot(&mut self) -> Result<Snapshot<M>, Status> {
        self.require("fmi2GetFMUstate", NOT_FATAL)?;
        Ok(Snapshot {
            state: self.state,
            start_time: self.start_time,
            stop_time: self.stop_time,
            time: self.time,
            last_successful_time: self.last_successful_time,
            terminated: self.terminated,
            values: self.values.clone(),
            model: self.model.as_deref().cloned(),
        })
    }

    /// Overwrites `snap` in place (fmi2GetFMUstate with a non-NULL state): no new allocation
    /// when the sizes match.
    pub fn snapshot_into(&mut self, snap: &mut Snapshot<M>) -> Status {
        if let Err(s) = self.require("fmi2GetFMUstate", NOT_FATAL) {
            return s;
        }
        snap.state = self.state;
        snap.start_time = self.start_time;
        snap.stop_time = self.stop_time;
        snap.time = self.time;
        snap.last_successful_time = self.last_successful_time;
        snap.terminated = self.terminated;
        snap.values.clone_from(&self.values);
        match (&mut snap.model, self.model.as_deref()) {
            (Some(dst), Some(src)) => dst.clone_from(src),
            (dst, src) => *dst = src.cloned(),
        }
        Status::Ok
    }

    pub fn restore(&mut self, snap: &Snapshot<M>) -> Status {
        if let Err(s) = self.require("fmi2SetFMUstate", NOT_FATAL) {
            return s;
        }
        if snap.values.real.len() != self.values.real.len()
            || snap.values.integer.len() != self.values.integer.len()
        {
            return self.fail(
                Status::Error,
                "fmi2SetFMUstate",
                "the FMU state does not belong to this model",
            );
        }
        self.state = snap.state;
        self.start_time = snap.start_time;
        self.stop_time = snap.stop_time;
        self.time = snap.time;
        self.last_successful_time = snap.last_successful_time;
        self.terminated = snap.terminated;
        self.values.clone_from(&snap.values);
        match (&mut self.model, &snap.model) {
            (Some(dst), Some(src)) => dst.as_mut().clone_from(src),
            (dst, src) => *dst = src.clone().map(Box::new),
        }
        match (&mut self.backup, &self.model) {
            (Some(_), Some(_)) => {}
            (b, m) => *b = m.clone(),
        }
        self.outputs_dirty = true;
        self.config_dirty = self.state == InitializationMode;
        Status::Ok
    }
}
