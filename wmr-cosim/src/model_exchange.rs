//! The Model Exchange master (`wmr-cosim --interface me`): every component's continuous states
//! integrated together, in one vector, by classical RK4 at the fixed step `--step`
//! ([`wmr_model::ode::Rk4`]), so the continuous-time closed loop the paper analyses runs from
//! the FMUs. At each stage every FMU gets the stage's time and its part of the states, the
//! system's Gauss-Seidel exchange passes the outputs to the inputs, and the derivatives are
//! read; after each step every FMU is told the step completed. The signals are recorded at
//! every step, with the names a Co-Simulation run gives them.
//!
//! What the master does not do, and refuses: an FMU without Model Exchange (the sensor is
//! sampled by nature and has Co-Simulation only), an input set after its component was read
//! that one of its outputs depends on directly (the exchange would read a stale output), and
//! events: none of the project's FMUs has event indicators or time events, and an FMU that asks
//! for event mode or termination ends the run with an error.

use fmi::EventFlags;
use fmi::fmi2::instance::{Common, InstanceME, ModelExchange};
use wmr_model::ode::Rk4;
use wmr_system::{Call, Scheme, System, Wiring};

use crate::{Fmu, Member, Read, Trace, UsageError, err_of};

/// The instances of a Model Exchange run, their wiring, and where each one's states sit in
/// the state vector.
struct Loop {
    members: Vec<Member<InstanceME>>,
    wiring: Wiring,
    /// Per member, the range of its continuous states.
    ranges: Vec<std::ops::Range<usize>>,
}

impl Loop {
    /// Every member at time `t` with its part of the states `x`, then the exchange.
    fn load(&mut self, t: f64, x: &[f64]) -> Result<(), UsageError> {
        for (m, r) in self.members.iter_mut().zip(&self.ranges) {
            let s = m.inst.set_time(t);
            m.check("fmi2SetTime", s)?;
            if !r.is_empty() {
                let s = m.inst.set_continuous_states(&x[r.clone()]);
                m.check("fmi2SetContinuousStates", s)?;
            }
        }
        self.wiring.exchange(&mut self.members).map_err(err_of)
    }

    /// The derivatives at `t`, `x` into `dx`.
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), UsageError> {
        self.load(t, x)?;
        for (m, r) in self.members.iter_mut().zip(&self.ranges) {
            if !r.is_empty() {
                let s = m.inst.get_derivatives(&mut dx[r.clone()]);
                m.check("fmi2GetDerivatives", s)?;
            }
        }
        Ok(())
    }
}

/// Refuses a system this master cannot run: a component without Model Exchange, or an input
/// set after its component was read that one of its outputs depends on.
fn check(system: &System, fmus: &[Fmu], wiring: &Wiring) -> Result<(), UsageError> {
    for (c, f) in system.components.iter().zip(fmus) {
        if f.md.fmi_version.starts_with("3.") {
            return Err(UsageError(format!(
                "--interface me: component {} ({}.fmu) is FMI {}; this Model Exchange master runs FMI 2.0 FMUs (the FMI 2.0 build of the same model, target/fmu/, has the same interface)",
                c.name, c.fmu, f.md.fmi_version
            )));
        }
        if f.md.model_exchange.is_none() {
            return Err(UsageError(format!(
                "--interface me: component {} ({}.fmu) has no Model Exchange interface",
                c.name, c.fmu
            )));
        }
    }
    let calls = wiring.calls(Scheme::GaussSeidel);
    let mut read = vec![false; fmus.len()];
    for call in calls {
        match call {
            Call::Get { component, .. } => read[component] = true,
            Call::Set { component, vrs, .. } if read[component] => {
                let md = &fmus[component].md;
                let index = |vr: u32| {
                    md.model_variables
                        .variables
                        .iter()
                        .position(|v| v.value_reference == vr && v.causality == "input")
                        .map(|i| i as u32 + 1)
                };
                let outputs = md.model_structure.outputs.iter().flat_map(|u| &u.unknowns);
                for out in outputs {
                    let hit = vrs.iter().find(|&&vr| match &out.dependencies {
                        None => true,
                        Some(deps) => index(vr).is_some_and(|i| deps.contains(&i)),
                    });
                    if let Some(&vr) = hit {
                        let name = |i: u32| &md.model_variables.variables[i as usize - 1].name;
                        let input = index(vr).map_or("?", |i| name(i));
                        return Err(UsageError(format!(
                            "--interface me: {}'s output {} depends on its input {input}, which is set after {} is read (order the components so that an input is set before its component is read)",
                            system.components[component].name,
                            name(out.index),
                            system.components[component].name
                        )));
                    }
                }
            }
            Call::Set { .. } => {}
        }
    }
    Ok(())
}

/// Runs `system` from its start to `stop` as one continuous-time model: RK4 at the fixed step
/// `step` over every component's Model Exchange interface, the parameters of set `set` and
/// the items `sets` applied as in a Co-Simulation run; every Real output recorded at every step.
pub fn run(
    system: &System,
    fmus: &[Fmu],
    stop: f64,
    step: f64,
    set: &str,
    sets: &[String],
) -> Result<Trace, UsageError> {
    let (bindings, times) = crate::prepare(system, stop, step, set, sets)?;
    let (wiring, read) = crate::wiring(system, fmus, Read::All)?;
    check(system, fmus, &wiring)?;
    let call = |f: &Fmu| f.named("fmi2Instantiate", "fmi3InstantiateModelExchange");
    let members = crate::members::instantiate(system, fmus, call, |f, name| match &f.import {
        crate::Import::V2(i) => i
            .instantiate_me(name, false, true)
            .map_err(|e| e.to_string()),
        crate::Import::V3(_) => Err("this Model Exchange master runs FMI 2.0 FMUs".to_string()),
    })?;
    let mut lp = Loop {
        members,
        wiring,
        ranges: Vec::new(),
    };
    let stop_time = times.last().copied();
    crate::initialize(
        &mut lp.members,
        &mut lp.wiring,
        (system, fmus),
        &bindings,
        stop_time,
    )?;
    // Event mode after initialisation: the event iteration, then continuous time.
    let mut n = 0;
    for (m, f) in lp.members.iter_mut().zip(fmus) {
        let mut flags = EventFlags::default();
        loop {
            let r = m.inst.new_discrete_states(&mut flags);
            m.check("fmi2NewDiscreteStates", r)?;
            if flags.terminate_simulation {
                return Err(UsageError(format!(
                    "{} asked to terminate at the start",
                    m.name
                )));
            }
            if !flags.discrete_states_need_update {
                break;
            }
        }
        let r = m.inst.enter_continuous_time_mode();
        m.check("fmi2EnterContinuousTimeMode", r)?;
        let nx =
            f.md.model_structure
                .derivatives
                .as_ref()
                .map_or(0, |d| d.unknowns.len());
        lp.ranges.push(n..n + nx);
        n += nx;
    }
    let mut x = vec![0.0; n];
    for (m, r) in lp.members.iter_mut().zip(&lp.ranges) {
        if !r.is_empty() {
            let s = m.inst.get_continuous_states(&mut x[r.clone()]);
            m.check("fmi2GetContinuousStates", s)?;
        }
    }
    let mut rec = crate::members::Recording::new(&read, times.len());
    let mut rk = Rk4::new(n);
    let at = |t: f64| move |UsageError(e)| UsageError(format!("at t = {t}: {e}"));
    for (k, &t) in times.iter().enumerate() {
        lp.load(t, &x).map_err(at(t))?;
        if k > 0 {
            for m in &mut lp.members {
                let (mut event, mut terminate) = (false, false);
                let r = m
                    .inst
                    .completed_integrator_step(true, &mut event, &mut terminate);
                m.check("fmi2CompletedIntegratorStep", r).map_err(at(t))?;
                if event || terminate {
                    return Err(UsageError(format!(
                        "{} asked for {} at t = {t}, which this master does not handle",
                        m.name,
                        if terminate { "termination" } else { "an event" }
                    )));
                }
            }
        }
        rec.sample(&lp.wiring);
        if k + 1 == times.len() {
            break;
        }
        rk.step(t, &mut x, step, |t, x, dx| lp.derivatives(t, x, dx))
            .map_err(|UsageError(e)| UsageError(format!("in the step from t = {t}: {e}")))?;
    }
    for m in &mut lp.members {
        let _ = m.inst.terminate();
    }
    Ok(rec.trace(system, &read, times))
}
