//! The communication step of an instance: which steps may be tried, the step with its
//! rollback (which Scheduled Execution's activation takes too, [`crate::scheduled`]), and the
//! refusal of a capability the FMU does not provide.

use crate::instance::{Instance, time_tolerance};
use crate::model::{Model, StepError};
use crate::states::Function;
use crate::status::Status;

impl<M: Model> Instance<M> {
    /// The reason why a step from `t` by `h` may not even be tried, if any.
    fn step_refusal(&self, t: f64, h: f64) -> Option<String> {
        let n = fmu_decl::number;
        if !t.is_finite() || !h.is_finite() {
            return Some(format!(
                "currentCommunicationPoint = {t} and communicationStepSize = {h} must be finite"
            ));
        }
        if h <= 0.0 {
            return Some(format!("communicationStepSize = {} must be > 0", n(h)));
        }
        if (t - self.time).abs() > time_tolerance(self.time) {
            return Some(format!(
                "currentCommunicationPoint = {} does not match the FMU's time {} (steps must be contiguous; use {} to go back)",
                n(t),
                n(self.time),
                self.name(Function::SetFMUstate)
            ));
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + time_tolerance(stop)
        {
            return Some(format!(
                "a step to {} goes beyond stopTime = {}",
                n(t + h),
                n(stop)
            ));
        }
        if let Some(fixed) = self.fixed_step
            && (h - fixed).abs() > 1e-12 * fixed
        {
            return Some(format!(
                "communicationStepSize = {} differs from the first step {} and this FMU needs a fixed step (canHandleVariableCommunicationStepSize = false)",
                n(h),
                n(fixed)
            ));
        }
        None
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        const F: Function = Function::DoStep;
        if let Err(s) = self.require(F) {
            return s;
        }
        if let Some(why) = self.step_refusal(t, h) {
            return self.fail(Status::Error, self.name(F), &why);
        }
        let n = fmu_decl::number;
        let outcome = match self.advance(F, t, h) {
            Ok(outcome) => outcome,
            Err(s) => return s,
        };
        match outcome {
            Ok(None) => Status::Ok,
            Ok(Some(w)) => self.fail(Status::Warning, self.name(F), &w),
            Err(StepError::Rejected(why)) => {
                let msg = format!(
                    "step from t = {} by h = {} not taken: {why}; the instance stays at t = {} and can go on with a shorter step",
                    n(t),
                    n(h),
                    n(t)
                );
                self.fail(Status::Discard, self.name(F), &msg)
            }
            Err(StepError::Diverged(why)) => {
                let msg = format!(
                    "step from t = {} by h = {} rejected: {why}; state rolled back to t = {}",
                    n(t),
                    n(h),
                    n(t)
                );
                self.fail(Status::Discard, self.name(F), &msg)
            }
        }
    }

    /// The model's step from `t` by `h` for the function `f` (fmi2DoStep, fmi3DoStep,
    /// fmi3ActivateModelPartition), whose checks have passed: the new time and `Ok` with the
    /// step's warning, or the model's refusal with the instance exactly as it was (a diverged
    /// one marked terminated); the outer `Err` is the logged Error of an instance without a
    /// model or backup (a bug of the layer, reported, not a panic).
    pub(crate) fn advance(
        &mut self,
        f: Function,
        t: f64,
        h: f64,
    ) -> Result<Result<Option<String>, StepError>, Status> {
        self.maybe_panic(f);
        let Some(model) = self.model.as_mut() else {
            return Err(self.no_model(f));
        };
        let outcome = if M::RESTORES_FAILED_STEPS {
            model.do_step(&self.vars, t, h)
        } else {
            let Some(backup) = self.backup.as_mut() else {
                return Err(self.fail(
                    Status::Error,
                    self.name(f),
                    "the instance has no step backup",
                ));
            };
            backup.clone_from(model);
            let outcome = model.do_step(&self.vars, t, h).and_then(|report| {
                model.health().map_err(StepError::Diverged)?;
                Ok(report)
            });
            if outcome.is_err() {
                // Roll back: the state is exactly what it was before the call.
                model.clone_from(backup);
            }
            outcome
        };
        match outcome {
            Ok(report) => {
                self.time = t + h;
                self.last_successful_time = self.time;
                self.outputs_dirty = true;
                if !M::info().capabilities.variable_step {
                    self.fixed_step = Some(h);
                }
                Ok(Ok(report.warning))
            }
            Err(e) => {
                if matches!(e, StepError::Diverged(_)) {
                    // It cannot go on from here with these parameters.
                    self.terminated = true;
                }
                Ok(Err(e))
            }
        }
    }

    /// A function whose capability is not provided: illegal call sequence in a state the
    /// standard forbids, else fmi2Error with `why`.
    pub fn unsupported(&mut self, f: Function, why: &str) -> Status {
        if let Err(s) = self.require(f) {
            return s;
        }
        self.fail(Status::Error, self.name(f), why)
    }
}
