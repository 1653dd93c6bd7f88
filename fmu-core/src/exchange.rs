//! Model Exchange (FMI 2.0 section 3) of an instance: the importer's solver owns the time and
//! the continuous states, sets them, and reads the derivatives. The continuous states are the
//! states of the model's declared derivatives, in declaration order ([`Instance::continuous`]);
//! a derivative is read from the declared variable the model writes it to, so
//! `fmi2GetDerivatives` and `fmi2GetReal` of `der(x)` give the same bits. Every value is
//! checked before anything changes: a refused call leaves the instance as it was.

use fmu_decl::Declared;

use crate::instance::Instance;
use crate::model::Model;
use crate::states::{FmiState, Function};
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
    /// Err unless `n` (the C argument `arg`) is the number of continuous states.
    fn require_count(&mut self, f: Function, arg: &str, n: usize) -> Result<(), Status> {
        let want = self.continuous.len();
        if n == want {
            return Ok(());
        }
        let why = format!("{arg} = {n}, and this FMU has {want} continuous states");
        Err(self.fail(Status::Error, self.name(f), &why))
    }

    /// The state machine's check, the vector's length, and the injected fault of `f`.
    fn prepare(&mut self, f: Function, arg: &str, n: usize) -> Result<(), Status> {
        self.require(f)?;
        self.require_count(f, arg, n)?;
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

    /// fmi2EnterEventMode.
    pub fn enter_event_mode(&mut self) -> Status {
        self.switch(Function::EnterEventMode, FmiState::EventMode)
    }

    /// fmi2NewDiscreteStates: this FMU has no discrete states and no time events, so the event
    /// iteration ends at once (the layer reports newDiscreteStatesNeeded = false and no next
    /// event time).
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
        Status::Ok
    }

    /// fmi2SetTime.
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
        self.maybe_panic(F);
        let Some(model) = self.model.as_mut() else {
            return self.no_model(F);
        };
        model.set_time(t);
        self.time = t;
        self.outputs_dirty = true;
        Status::Ok
    }

    /// fmi2SetContinuousStates: every value finite, and the model healthy with them; otherwise
    /// Error naming the state, and the states stay as they were.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        const F: Function = Function::SetContinuousStates;
        if let Err(s) = self.prepare(F, "nx", x.len()) {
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
        let Some(model) = self.model.as_mut() else {
            return self.no_model(F);
        };
        model.continuous_states(&mut self.scratch);
        model.set_continuous_states(x);
        if let Err(why) = model.health() {
            model.set_continuous_states(&self.scratch);
            return self.fail(
                Status::Error,
                self.name(F),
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
            .prepare(F, "nx", x.len())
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

    /// fmi2GetDerivatives: the declared derivatives at the present time, states and inputs.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        const F: Function = Function::GetDerivatives;
        if let Err(s) = self
            .prepare(F, "nx", dx.len())
            .and_then(|()| self.refresh_derivatives(F))
        {
            return s;
        }
        gather(&self.vars, &self.continuous, DERIVATIVE, dx);
        Status::Ok
    }

    /// Writes the declared derivatives into the variables (for fmi2GetDerivatives and a read
    /// of a derivative); a value that is not finite is an Error naming it.
    pub(crate) fn refresh_derivatives(&mut self, f: Function) -> Result<(), Status> {
        self.refresh_outputs(f)?;
        let Some(model) = self.model.as_deref_mut() else {
            return Err(self.no_model(f));
        };
        model.derivatives(&mut self.vars);
        if let Some((vr, v)) = first_non_finite(&self.vars, &self.continuous, DERIVATIVE) {
            let why = format!("`{}` = {v} is not finite", self.table[vr].name);
            return Err(self.fail(Status::Error, self.name(f), &why));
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

    /// fmi2GetEventIndicators: this FMU declares none (numberOfEventIndicators = 0).
    pub fn get_event_indicators(&mut self, n: usize) -> Status {
        const F: Function = Function::GetEventIndicators;
        if let Err(s) = self.require(F) {
            return s;
        }
        if n != 0 {
            return self.fail(
                Status::Error,
                self.name(F),
                &format!("ni = {n}, and this FMU has no event indicators"),
            );
        }
        Status::Ok
    }

    /// fmi2GetNominalsOfContinuousStates.
    pub fn get_nominals(&mut self, n: &mut [f64]) -> Status {
        if let Err(s) = self.prepare(Function::GetNominalsOfContinuousStates, "nx", n.len()) {
            return s;
        }
        M::nominals(&self.vars, n);
        Status::Ok
    }
}
