//! A Gauss-Seidel co-simulation master on the `fmi` crate for any system of `systems/` (the
//! closed loop of section V by default), with the call order of the fmpy master
//! (`scripts/wmrharness/master.py`), so both give bit-identical signals.
//!
//! The wiring is the system description's ([`wmr_system::Wiring`]): per communication point
//! t_k = k h, each component in order gets the inputs fed by components before it and is read;
//! the inputs fed by later components are set; then every component steps from t_k by h.
//! An FMU's refusal becomes a [`UsageError`] carrying the FMU's own logged reason.

use std::collections::BTreeMap;
use std::path::Path;

mod output;
pub mod pacing;
pub mod ssp;
use std::sync::Mutex;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use model_description::{ModelDescription, VariableKind};
use wmr_system::{Binding, Literal, Scheme, Slave, System, Wiring};

/// A one-line error for the user (exit code 2).
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The FMUs' log messages: the `fmi` crate hands each to the `log` crate with the instance
/// name as target. Warnings go to stderr at once; errors and discards are kept, per instance,
/// for the error that follows them.
struct FmuLog {
    last: Mutex<BTreeMap<String, String>>,
}

static FMU_LOG: FmuLog = FmuLog {
    last: Mutex::new(BTreeMap::new()),
};

impl log::Log for FmuLog {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() != log::Level::Info && m.level() != log::Level::Debug
    }
    fn log(&self, r: &log::Record) {
        if r.module_path() != Some("logger") || !self.enabled(r.metadata()) {
            return;
        }
        let msg = r.args().to_string();
        if r.level() == log::Level::Warn {
            eprintln!("warning: {}: {msg}", r.target());
        } else if let Ok(mut m) = self.last.lock() {
            m.insert(r.target().to_string(), msg);
        }
    }
    fn flush(&self) {}
}

/// Routes the FMUs' log messages into the errors of this master (call once; later calls and
/// a logger installed by the host are left alone).
pub fn capture_fmu_log() {
    if log::set_logger(&FMU_LOG).is_ok() {
        // The fmi crate hands FMU messages to `log::logger()` directly, whatever the level;
        // the level only filters its own trace lines, which cost time in the loop.
        log::set_max_level(log::LevelFilter::Warn);
    }
}

fn fmu_message(instance: &str) -> Option<String> {
    FMU_LOG.last.lock().ok()?.remove(instance)
}

/// The error of `call` on `instance`: the FMU's logged reason if it gave one.
fn fmi_error(instance: &str, call: &str, e: impl std::fmt::Display) -> UsageError {
    match fmu_message(instance) {
        Some(m) => UsageError(format!("{instance}: {m}")),
        None => UsageError(format!("{instance}: {call} returned {e}")),
    }
}

/// A value to set before initialisation, of the variable's declared type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// One FMU: its description (read with this project's reader) and its import.
pub struct Fmu {
    pub md: ModelDescription,
    pub import: Fmi2Import,
}

impl Fmu {
    pub fn open(path: &Path) -> Result<Self, UsageError> {
        if !path.is_file() {
            return Err(UsageError(format!(
                "{}: no such file (run scripts/build-fmus first)",
                path.display()
            )));
        }
        let md = ssp::read_description(path).map_err(UsageError)?;
        let import = fmi::import::from_path(path)
            .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
        Ok(Self { md, import })
    }

    /// The FMUs of `system`'s components, `<fmu>.fmu` in `dir`.
    pub fn open_all(system: &System, dir: &Path) -> Result<Vec<Fmu>, UsageError> {
        system
            .components
            .iter()
            .map(|c| Fmu::open(&dir.join(format!("{}.fmu", c.fmu))))
            .collect()
    }

    pub fn try_vr(&self, name: &str) -> Result<u32, String> {
        self.md
            .variable(name)
            .map(|(_, v)| v.value_reference)
            .ok_or_else(|| format!("{} has no variable {name:?}", self.md.model_name))
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.try_vr(name).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The names of the Real outputs, in model-variable order.
    pub fn outputs(&self) -> Vec<String> {
        self.md
            .model_variables
            .variables
            .iter()
            .filter(|v| v.causality == "output" && matches!(v.kind, VariableKind::Real(_)))
            .map(|v| v.name.clone())
            .collect()
    }
}

/// A binding checked against the component's description: the value reference and a value of
/// the declared type, or an error naming what was wrong.
pub fn resolve(
    system: &System,
    fmus: &[Fmu],
    b: &Binding,
) -> Result<(usize, u32, Value), UsageError> {
    let comp = &system.components[b.component].name;
    let text = match &b.value {
        Literal::String(s) => s.clone(),
        other => other.to_string(),
    };
    let key = format!("{comp}.{}={text}", b.name);
    let bad = |m: String| UsageError(format!("--set {key:?}: {m}"));
    let md = &fmus[b.component].md;
    let (_, var) = md
        .variable(&b.name)
        .filter(|(_, v)| v.causality == "parameter")
        .ok_or_else(|| bad(format!("{comp} has no parameter named {:?}", b.name)))?;
    let value = match (&var.kind, &b.value) {
        (VariableKind::Integer(_), Literal::Integer(i)) => Value::Integer(
            i32::try_from(*i).map_err(|_| bad(format!("{i} does not fit an Integer")))?,
        ),
        (VariableKind::Integer(_), _) => return Err(bad(format!("{text:?} is not an integer"))),
        (VariableKind::Real(_), Literal::Integer(i)) => Value::Real(*i as f64),
        (VariableKind::Real(_), Literal::Real(x)) if x.is_finite() => Value::Real(*x),
        (VariableKind::Real(_), Literal::Real(_)) => {
            return Err(bad(format!("{text:?} is not a finite number")));
        }
        (VariableKind::Real(_), _) => return Err(bad(format!("{text:?} is not a number"))),
        (VariableKind::Boolean(_), Literal::Boolean(v)) => Value::Boolean(*v),
        (VariableKind::Boolean(_), _) => return Err(bad(format!("{text:?} is not true or false"))),
        (VariableKind::String(_), _) => {
            return Err(bad("String parameters are not set by this master".into()));
        }
    };
    Ok((b.component, var.value_reference, value))
}

/// One instance in a session.
pub struct Member {
    pub name: String,
    pub inst: InstanceCS,
}

impl Slave for Member {
    type Error = UsageError;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), UsageError> {
        let name = &self.name;
        self.inst
            .get_real(vrs, out)
            .map(|_| ())
            .map_err(|e| fmi_error(name, "fmi2GetReal", e))
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), UsageError> {
        let name = &self.name;
        self.inst
            .set_real(vrs, values)
            .map(|_| ())
            .map_err(|e| fmi_error(name, "fmi2SetReal", e))
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), UsageError> {
        let name = &self.name;
        self.inst
            .do_step(t, h, true)
            .map(|_| ())
            .map_err(|e| fmi_error(name, "fmi2DoStep", e))
    }
}

/// Which outputs a session reads at every point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Read {
    /// Every Real output (to record them).
    All,
    /// Only those that feed a connection (the least a loop needs).
    Connected,
}

/// A system instantiated and initialised: its members, wiring and the names it reads.
pub struct Session {
    pub members: Vec<Member>,
    pub wiring: Wiring,
    /// Per component, the outputs read at each exchange.
    pub read: Vec<Vec<String>>,
}

fn err_of((_, e): (usize, UsageError)) -> UsageError {
    e
}

impl Session {
    /// Instantiates every component, sets up the experiment (stop time `stop`), applies the
    /// bindings, and initialises with one exchange in initialisation mode.
    pub fn start(
        system: &System,
        fmus: &[Fmu],
        bindings: &[Binding],
        stop: Option<f64>,
        read: Read,
    ) -> Result<Session, UsageError> {
        capture_fmu_log();
        let values = bindings
            .iter()
            .map(|b| resolve(system, fmus, b))
            .collect::<Result<Vec<_>, _>>()?;
        let read: Vec<Vec<String>> = fmus
            .iter()
            .enumerate()
            .map(|(i, f)| match read {
                Read::All => f.outputs(),
                Read::Connected => f
                    .outputs()
                    .into_iter()
                    .filter(|o| {
                        let key = format!("{}.{o}", system.components[i].name);
                        system.connections.iter().any(|c| c.from == key)
                    })
                    .collect(),
            })
            .collect();
        let outputs = read
            .iter()
            .zip(fmus)
            .map(|(names, f)| names.iter().map(|n| (n.clone(), f.vr(n))).collect())
            .collect();
        let wiring =
            Wiring::new(system, outputs, |i, name| fmus[i].try_vr(name)).map_err(UsageError)?;
        let mut members = Vec::with_capacity(fmus.len());
        for (c, f) in system.components.iter().zip(fmus) {
            let inst = f
                .import
                .instantiate_cs(&c.name, false, true)
                .map_err(|e| fmi_error(&c.name, "fmi2Instantiate", e))?;
            members.push(Member {
                name: c.name.clone(),
                inst,
            });
        }
        for m in &mut members {
            let name = m.name.clone();
            m.inst
                .setup_experiment(None, system.experiment.start, stop)
                .map_err(|e| fmi_error(&name, "fmi2SetupExperiment", e))?;
        }
        for (i, vr, value) in values {
            let m = &mut members[i];
            let r = match value {
                Value::Real(v) => m.inst.set_real(&[vr], &[v]),
                Value::Integer(v) => m.inst.set_integer(&[vr], &[v]),
                Value::Boolean(v) => m.inst.set_boolean(&[vr], &[v as i32]),
            };
            r.map_err(|e| fmi_error(&m.name, "fmi2Set", e))?;
        }
        for m in &mut members {
            let name = m.name.clone();
            m.inst
                .enter_initialization_mode()
                .map_err(|e| fmi_error(&name, "fmi2EnterInitializationMode", e))?;
        }
        let mut s = Session {
            members,
            wiring,
            read,
        };
        s.exchange()?;
        for m in &mut s.members {
            let name = m.name.clone();
            m.inst
                .exit_initialization_mode()
                .map_err(|e| fmi_error(&name, "fmi2ExitInitializationMode", e))?;
        }
        Ok(s)
    }

    pub fn exchange(&mut self) -> Result<(), UsageError> {
        self.wiring.exchange(&mut self.members).map_err(err_of)
    }

    pub fn exchange_with(&mut self, scheme: Scheme) -> Result<(), UsageError> {
        self.wiring
            .exchange_with(scheme, &mut self.members)
            .map_err(err_of)
    }

    pub fn step(&mut self, t: f64, h: f64) -> Result<(), UsageError> {
        Wiring::step(&mut self.members, t, h).map_err(err_of)
    }

    /// fmi2Terminate of every member (they are freed when the session is dropped).
    pub fn terminate(&mut self) {
        for m in &mut self.members {
            let _ = m.inst.terminate();
        }
    }
}

/// Every signal of every component at every communication point: columns
/// "<signal_prefix><output>" per component in order, outputs in model-variable order.
pub struct Trace {
    pub t: Vec<f64>,
    pub names: Vec<String>,
    /// Row-major: one row of `names.len()` values per time.
    pub rows: Vec<f64>,
}

impl Trace {
    pub fn column(&self, name: &str) -> Vec<f64> {
        let j = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no signal {name}"));
        self.rows
            .iter()
            .skip(j)
            .step_by(self.names.len())
            .copied()
            .collect()
    }
}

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
    run_paced(system, fmus, stop, step, scheme, set, sets, None).map(|(t, _)| t)
}

/// [`run`], with the communication points paced to wall-clock deadlines when `pacer` is given
/// (`--realtime`); the pacer comes back with the lateness of every point.
#[allow(clippy::too_many_arguments)]
pub fn run_paced(
    system: &System,
    fmus: &[Fmu],
    stop: f64,
    step: f64,
    scheme: Scheme,
    set: &str,
    sets: &[String],
    mut pacer: Option<pacing::Pacer>,
) -> Result<(Trace, Option<pacing::Pacer>), UsageError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(UsageError(format!(
            "--step {step}: the communication step must be a positive number"
        )));
    }
    if !(stop.is_finite() && stop > 0.0) {
        return Err(UsageError(format!(
            "--stop {stop}: the stop time must be a positive number"
        )));
    }
    let bindings = system.bindings(set, sets).map_err(UsageError)?;
    let t0 = system.experiment.start;
    let n = ((stop - t0) / step).round_ties_even() as usize;
    let times: Vec<f64> = (0..=n).map(|k| t0 + k as f64 * step).collect();
    let mut s = Session::start(system, fmus, &bindings, times.last().copied(), Read::All)?;
    let width: usize = s.read.iter().map(Vec::len).sum();
    let mut rows = Vec::with_capacity(times.len() * width);
    for (k, &t) in times.iter().enumerate() {
        if let Some(p) = pacer.as_mut() {
            p.wait(t, t0);
        }
        s.exchange_with(scheme)?;
        for i in 0..s.members.len() {
            rows.extend_from_slice(s.wiring.outputs(i));
        }
        if k + 1 == times.len() {
            break;
        }
        s.step(t, step)?;
    }
    s.terminate();
    let names = system
        .components
        .iter()
        .zip(&s.read)
        .flat_map(|(c, outs)| outs.iter().map(move |o| format!("{}{o}", c.signal_prefix)))
        .collect();
    Ok((
        Trace {
            t: times,
            names,
            rows,
        },
        pacer,
    ))
}

pub use output::{metrics, py_repr, write_csv, write_run};
