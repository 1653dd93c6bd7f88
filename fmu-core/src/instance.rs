//! One FMU instance: the state machine of its interface (Co-Simulation, Model Exchange or
//! Scheduled Execution) over a [`Model`], in safe Rust, for the FMI version it was created
//! through. The layers fmi2-export and fmi3-export turn C calls into calls of
//! these methods; getters and setters are in [`crate::io`], the step and its rollback in
//! [`crate::step`], the guard every entry point passes in [`crate::guard`].
//!
//! Policy for bad input (a value reference that does not exist, a NaN, a parameter outside its
//! bounds, a call in the wrong state, a step that does not start at the FMU's time): the call
//! returns Error, logs `<function>: <reason>` naming the variable (if logging is on), and changes
//! no value. Under FMI 2.0 the instance stays where it was and usable; under FMI 3.0 it enters
//! Terminated, as that standard says ([`Instance::returned`]), from where fmi3Reset or
//! fmi3SetFMUState go on. A step the model cannot take, or whose result leaves the model's
//! healthy range, returns Discard and is rolled back. Only a panic makes the instance fatal.

use std::ffi::CString;
use std::sync::Arc;

use fmu_decl::Variable;

use crate::logger::Logger;
use crate::model::Model;
use crate::states::{FmiState, Function, Interface, Version};
use crate::status::Status;
use FmiState::*;

/// Relative and absolute tolerance on a communication point (libcosim counts time in integer
/// nanoseconds, so its points differ from accumulated doubles by up to ~1e-9 s).
pub fn time_tolerance(t: f64) -> f64 {
    1e-9 * (1.0 + t.abs())
}

pub struct Instance<M: Model> {
    pub(crate) log: Logger,
    /// The FMI version whose functions created the instance (names in messages, state table).
    pub(crate) version: Version,
    /// Co-Simulation or Model Exchange, as instantiated.
    pub(crate) interface: Interface,
    /// Model Exchange: (state, derivative) value references of the continuous states, in the
    /// order of the state vector.
    pub(crate) continuous: Box<[(usize, usize)]>,
    /// Pre-allocated room for one state vector (to put back states the model refuses).
    pub(crate) scratch: Box<[f64]>,
    /// Pre-allocated room for the state vector an fmi3SetFloat64 of some of its elements makes.
    pub(crate) next_states: Box<[f64]>,
    /// Model Exchange: the earliest time fmi3SetTime may go to (FMI 3.0 section 3.2.1: the start
    /// time, the time of the second-last fmi3CompletedIntegratorStep, the time of the last
    /// fmi3EnterEventMode, whichever is latest).
    pub(crate) earliest_time: f64,
    /// Model Exchange: the time of the last completed integrator step since the last event.
    pub(crate) completed_step: Option<f64>,
    pub(crate) state: FmiState,
    pub(crate) guid: String,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    pub(crate) time: f64,
    /// The model's variable table, indexed by value reference. Owned by the instance (not a
    /// static cache), so nothing of it outlives fmi2FreeInstance.
    pub(crate) table: Arc<[Variable]>,
    /// The value references of what [`Model::calculate`] writes (the outputs, and locals that
    /// are neither a continuous state nor a derivative), checked after every calculation.
    pub(crate) outputs: Box<[usize]>,
    /// For each value reference, its position in the state vector if it is a continuous state.
    pub(crate) state_position: Box<[Option<usize>]>,
    /// Every variable's value (parameters and inputs as set, outputs as last calculated).
    pub(crate) vars: M::Vars,
    /// Pre-allocated room for the values of `outputs`, to undo a calculation whose outputs are
    /// not finite.
    pub(crate) saved_outputs: Box<[crate::access::Kept]>,
    pub(crate) model: Option<Box<M>>,
    /// Pre-allocated copy of the model, so a failed step is rolled back without allocating.
    pub(crate) backup: Option<Box<M>>,
    /// Outputs in `vars` are stale (an input or the state changed since the last calculate).
    pub(crate) outputs_dirty: bool,
    /// In initialisation mode: a parameter or input changed since the model was configured.
    pub(crate) config_dirty: bool,
    pub(crate) terminated: bool,
    pub(crate) last_successful_time: f64,
    /// Without `canHandleVariableCommunicationStepSize`: the step every fmi2DoStep must use.
    pub(crate) fixed_step: Option<f64>,
    /// The strings the last fmi2GetString handed out (valid until the next call).
    pub(crate) strings: Vec<CString>,
    /// Where the importer unpacked the FMU's `resources/` folder, if it said.
    pub(crate) resources: Option<std::path::PathBuf>,
    /// Scheduled Execution: the clock's interval and what the last activation left
    /// ([`crate::scheduled`]).
    pub(crate) clock: crate::scheduled::ClockState,
}

impl<M: Model> Instance<M> {
    /// An FMI 2.0 instance.
    pub fn new(log: Logger, guid: String) -> Self {
        Self::new_for(Version::Fmi2, Interface::CoSimulation, log, guid)
    }

    /// An instance of `interface` created through the functions of FMI version `version` (a
    /// Model Exchange one only of a model that has it, [`Model::MODEL_EXCHANGE`]: the layer
    /// checks before); `guid` is the GUID (FMI 2.0) or instantiation token (FMI 3.0) its
    /// snapshots carry.
    pub fn new_for(version: Version, interface: Interface, log: Logger, guid: String) -> Self {
        let info = M::info();
        let table: Arc<[Variable]> = fmu_decl::build_table::<M::Vars>().into();
        let continuous: Box<[(usize, usize)]> = fmu_decl::continuous_states(&table)
            .expect("the declaration is checked when the description is built")
            .into();
        let mut state_position = vec![None; table.len()];
        for (k, &(s, _)) in continuous.iter().enumerate() {
            state_position[s] = Some(k);
        }
        let outputs: Box<[usize]> = (0..table.len())
            .filter(|&i| table[i].is_calculated())
            .filter(|&i| table[i].derivative_of.is_none())
            .filter(|&i| {
                table[i].causality == fmu_decl::Causality::Output || state_position[i].is_none()
            })
            .collect();
        let saved_outputs = vec![crate::access::Kept::None; outputs.len()].into();
        let scratch = vec![0.0; continuous.len()].into();
        let next_states = vec![0.0; continuous.len()].into();
        let mut i = Self {
            log,
            version,
            interface,
            continuous,
            scratch,
            next_states,
            earliest_time: 0.0,
            completed_step: None,
            state: Instantiated,
            guid,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            table,
            outputs,
            state_position: state_position.into(),
            vars: M::Vars::default(),
            saved_outputs,
            model: None,
            backup: None,
            outputs_dirty: true,
            config_dirty: true,
            terminated: false,
            last_successful_time: 0.0,
            fixed_step: None,
            strings: Vec::new(),
            resources: None,
            clock: crate::scheduled::ClockState::new::<M>(),
        };
        i.event(&format!(
            "instantiated {} ({}) for {}",
            info.model_name,
            info.model_identifier,
            interface.name()
        ));
        i
    }

    pub fn state(&self) -> FmiState {
        self.state
    }

    pub fn version(&self) -> Version {
        self.version
    }

    /// The interface the instance was instantiated for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// True once a step diverged: the instance cannot go on with these parameters.
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// The end of the last step taken (the start time before the first).
    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    /// The number of declared variables (value references 0 to len - 1).
    pub fn variable_count(&self) -> usize {
        self.table.len()
    }

    /// The C name of `f` in this instance's FMI version.
    pub fn name(&self, f: Function) -> &'static str {
        f.name_in(self.version)
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn vars(&self) -> &M::Vars {
        &self.vars
    }

    /// Logs `msg` as a life-cycle event (category logEvents).
    pub fn event(&mut self, msg: &str) {
        if self.log.is_enabled(Status::Ok) {
            self.log.log(Status::Ok, msg);
        }
    }

    /// Logs `<func>: <msg>` with `status` and returns it.
    pub fn fail(&mut self, status: Status, func: &str, msg: &str) -> Status {
        self.log.log(status, &format!("{func}: {msg}"));
        status
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        if let Err(s) = self.require(Function::SetDebugLogging) {
            return s;
        }
        if categories.is_empty() {
            self.log.set_all(on);
            return Status::Ok;
        }
        match self.log.set_categories(on, categories) {
            Ok(()) => Status::Ok,
            Err(why) => self.fail(Status::Error, self.name(Function::SetDebugLogging), &why),
        }
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        const F: Function = Function::SetupExperiment;
        if let Err(s) = self.require(F) {
            return s;
        }
        self.apply_experiment(F, tolerance, start, stop)
    }

    /// fmi3EnterInitializationMode: the experiment, then initialisation mode; a refused
    /// experiment leaves the instance in Instantiated, as it was.
    pub fn enter_initialization_mode_with(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        const F: Function = Function::EnterInitializationMode;
        if let Err(s) = self.require(F) {
            return s;
        }
        match self.apply_experiment(F, tolerance, start, stop) {
            Status::Ok => self.enter_initialization_mode(),
            refused => refused,
        }
    }

    /// Checks and takes the experiment's times; a refusal is logged under `f`'s name.
    fn apply_experiment(
        &mut self,
        f: Function,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        let n = fmu_decl::number;
        let why = if !start.is_finite() {
            Some(format!("startTime = {start} is not a finite number"))
        } else if let Some(stop) = stop.filter(|s| !(s.is_finite() && *s >= start)) {
            Some(format!(
                "stopTime = {} must be finite and >= startTime = {}",
                n(stop),
                n(start)
            ))
        } else {
            tolerance
                .filter(|t| !(t.is_finite() && *t > 0.0))
                .map(|t| format!("tolerance = {} must be a positive number", n(t)))
        };
        if let Some(why) = why {
            return self.fail(Status::Error, self.name(f), &why);
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        self.config_dirty = true;
        self.outputs_dirty = true;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.require(Function::EnterInitializationMode) {
            return s;
        }
        self.state = InitializationMode;
        self.time = self.start_time;
        self.config_dirty = true;
        self.outputs_dirty = true;
        Status::Ok
    }

    /// Sets where the FMU's `resources/` files are (from the instantiation's resource location).
    pub fn set_resources(&mut self, folder: Option<std::path::PathBuf>) {
        self.resources = folder;
    }

    /// The environment the model is configured in.
    pub(crate) fn environment(&self) -> crate::model::Environment<'_> {
        crate::model::Environment {
            resources: self.resources.as_deref(),
            interface: self.interface,
        }
    }

    /// A model built from the present values, or the logged error naming the parameter. The
    /// rules are checked on leaving initialisation mode and whenever an output is read in it;
    /// a refusal in a getter says so.
    pub(crate) fn configured(&mut self, f: Function) -> Result<Box<M>, Status> {
        match M::configure_in(&self.vars, self.start_time, &self.environment()) {
            Ok(m) => Ok(Box::new(m)),
            Err(e) if f == Function::ExitInitializationMode => {
                Err(self.fail(Status::Error, self.name(f), &e.0))
            }
            Err(e) => {
                let why = format!(
                    "the outputs cannot be calculated in initialisation mode: {} (the parameters' rules are checked when an output is read here and at {})",
                    e.0,
                    self.name(Function::ExitInitializationMode)
                );
                Err(self.fail(Status::Error, self.name(f), &why))
            }
        }
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        const F: Function = Function::ExitInitializationMode;
        if let Err(s) = self.require(F) {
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
        self.backup = if M::RESTORES_FAILED_STEPS {
            None
        } else {
            self.model.clone()
        };
        self.state = self.interface.initialized();
        self.time = self.start_time;
        self.last_successful_time = self.start_time;
        self.earliest_time = self.start_time;
        self.completed_step = None;
        self.terminated = false;
        self.fixed_step = None;
        self.clock.initialized();
        self.event("initialized");
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.require(Function::Terminate) {
            return s;
        }
        self.state = Terminated;
        self.event("terminated");
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.require(Function::Reset) {
            return s;
        }
        self.state = Instantiated;
        self.vars = M::Vars::default();
        self.model = None;
        self.backup = None;
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.terminated = false;
        self.last_successful_time = 0.0;
        self.earliest_time = 0.0;
        self.completed_step = None;
        self.fixed_step = None;
        self.clock = crate::scheduled::ClockState::new::<M>();
        self.outputs_dirty = true;
        self.config_dirty = true;
        self.event("reset to the instantiated state with start values");
        Status::Ok
    }

    /// Makes the outputs in `vars` current: in initialisation mode from a model configured
    /// with the present values, later from the running model. Outputs must come out finite.
    /// On failure nothing changes: the previous provisional model and output values come back.
    pub(crate) fn refresh_outputs(&mut self, f: Function) -> Result<(), Status> {
        let reconfigure =
            self.state == InitializationMode && (self.config_dirty || self.model.is_none());
        if !reconfigure && !self.outputs_dirty {
            return Ok(());
        }
        let previous = if reconfigure {
            let fresh = self.configured(f)?;
            Some(self.model.replace(fresh))
        } else {
            None
        };
        let Some(model) = self.model.as_mut() else {
            return Err(self.fail(
                Status::Error,
                self.name(f),
                "outputs are not available before initialisation",
            ));
        };
        crate::access::keep(&self.outputs, &self.vars, &mut self.saved_outputs);
        model.calculate(&mut self.vars);
        if let Some(msg) =
            crate::access::non_finite_output::<M>(&self.table, &self.outputs, &self.vars)
        {
            crate::access::put_back(&self.outputs, &mut self.vars, &self.saved_outputs);
            if let Some(previous) = previous {
                self.model = previous;
            }
            return Err(self.fail(Status::Error, self.name(f), &msg));
        }
        if reconfigure {
            self.config_dirty = false;
        }
        self.outputs_dirty = false;
        Ok(())
    }
}
