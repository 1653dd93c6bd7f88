//! One run of a system from its start to a stop time: the times checked, the bindings resolved,
//! the instances driven (stepped, or scheduled as tasks) and recorded, a scenario played.

use wmr_system::{Binding, Scheme, System};

use crate::{Fmu, Read, Session, Trace, UsageError, pacing, scenario};

/// Runs `system` from its start to `stop` with communication step `step`, the exchange of
/// `scheme`, and the bindings of parameter set `set` followed by the `COMPONENT.NAME=VALUE`
/// items `sets`. Initialisation always exchanges Gauss-Seidel (in initialisation mode the
/// inputs of the start are known to every master).
pub fn run(
    system: &System,
    fmus: &[Fmu],
    stop: f64,
    step: f64,
    scheme: Scheme,
    set: &str,
    sets: &[String],
) -> Result<Trace, UsageError> {
    let tasks = Tasks {
        scheduled: false,
        scheme,
    };
    run_as(system, fmus, (stop, step), tasks, (set, sets, None), None).map(|(t, _)| t)
}

/// How a run's instances are driven: stepped with the exchange of `scheme`, or (`scheduled`)
/// every FMU with Scheduled Execution as a task activated at each point, Gauss-Seidel.
#[derive(Debug, Clone, Copy)]
pub struct Tasks {
    pub scheduled: bool,
    pub scheme: Scheme,
}

/// [`run`] with the instances of `run` (`--interface se` is `scheduled`), playing `scenario` if
/// one is given (checked whole before the run starts), the communication points paced to
/// wall-clock deadlines when `pacer` is given (`--realtime`; the pacer comes back with the
/// lateness of every point). A scheduled run needs an FMU with Scheduled Execution and the
/// Gauss-Seidel order, in which a task's inputs at a point are set before its partition is
/// activated and read.
pub fn run_as(
    system: &System,
    fmus: &[Fmu],
    (stop, step): (f64, f64),
    run: Tasks,
    (set, sets, scenario): (&str, &[String], Option<&scenario::Scenario>),
    mut pacer: Option<pacing::Pacer>,
) -> Result<(Trace, Option<pacing::Pacer>), UsageError> {
    let (bindings, times) = prepare(system, stop, step, set, sets)?;
    if let Some(sc) = scenario {
        sc.check(system, fmus, &bindings)?;
    }
    if run.scheduled {
        if run.scheme != Scheme::GaussSeidel {
            return Err(UsageError(
                "--interface se runs Gauss-Seidel only: a scheduled task's partition is activated once per point, after its inputs are set and before its outputs are read".into(),
            ));
        }
        if !fmus.iter().any(Fmu::is_scheduled) {
            return Err(UsageError(format!(
                "--interface se: no FMU of system {:?} has Scheduled Execution (an FMI 3.0 archive with a periodic input clock, such as target/fmu/fmi3/wmr_controller.fmu)",
                system.name
            )));
        }
    }
    let mut s = Session::new_for(system, fmus, Read::All, run.scheduled.then_some(step))?;
    s.initialize(system, fmus, &bindings, times.last().copied())?;
    if let Some(sc) = scenario {
        s.play(sc, system, fmus, &bindings)?;
    }
    let trace = s.record(system, &times, step, run.scheme, pacer.as_mut())?;
    s.terminate();
    Ok((trace, pacer))
}

/// What every master checks and resolves before a run of `system` to `stop` with step `step`,
/// parameter set `set` and the items `sets`: the times ([`check_times`]), the bindings and the
/// communication points. The Rust run, the batch engine and the plan of the fmpy master call it.
pub fn prepare(
    system: &System,
    stop: f64,
    step: f64,
    set: &str,
    sets: &[String],
) -> Result<(Vec<Binding>, Vec<f64>), UsageError> {
    check_times(system, stop, step)?;
    let bindings = system.bindings(set, sets).map_err(UsageError)?;
    Ok((bindings, communication_points(system, stop, step)))
}

/// The stop time and step of a run of `system`, or the error naming the bad one: a positive
/// step no longer than the run, a stop time after the system's start time.
pub fn check_times(system: &System, stop: f64, step: f64) -> Result<(), UsageError> {
    let t0 = system.experiment.start;
    if !(step.is_finite() && step > 0.0) {
        return Err(UsageError(format!(
            "--step {step}: the communication step must be a positive number"
        )));
    }
    if !(stop.is_finite() && stop > t0) {
        return Err(UsageError(format!(
            "--stop {stop}: the stop time must be a number after the start time {t0}"
        )));
    }
    if step > (stop - t0) * (1.0 + 1e-9) {
        return Err(UsageError(format!(
            "--step {step} is longer than the run ({t0} to {stop} s): no step would be taken"
        )));
    }
    Ok(())
}

/// The points t_k = t0 + k h up to `stop` (each computed from k, so no rounding accumulates).
pub fn communication_points(system: &System, stop: f64, step: f64) -> Vec<f64> {
    let t0 = system.experiment.start;
    let n = ((stop - t0) / step).round_ties_even() as usize;
    (0..=n).map(|k| t0 + k as f64 * step).collect()
}
