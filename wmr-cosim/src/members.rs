//! The instances of a session and what every master does with them before a run: the member
//! type over either interface, the wiring of a system over its FMUs, and initialisation.

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use wmr_system::{Binding, Slave, System, Wiring};

use crate::fmu_log::fmi_error;
use crate::{Fmu, Trace, UsageError, Value, resolve};

/// One instance in a session: a Co-Simulation instance, or a Model Exchange one
/// ([`model_exchange`]).
pub struct Member<I = InstanceCS> {
    pub name: String,
    pub inst: I,
    /// Whether the last refused call of this instance returned fmi2Discard (the FMU could not
    /// go on, as opposed to fmi2Error).
    pub discarded: bool,
}

impl<I> Member<I> {
    pub(crate) fn check<T>(
        &mut self,
        call: &str,
        r: Result<T, Fmi2Error>,
    ) -> Result<(), UsageError> {
        r.map(|_| ()).map_err(|e| {
            self.discarded = matches!(e, Fmi2Error::Discard);
            fmi_error(&self.name, call, e)
        })
    }
}

/// How an instance steps: a Co-Simulation one does; a Model Exchange one has no step
/// (`None`).
pub trait Stepping {
    fn step(&mut self, t: f64, h: f64) -> Option<Result<Fmi2Res, Fmi2Error>>;
}

impl Stepping for InstanceCS {
    fn step(&mut self, t: f64, h: f64) -> Option<Result<Fmi2Res, Fmi2Error>> {
        Some(self.do_step(t, h, true))
    }
}

impl Stepping for fmi::fmi2::instance::InstanceME {
    fn step(&mut self, _t: f64, _h: f64) -> Option<Result<Fmi2Res, Fmi2Error>> {
        None
    }
}

impl<I: Common + Stepping> Slave for Member<I> {
    type Error = UsageError;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), UsageError> {
        let r = self.inst.get_real(vrs, out);
        self.check("fmi2GetReal", r)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), UsageError> {
        let r = self.inst.set_real(vrs, values);
        self.check("fmi2SetReal", r)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), UsageError> {
        match self.inst.step(t, h) {
            Some(r) => self.check("fmi2DoStep", r),
            None => Err(UsageError(format!(
                "{}: a Model Exchange instance has no fmi2DoStep",
                self.name
            ))),
        }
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

/// One member per component of `system`, each instantiated by `instantiate` (the interface's
/// own call: Co-Simulation or Model Exchange) under the component's name, with the FMU's log
/// captured.
pub(crate) fn instantiate<I, E: std::fmt::Display>(
    system: &System,
    fmus: &[Fmu],
    instantiate: impl Fn(&Fmu, &str) -> Result<I, E>,
) -> Result<Vec<Member<I>>, UsageError> {
    crate::capture_fmu_log();
    system
        .components
        .iter()
        .zip(fmus)
        .map(|(c, f)| {
            let inst =
                instantiate(f, &c.name).map_err(|e| fmi_error(&c.name, "fmi2Instantiate", e))?;
            Ok(Member {
                name: c.name.clone(),
                inst,
                discarded: false,
            })
        })
        .collect()
}

/// The signals of a run as it goes: at each point, every output each component's wiring read.
pub(crate) struct Recording<'a> {
    read: &'a [Vec<String>],
    rows: Vec<f64>,
}

impl<'a> Recording<'a> {
    /// Room for `points` rows of the outputs `read`.
    pub fn new(read: &'a [Vec<String>], points: usize) -> Self {
        let width: usize = read.iter().map(Vec::len).sum();
        Self {
            read,
            rows: Vec::with_capacity(points * width),
        }
    }

    /// One row: the outputs the last exchange of `wiring` read, components in order.
    pub fn sample(&mut self, wiring: &Wiring) {
        for i in 0..self.read.len() {
            self.rows.extend_from_slice(wiring.outputs(i));
        }
    }

    /// The trace of the rows at `times`, named as [`crate::signal_names`] names them.
    pub fn trace(self, system: &System, times: Vec<f64>) -> Trace {
        Trace {
            t: times,
            names: crate::signal_names(system, self.read),
            rows: self.rows,
        }
    }
}

pub(crate) fn err_of((_, e): (usize, UsageError)) -> UsageError {
    e
}

/// The wiring of `system` over `fmus`, reading the outputs `read` says, and those outputs'
/// names per component.
pub fn wiring(
    system: &System,
    fmus: &[Fmu],
    read: Read,
) -> Result<(Wiring, Vec<Vec<String>>), UsageError> {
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
    Ok((wiring, read))
}

/// Sets up the experiment of `members` (stop time `stop`), applies the `bindings`, and
/// initialises with one Gauss-Seidel exchange over `wiring` in initialisation mode; the
/// instances must be freshly instantiated or reset.
pub fn initialize<I: Common + Stepping>(
    members: &mut [Member<I>],
    wiring: &mut Wiring,
    (system, fmus): (&System, &[Fmu]),
    bindings: &[Binding],
    stop: Option<f64>,
) -> Result<(), UsageError> {
    let values = bindings
        .iter()
        .map(|b| resolve(system, fmus, b))
        .collect::<Result<Vec<_>, _>>()?;
    for m in members.iter_mut() {
        let r = m.inst.setup_experiment(None, system.experiment.start, stop);
        m.check("fmi2SetupExperiment", r)?;
    }
    for (i, vr, value) in values {
        let m = &mut members[i];
        let r = match value {
            Value::Real(v) => m.inst.set_real(&[vr], &[v]),
            Value::Integer(v) => m.inst.set_integer(&[vr], &[v]),
            Value::Boolean(v) => m.inst.set_boolean(&[vr], &[v as i32]),
            Value::String(v) => m.inst.set_string(&[vr], &[v]).map(|()| Fmi2Res::OK),
        };
        m.check("fmi2Set", r)?;
    }
    for m in members.iter_mut() {
        let r = Common::enter_initialization_mode(&mut m.inst);
        m.check("fmi2EnterInitializationMode", r)?;
    }
    wiring.exchange(members).map_err(err_of)?;
    for m in members.iter_mut() {
        let r = Common::exit_initialization_mode(&mut m.inst);
        m.check("fmi2ExitInitializationMode", r)?;
    }
    Ok(())
}
