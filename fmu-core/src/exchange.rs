//! Model Exchange (FMI 2.0 section 3, FMI 3.0 section 3) of an instance: the importer's solver
//! owns the time and the continuous states, sets them, and reads the derivatives. The
//! continuous states are the states of the model's declared derivatives, in declaration order
//! ([`Instance::continuous`]); a derivative is read from the declared variable the model writes
//! it to, so `fmi2GetDerivatives` and `fmi2GetReal` of `der(x)` give the same bits. Every value
//! is checked before anything changes: a refused call leaves the instance as it was. Where the
//! two versions' texts differ (which states fmi3SetTime may go back to, fmi3Discard for states
//! the model rejects, continuous states set by fmi3SetFloat64), the instance's version decides.

use fmu_decl::Declared;

use crate::access::CValue;
use crate::instance::Instance;
use crate::model::Model;
use crate::states::{FmiState, Function, Version};
use crate::status::Status;

/// The run of continuous variables from pair `k` on: the value reference `pick(pairs[k])` and
/// how many of the following pairs continue it in the same field of `vars` (a state vector and
/// its derivatives are declared as arrays, so a few runs cover them).
fn run_at<V: Declared>(
    vars: &V,
    pairs: &[(usize, usize)],
    pick: fn(&(usize, usize)) -> usize,
    k: usize,
) -> (usize, usize) {
    let first = pick(&pairs[k]);
    let held = vars
        .reals(first)
        .expect("a continuous state or derivative is a declared Real")
        .len();
    let mut n = 1;
    while k + n < pairs.len() && n < held && pick(&pairs[k + n]) == first + n {
        n += 1;
    }
    (first, n)
}

/// The Reals of `vars` at `pick(pairs[k])` into `out[k]`.
fn gather<V: Declared>(
    vars: &V,
    pairs: &[(usize, usize)],
    pick: fn(&(usize, usize)) -> usize,
    out: &mut [f64],
) {
    let mut k = 0;
    while k < pairs.len() {
        let (vr, n) = run_at(vars, pairs, pick, k);
        out[k..k + n].copy_from_slice(&vars.reals(vr).expect("a declared Real")[..n]);
        k += n;
    }
}

/// `x[k]` into the Reals of `vars` at `pick(pairs[k])`.
fn scatter<V: Declared>(
    vars: &mut V,
    pairs: &[(usize, usize)],
    pick: fn(&(usize, usize)) -> usize,
    x: &[f64],
) {
    let mut k = 0;
    while k < pairs.len() {
        let (vr, n) = run_at(vars, pairs, pick, k);
        vars.reals_mut(vr).expect("a declared Real")[..n].copy_from_slice(&x[k..k + n]);
        k += n;
    }
}

/// The first of the Reals of `vars` at `pick(pairs[k])` that is not finite: its value
/// reference and value.
fn first_non_finite<V: Declared>(
    vars: &V,
    pairs: &[(usize, usize)],
    pick: fn(&(usize, usize)) -> usize,
) -> Option<(usize, f64)> {
    let mut k = 0;
    while k < pairs.len() {
        let (vr, n) = run_at(vars, pairs, pick, k);
        let run = &vars.reals(vr).expect("a declared Real")[..n];
        if let Some(j) = run.iter().position(|v| !v.is_finite()) {
            return Some((vr + j, run[j]));
        }
        k += n;
    }
    None
}

const STATE: fn(&(usize, usize)) -> usize = |p| p.0;
const DERIVATIVE: fn(&(usize, usize)) -> usize = |p| p.1;

impl<M: Model> Instance<M> {
    /// Err unless `n` (the C argument giving a state vector's length) is the number of
    /// continuous states.
    fn require_count(&mut self, f: Function, n: usize) -> Result<(), Status> {
        let want = self.continuous.len();
        if n == want {
            return Ok(());
        }
        let arg = match self.version {
            Version::Fmi2 => "nx",
            Version::Fmi3 => "nContinuousStates",
        };
        let why = format!("{arg} = {n}, and this FMU has {want} continuous states");
        Err(self.fail(Status::Error, self.name(f), &why))
    }

    /// The state machine's check, the vector's length, and the injected fault of `f`.
    fn prepare(&mut self, f: Function, n: usize) -> Result<(), Status> {
        self.require(f)?;
        self.require_count(f, n)?;
        self.maybe_panic(f);
        Ok(())
    }

    /// The state machine's check of `f`, then state `to`.
    fn switch(&mut self, f: Function, to: FmiState) -> Status {
        if let Err(s) = self.require(f) {
            return s;
        }
        self.state = to;
        Status::Ok
    }

    /// fmi2EnterEventMode, fmi3EnterEventMode: from here on fmi3SetTime may not go back before
    /// the event.
    pub fn enter_event_mode(&mut self) -> Status {
        let s = self.switch(Function::EnterEventMode, FmiState::EventMode);
        if s == Status::Ok {
            self.earliest_time = self.earliest_time.max(self.time);
            self.completed_step = None;
        }
        s
    }

    /// fmi2NewDiscreteStates, fmi3UpdateDiscreteStates: this FMU has no discrete states and no
    /// time events, so the event iteration ends at once (the layer reports that no update is
    /// needed, nothing changed and no next event time).
    pub fn new_discrete_states(&mut self) -> Status {
        match self.require(Function::NewDiscreteStates) {
            Ok(()) => Status::Ok,
            Err(s) => s,
        }
    }

    /// fmi2EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) -> Status {
        self.switch(
            Function::EnterContinuousTimeMode,
            FmiState::ContinuousTimeMode,
        )
    }

    /// fmi2CompletedIntegratorStep: the solver accepted a step at the present time. No step
    /// event is ever asked for; a state that has left the model's healthy range is an Error
    /// naming why (the solver's step is the importer's to undo).
    pub fn completed_integrator_step(&mut self) -> Status {
        const F: Function = Function::CompletedIntegratorStep;
        if let Err(s) = self.require(F) {
            return s;
        }
        self.maybe_panic(F);
        let health = match self.model.as_deref() {
            Some(m) => m.health(),
            None => return self.no_model(F),
        };
        if let Err(why) = health {
            return self.fail(Status::Error, self.name(F), &why);
        }
        self.last_successful_time = self.time;
        if let Some(previous) = self.completed_step.replace(self.time) {
            self.earliest_time = self.earliest_time.max(previous);
        }
        Status::Ok
    }

    /// fmi2SetTime, fmi3SetTime. FMI 3.0 (section 3.2.1) bounds how far back it may go: not
    /// before the start time, the time of the second-last fmi3CompletedIntegratorStep or that of
    /// the last fmi3EnterEventMode ([`Instance::earliest_time`]); FMI 2.0 states no bound.
    pub fn set_time(&mut self, t: f64) -> Status {
        const F: Function = Function::SetTime;
        if let Err(s) = self.require(F) {
            return s;
        }
        if !t.is_finite() {
            return self.fail(
                Status::Error,
                self.name(F),
                &format!("time = {t} is not a finite number"),
            );
        }
        if self.version == Version::Fmi3 && t < self.earliest_time {
            let n = fmu_decl::number;
            let why = format!(
                "time = {} is before {}, the latest of the start time, the second-last {} and the last {} (FMI 3.0 section 3.2.1)",
                n(t),
                n(self.earliest_time),
                self.name(Function::CompletedIntegratorStep),
                self.name(Function::EnterEventMode)
            );
            return self.fail(Status::Error, self.name(F), &why);
        }
        self.maybe_panic(F);
        let Some(model) = self.model.as_mut() else {
            return self.no_model(F);
        };
        model.set_time(t);
        self.time = t;
        self.outputs_dirty = true;
        Status::Ok
    }

    /// fmi2SetContinuousStates, fmi3SetContinuousStates: every value finite, and the model
    /// healthy with them; otherwise the states stay as they were, with Error naming the state
    /// that is not finite, or the status [`Version::rejected_evaluation`] says naming why the
    /// model rejects them.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        const F: Function = Function::SetContinuousStates;
        if let Err(s) = self.prepare(F, x.len()) {
            return s;
        }
        if let Some((k, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            let name = self.table[self.continuous[k].0].name;
            return self.fail(
                Status::Error,
                self.name(F),
                &format!("x[{k}] (`{name}`) = {v} is not finite"),
            );
        }
        self.load_states(F, x)
    }

    /// fmi3SetFloat64 of continuous states (FMI 3.0 allows it in Event and Continuous-Time
    /// Mode): the model's state vector with the states among `vrs` replaced by their checked
    /// `vals`, taken or refused as a whole, as fmi3SetContinuousStates takes one.
    pub(crate) fn set_some_states<T: CValue>(
        &mut self,
        f: Function,
        vrs: &[u32],
        vals: &[T],
    ) -> Status {
        let Some(model) = self.model.as_deref() else {
            return self.no_model(f);
        };
        let mut x = std::mem::take(&mut self.next_states);
        model.continuous_states(&mut x);
        for (&vr, &v) in vrs.iter().zip(vals) {
            let value = v.to_value().ok().and_then(|v| v.as_f64());
            if let (Some(k), Some(value)) = (self.state_position[vr as usize], value) {
                x[k] = value;
            }
        }
        let s = self.load_states(f, &x);
        self.next_states = x;
        s
    }

    /// The finite state vector `x` into the model, kept only if the model stays healthy.
    fn load_states(&mut self, f: Function, x: &[f64]) -> Status {
        let Some(model) = self.model.as_mut() else {
            return self.no_model(f);
        };
        model.continuous_states(&mut self.scratch);
        model.set_continuous_states(x);
        if let Err(why) = model.health() {
            model.set_continuous_states(&self.scratch);
            return self.fail(
                self.version.rejected_evaluation(),
                self.name(f),
                &format!("the states are refused: {why}"),
            );
        }
        self.outputs_dirty = true;
        Status::Ok
    }

    /// fmi2GetContinuousStates (in initialisation mode, of the model configured from the
    /// present values).
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        const F: Function = Function::GetContinuousStates;
        if let Err(s) = self
            .prepare(F, x.len())
            .and_then(|()| self.refresh_outputs(F))
        {
            return s;
        }
        match self.model.as_deref() {
            Some(m) => {
                m.continuous_states(x);
                Status::Ok
            }
            None => self.no_model(F),
        }
    }

    /// fmi2GetDerivatives, fmi3GetContinuousStateDerivatives: the declared derivatives at the
    /// present time, states and inputs.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        const F: Function = Function::GetDerivatives;
        if let Err(s) = self
            .prepare(F, dx.len())
            .and_then(|()| self.refresh_derivatives(F))
        {
            return s;
        }
        gather(&self.vars, &self.continuous, DERIVATIVE, dx);
        Status::Ok
    }

    /// Writes the declared derivatives into the variables (for fmi2GetDerivatives and a read
    /// of a derivative); a value that is not finite is refused naming it, with the status
    /// [`Version::rejected_evaluation`] gives.
    pub(crate) fn refresh_derivatives(&mut self, f: Function) -> Result<(), Status> {
        self.refresh_outputs(f)?;
        let Some(model) = self.model.as_deref_mut() else {
            return Err(self.no_model(f));
        };
        model.derivatives(&mut self.vars);
        if let Some((vr, v)) = first_non_finite(&self.vars, &self.continuous, DERIVATIVE) {
            let why = format!("`{}` = {v} is not finite", self.table[vr].name);
            let status = self.version.rejected_evaluation();
            return Err(self.fail(status, self.name(f), &why));
        }
        Ok(())
    }

    /// Writes the continuous states into their variables (for a read of one: in either
    /// interface a state variable reads the model's state, not a copy calculate keeps).
    pub(crate) fn refresh_states(&mut self, f: Function) -> Result<(), Status> {
        self.refresh_outputs(f)?;
        let Some(model) = self.model.as_deref() else {
            return Err(self.no_model(f));
        };
        model.continuous_states(&mut self.scratch);
        scatter(&mut self.vars, &self.continuous, STATE, &self.scratch);
        Ok(())
    }

    /// fmi2GetEventIndicators, fmi3GetEventIndicators: this FMU declares none
    /// (numberOfEventIndicators = 0, no `EventIndicator` element).
    pub fn get_event_indicators(&mut self, n: usize) -> Status {
        const F: Function = Function::GetEventIndicators;
        if let Err(s) = self.require(F) {
            return s;
        }
        if n != 0 {
            return self.fail(
                Status::Error,
                self.name(F),
                &format!(
                    "{} = {n}, and this FMU has no event indicators",
                    match self.version {
                        Version::Fmi2 => "ni",
                        Version::Fmi3 => "nEventIndicators",
                    }
                ),
            );
        }
        Status::Ok
    }

    /// fmi2GetNominalsOfContinuousStates, fmi3GetNominalsOfContinuousStates.
    pub fn get_nominals(&mut self, n: &mut [f64]) -> Status {
        if let Err(s) = self.prepare(Function::GetNominalsOfContinuousStates, n.len()) {
            return s;
        }
        M::nominals(&self.vars, n);
        Status::Ok
    }

    /// fmi3GetNumberOfContinuousStates, fmi3GetNumberOfEventIndicators: the counts the model
    /// description gives (this FMU has no structural parameters that could change them).
    pub fn get_number_of(&mut self, f: Function) -> Result<usize, Status> {
        self.require(f)?;
        Ok(match f {
            Function::GetNumberOfContinuousStates => self.continuous.len(),
            _ => 0,
        })
    }
}
