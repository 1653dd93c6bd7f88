//! A Gauss-Seidel co-simulation master on the `fmi` crate for any system of `systems/` (the
//! closed loop of section V by default), with the call order of the fmpy master
//! (`src/wmrharness/master.py`), so both give bit-identical signals.
//!
//! The wiring is the system description's ([`wmr_system::Wiring`]): per communication point
//! t_k = k h, each component in order gets the inputs fed by components before it and is read;
//! the inputs fed by later components are set; then every component steps from t_k by h.
//! An FMU's refusal becomes a [`UsageError`] carrying the FMU's own logged reason.

use std::path::Path;

pub mod batch;
pub mod console;
pub mod describe;
mod fmi3;
mod fmu_log;
mod members;
pub mod model_exchange;
mod output;
pub mod pacing;
pub mod plan;
mod run;
pub mod scenario;
pub mod ssp;
mod trace;

use fmi::fmi2::import::Fmi2Import;
use model_description::{ModelDescription, VariableKind};
use wmr_system::{Binding, Literal, Scheme, System, Wiring};

pub use fmu_log::capture_fmu_log;
use fmu_log::fmu_message;
pub(crate) use members::err_of;
pub use members::{Calls, Cs, Member, Read, Stepping, initialize, wiring};

/// A one-line error for the user (exit code 2).
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A value to set before initialisation, of the variable's declared type.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(std::ffi::CString),
}

/// One FMU: its description (read with this project's reader; an FMI 3.0 one in the FMI 2.0
/// form, see `fmi3/description.rs`) and its import.
pub struct Fmu {
    pub md: ModelDescription,
    pub import: Import,
}

/// An FMU ready to instantiate: FMI 2.0 through the `fmi` crate, FMI 3.0 Co-Simulation through
/// this master's own loader. (One per component, so the larger is not boxed.)
#[allow(clippy::large_enum_variant)]
pub enum Import {
    V2(Fmi2Import),
    V3(fmi3::Import),
}

impl Fmu {
    pub fn open(path: &Path) -> Result<Self, UsageError> {
        if !path.is_file() {
            return Err(UsageError(format!(
                "{}: no such file (run scripts/build-fmus first)",
                path.display()
            )));
        }
        let xml = model_description::xml_in_fmu(path).map_err(UsageError)?;
        if xml_fmi_version(&xml).is_some_and(|v| v.starts_with("3.")) {
            let md = fmi3::read_description(path, &xml).map_err(UsageError)?;
            let interfaces = fmi3::interfaces(&xml);
            let import = fmi3::Import::open(path, &md, interfaces).map_err(UsageError)?;
            return Ok(Self {
                md,
                import: Import::V3(import),
            });
        }
        let md = ssp::read_description(path).map_err(UsageError)?;
        let import = fmi::import::from_path(path)
            .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
        Ok(Self {
            md,
            import: Import::V2(import),
        })
    }

    /// A Co-Simulation instance named `name` (logging on, not visible).
    pub fn instantiate_cs(&self, name: &str) -> Result<Cs, String> {
        match &self.import {
            Import::V2(i) => i
                .instantiate_cs(name, false, true)
                .map(Cs::V2)
                .map_err(|e| e.to_string()),
            Import::V3(i) => i.instantiate(name).map(Cs::V3),
        }
    }

    /// The name `fmi2` (FMI 2.0) or `fmi3` (FMI 3.0) of a function in this FMU's version.
    pub fn named(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str {
        match self.import {
            Import::V2(_) => fmi2,
            Import::V3(_) => fmi3,
        }
    }

    /// The name of this FMU's Co-Simulation instantiation.
    pub fn co_simulation(&self) -> &'static str {
        self.named("fmi2Instantiate", "fmi3InstantiateCoSimulation")
    }

    /// Whether the FMU can run as a scheduled task (FMI 3.0 Scheduled Execution with a periodic
    /// input clock).
    pub fn is_scheduled(&self) -> bool {
        matches!(&self.import, Import::V3(i) if i.is_scheduled())
    }

    /// The instance of a scheduled run (`--interface se`): a Scheduled Execution one whose clock
    /// ticks every `interval` if the FMU has that interface, else a Co-Simulation one.
    pub fn instantiate_task(&self, name: &str, interval: f64) -> Result<Cs, String> {
        match &self.import {
            Import::V3(i) if i.is_scheduled() => {
                i.instantiate_scheduled(name, interval).map(Cs::V3)
            }
            _ => self.instantiate_cs(name),
        }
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

/// The `fmiVersion` attribute of a description's root element (the first element), read with
/// quick-xml without parsing the rest.
fn xml_fmi_version(xml: &str) -> Option<String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    loop {
        match reader.read_event().ok()? {
            Event::Start(e) | Event::Empty(e) => {
                let a = e.try_get_attribute("fmiVersion").ok()??;
                // A version number has no entity to unescape.
                return Some(a.value.into_owned());
            }
            Event::Eof => return None,
            _ => {}
        }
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
    let text = b.value.item_text();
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
        (VariableKind::String(_), _) => Value::String(
            std::ffi::CString::new(text.as_str())
                .map_err(|_| bad("a String value cannot hold a NUL character".into()))?,
        ),
    };
    Ok((b.component, var.value_reference, value))
}

/// A system's instances and wiring: instantiated by [`Session::new`], set up and initialised
/// by [`Session::initialize`] (or both by [`Session::start`]), brought back by
/// [`Session::reset`] for the next run.
pub struct Session {
    pub members: Vec<Member>,
    pub wiring: Wiring,
    /// Per component, the outputs read at each exchange.
    pub read: Vec<Vec<String>>,
    /// The last communication point the session reached (set by [`Session::record`]).
    pub time: f64,
    /// The scenario [`Session::record`] plays, if any ([`Session::play`]).
    pub scenario: Option<scenario::Player>,
}

impl Session {
    /// Instantiates every component and resolves the wiring, reading the outputs `read` says.
    pub fn new(system: &System, fmus: &[Fmu], read: Read) -> Result<Session, UsageError> {
        Self::new_for(system, fmus, read, None)
    }

    /// [`Session::new`]; with `scheduled` = Some(interval) every FMU with Scheduled Execution is
    /// instantiated as a task whose clock ticks every interval ([`Fmu::instantiate_task`]).
    pub fn new_for(
        system: &System,
        fmus: &[Fmu],
        read: Read,
        scheduled: Option<f64>,
    ) -> Result<Session, UsageError> {
        let (wiring, read) = wiring(system, fmus, read)?;
        let members = match scheduled {
            None => members::instantiate(system, fmus, Fmu::co_simulation, Fmu::instantiate_cs)?,
            Some(h) => {
                let call = |f: &Fmu| match f.is_scheduled() {
                    true => "fmi3InstantiateScheduledExecution",
                    false => f.co_simulation(),
                };
                members::instantiate(system, fmus, call, |f, name| f.instantiate_task(name, h))?
            }
        };
        Ok(Session {
            members,
            wiring,
            read,
            time: system.experiment.start,
            scenario: None,
        })
    }

    /// Instantiates and initialises: [`Session::new`], then [`Session::initialize`].
    pub fn start(
        system: &System,
        fmus: &[Fmu],
        bindings: &[Binding],
        stop: Option<f64>,
        read: Read,
    ) -> Result<Session, UsageError> {
        let mut s = Session::new(system, fmus, read)?;
        s.initialize(system, fmus, bindings, stop)?;
        Ok(s)
    }

    /// Sets up the experiment (stop time `stop`), applies the bindings, and initialises with
    /// one exchange in initialisation mode. The instances must be freshly instantiated or
    /// reset.
    pub fn initialize(
        &mut self,
        system: &System,
        fmus: &[Fmu],
        bindings: &[Binding],
        stop: Option<f64>,
    ) -> Result<(), UsageError> {
        self.time = system.experiment.start;
        initialize(
            &mut self.members,
            &mut self.wiring,
            (system, fmus),
            bindings,
            stop,
        )
    }

    /// fmi2Reset of every member: back to the state after instantiation, whatever state a
    /// run left it in (also after a refusal), with its stale log messages dropped.
    pub fn reset(&mut self) -> Result<(), UsageError> {
        for m in &mut self.members {
            fmu_message(&m.name);
            m.discarded = false;
            let r = m.inst.reset_instance();
            let call = m.inst.named("fmi2Reset", "fmi3Reset");
            m.check(call, r)?;
        }
        Ok(())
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

    /// Whether the call that failed last was refused with fmi2Discard.
    pub fn discarded(&self) -> bool {
        self.members.iter().any(|m| m.discarded)
    }

    /// From an initialised session: the exchange of `scheme` at every point of `times` and a
    /// step of exactly `step` from each but the last (`times` as [`communication_points`] gives), recording every output read ([`Session::time`] tells how far a
    /// failed run got). Points are paced to wall-clock deadlines when `pacer` is given.
    pub fn record(
        &mut self,
        system: &System,
        times: &[f64],
        step: f64,
        scheme: Scheme,
        mut pacer: Option<&mut pacing::Pacer>,
    ) -> Result<Trace, UsageError> {
        let t0 = system.experiment.start;
        let mut rec = members::Recording::new(&self.read, times.len());
        for (k, &t) in times.iter().enumerate() {
            if let Some(p) = pacer.as_deref_mut() {
                p.wait(t, t0);
            }
            for m in &mut self.members {
                m.inst.tick(t);
            }
            self.exchange_with(scheme)?;
            self.time = t;
            rec.sample(&self.wiring);
            if k + 1 == times.len() {
                break;
            }
            if let Some(p) = self.scenario.as_mut() {
                p.at(t, &mut self.members, &self.wiring)?;
            }
            self.step(t, step)?;
        }
        Ok(rec.trace(system, &self.read, times.to_vec()))
    }

    /// From now on, [`Session::record`] plays `scenario` (checked against `system`, its FMUs and
    /// the run's `bindings`) at its points.
    pub fn play(
        &mut self,
        scenario: &scenario::Scenario,
        system: &System,
        fmus: &[Fmu],
        bindings: &[Binding],
    ) -> Result<(), UsageError> {
        self.scenario = Some(scenario::Player::new(
            scenario,
            system,
            fmus,
            bindings,
            &self.wiring,
        )?);
        Ok(())
    }

    /// fmi2Terminate of every member (they are freed when the session is dropped).
    pub fn terminate(&mut self) {
        for m in &mut self.members {
            let _ = m.inst.terminate_instance();
        }
    }
}

/// The recorded signals' names: "<signal_prefix><output>" for each component's outputs `read`,
/// components in order.
pub fn signal_names<S: AsRef<str>>(system: &System, read: &[Vec<S>]) -> Vec<String> {
    system
        .components
        .iter()
        .zip(read)
        .flat_map(|(c, outs)| {
            outs.iter()
                .map(move |o| format!("{}{}", c.signal_prefix, o.as_ref()))
        })
        .collect()
}

pub use output::{Measured, claims, measure, metrics, py_repr, score, write_csv, write_run};
pub use run::{Tasks, check_times, communication_points, prepare, run, run_as};
pub use trace::Trace;
