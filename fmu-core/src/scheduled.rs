//! Scheduled Execution (FMI 3.0 chapter 5) of a sampled-data model ([`Model::SCHEDULED_EXECUTION`]):
//! one periodic input clock, `sample`, and its model partition.
//!
//! The clock is `fixed` periodic (FMI 3.0 section 2.2.9): it ticks at the start time and then
//! every interval, the description's `intervalDecimal` (the default experiment's step) unless
//! the importer sets another with fmi3SetIntervalDecimal in Initialization Mode. Fixed rather
//! than constant because the sample time of these models is the importer's choice, as the
//! communication step is in Co-Simulation; fixed rather than tunable because the models have
//! no tunable parameter the interval depends on, and a sample time changed mid-run would change
//! the forward-Euler discretisation under the adaptation laws.
//!
//! fmi3ActivateModelPartition at the tick t does two things, in this order:
//! 1. the outputs for the inputs set before it, at t: what a Co-Simulation master reads at the
//!    communication point t after setting the same inputs ([`Model::calculate`]);
//! 2. the model's step from t over the interval ([`Model::do_step`], with the rollback of
//!    [`Instance::advance`]): the state a Co-Simulation fmi3DoStep(t, interval) leaves.
//!
//! The outputs then stay as computed until the next activation (FMI 3.0 section 5.2.1: the
//! activation computes the partition's variables for the activation time, and a get after a
//! set without an activation in between is not allowed). So a scheduler that sets the inputs,
//! activates and reads at each tick gets the Co-Simulation signals bit for bit. Every tick must
//! be activated, in order: an activation time other than the next tick is refused, as a
//! Co-Simulation step that does not start at the FMU's time is.

use crate::instance::{Instance, time_tolerance};
use crate::model::{Model, StepError};
use crate::states::{FmiState, Function, Interface};
use crate::status::Status;

/// The clock of a Scheduled Execution instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockState {
    /// The interval of the clock `sample` (s).
    pub interval: f64,
    /// The time of the last activation since initialisation.
    pub last_activation: Option<f64>,
    /// A value was set in Clock Activation Mode since the last activation (gets are refused
    /// until the next one).
    pub set_since_activation: bool,
}

impl ClockState {
    /// The clock as instantiated: the description's interval, never activated.
    pub fn new<M: Model>() -> Self {
        Self {
            interval: M::info().default_experiment.step,
            last_activation: None,
            set_since_activation: false,
        }
    }

    /// On leaving Initialization Mode: nothing activated yet, the interval kept.
    pub(crate) fn initialized(&mut self) {
        self.last_activation = None;
        self.set_since_activation = false;
    }
}

/// The name of the clock in the description and in messages.
pub const CLOCK_NAME: &str = "sample";

impl<M: Model> Instance<M> {
    /// The clock's state (interval, last activation).
    pub fn clock(&self) -> ClockState {
        self.clock
    }

    /// The value of the independent variable: under Scheduled Execution the time of the last
    /// activation (the start time before the first), elsewhere the FMU's time.
    pub fn current_time(&self) -> f64 {
        match (self.interface, self.clock.last_activation) {
            (Interface::ScheduledExecution, Some(t)) => t,
            _ => self.time,
        }
    }

    /// Puts back a clock state [`Instance::clock`] returned (a call refused part way).
    pub fn restore_clock(&mut self, kept: ClockState) {
        self.clock = kept;
    }

    /// fmi3SetIntervalDecimal of the clock: a positive, finite interval.
    pub fn set_clock_interval(&mut self, interval: f64) -> Status {
        const F: Function = Function::SetIntervalDecimal;
        if let Err(s) = self.require(F) {
            return s;
        }
        if !(interval.is_finite() && interval > 0.0) {
            let why = format!(
                "interval {} of clock `{CLOCK_NAME}` must be a positive finite number of seconds",
                fmu_decl::number(interval)
            );
            return self.fail(Status::Error, self.name(F), &why);
        }
        self.clock.interval = interval;
        Status::Ok
    }

    /// Why a get is not allowed now, if it is not: in Clock Activation Mode after a set without
    /// an activation in between (FMI 3.0 section 5.2.1).
    pub(crate) fn get_refusal(&self) -> Option<String> {
        (self.state == FmiState::ClockActivationMode && self.clock.set_since_activation).then(|| {
            format!(
                "illegal call sequence: a get after a set without {} in between (FMI 3.0 section 5.2.1): the outputs are computed by the activation",
                self.name(Function::ActivateModelPartition)
            )
        })
    }

    /// Records a set in Clock Activation Mode (the next get must follow an activation).
    pub(crate) fn note_set(&mut self) {
        if self.state == FmiState::ClockActivationMode {
            self.clock.set_since_activation = true;
        }
    }

    /// The reason why an activation at `t` may not be computed, if any.
    fn activation_refusal(&self, t: f64) -> Option<String> {
        let n = fmu_decl::number;
        if !t.is_finite() {
            return Some(format!("activationTime = {t} must be finite"));
        }
        if (t - self.time).abs() > time_tolerance(self.time) {
            let what = match self.clock.last_activation {
                Some(last) if t <= last => format!(
                    "activation times must increase strictly (the last was {})",
                    n(last)
                ),
                _ => format!(
                    "clock `{CLOCK_NAME}` ticks every {} s from the start time {}, each tick activated in order",
                    n(self.clock.interval),
                    n(self.start_time)
                ),
            };
            return Some(format!(
                "activationTime = {} is not the next tick of clock `{CLOCK_NAME}` at {}: {what}",
                n(t),
                n(self.time)
            ));
        }
        if let Some(stop) = self.stop_time
            && t > stop + time_tolerance(stop)
        {
            return Some(format!(
                "activationTime = {} is beyond stopTime = {}",
                n(t),
                n(stop)
            ));
        }
        None
    }

    /// fmi3ActivateModelPartition of the clock at `t`: the outputs at t for the inputs set, then
    /// the step over the interval. A refused or failed activation changes nothing and is an
    /// Error (FMI 3.0 section 5.2.1: in Scheduled Execution a Discard is treated as an Error).
    pub fn activate(&mut self, t: f64) -> Status {
        const F: Function = Function::ActivateModelPartition;
        if let Err(s) = self.require(F) {
            return s;
        }
        if let Some(why) = self.activation_refusal(t) {
            return self.fail(Status::Error, self.name(F), &why);
        }
        let recalculated = self.outputs_dirty;
        if let Err(s) = self.refresh_outputs(F) {
            return s;
        }
        let h = self.clock.interval;
        let outcome = match self.advance(F, t, h) {
            Ok(outcome) => outcome,
            Err(s) => return s,
        };
        let n = fmu_decl::number;
        let why = match outcome {
            Ok(warning) => {
                // The outputs stay those of the tick until the next activation.
                self.outputs_dirty = false;
                self.clock.last_activation = Some(t);
                self.clock.set_since_activation = false;
                return match warning {
                    None => Status::Ok,
                    Some(w) => self.fail(Status::Warning, self.name(F), &w),
                };
            }
            Err(StepError::Rejected(why)) => why,
            Err(StepError::Diverged(why)) => why,
        };
        if recalculated {
            // Put back what the outputs were before this call.
            crate::access::put_back(&self.outputs, &mut self.vars, &self.saved_outputs);
            self.outputs_dirty = true;
        }
        let msg = format!(
            "the partition of clock `{CLOCK_NAME}` at t = {} over its interval {} s was not computed: {why}; its state and outputs are rolled back to before the call",
            n(t),
            n(h)
        );
        self.fail(Status::Error, self.name(F), &msg)
    }
}
