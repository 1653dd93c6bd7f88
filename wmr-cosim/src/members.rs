//! The instances of a session and what every master does with them before a run: the member
//! type over either interface and either FMI version, the wiring of a system over its FMUs,
//! and initialisation.

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use wmr_system::{Binding, Slave, System, Wiring};

use crate::fmu_log::fmi_error;
use crate::{Fmu, Trace, UsageError, Value, resolve};

/// One instance in a session: a Co-Simulation instance of either version ([`Cs`]), or a Model
/// Exchange one ([`model_exchange`]).
pub struct Member<I = Cs> {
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

/// The calls a session makes of an instance, in the `fmi` crate's FMI 2.0 results: every
/// instance of the `fmi` crate (FMI 2.0), and an FMI 3.0 Co-Simulation one ([`Cs::V3`]).
pub trait Calls {
    /// The function's name in this instance's version: `fmi2` (FMI 2.0) or `fmi3` (FMI 3.0).
    fn named(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str;
    /// The start and stop time (fmi2SetupExperiment; FMI 3.0 takes them at initialisation).
    fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<Fmi2Res, Fmi2Error>;
    fn set_value(&mut self, vr: u32, v: &Value) -> Result<Fmi2Res, Fmi2Error>;
    fn enter_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error>;
    fn exit_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error>;
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<Fmi2Res, Fmi2Error>;
    /// One Boolean variable's value (the console shows the plant's `saturated` flag).
    fn get_boolean(&mut self, vr: u32) -> Result<bool, Fmi2Error>;
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<Fmi2Res, Fmi2Error>;
    /// A Co-Simulation step; `None` for an instance without one (Model Exchange).
    fn step(&mut self, t: f64, h: f64) -> Option<Result<Fmi2Res, Fmi2Error>>;
    fn reset_instance(&mut self) -> Result<Fmi2Res, Fmi2Error>;
    fn terminate_instance(&mut self) -> Result<Fmi2Res, Fmi2Error>;
    /// The communication point `t` begins: a scheduled task's clock ticks there (nothing for
    /// an instance that steps).
    fn tick(&mut self, t: f64) {
        let _ = t;
    }
}

impl<I: Common + Stepping> Calls for I {
    fn named(&self, fmi2: &'static str, _: &'static str) -> &'static str {
        fmi2
    }
    fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<Fmi2Res, Fmi2Error> {
        self.setup_experiment(None, start, stop)
    }
    fn set_value(&mut self, vr: u32, v: &Value) -> Result<Fmi2Res, Fmi2Error> {
        match v {
            Value::Real(v) => self.set_real(&[vr], &[*v]),
            Value::Integer(v) => self.set_integer(&[vr], &[*v]),
            Value::Boolean(v) => self.set_boolean(&[vr], &[*v as i32]),
            Value::String(v) => self
                .set_string(&[vr], std::slice::from_ref(v))
                .map(|()| Fmi2Res::OK),
        }
    }
    fn enter_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        Common::enter_initialization_mode(self)
    }
    fn exit_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        Common::exit_initialization_mode(self)
    }
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<Fmi2Res, Fmi2Error> {
        self.get_real(vrs, out)
    }
    fn get_boolean(&mut self, vr: u32) -> Result<bool, Fmi2Error> {
        let mut v = [0];
        Common::get_boolean(self, &[vr], &mut v).map(|_| v[0] != 0)
    }
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<Fmi2Res, Fmi2Error> {
        self.set_real(vrs, values)
    }
    fn step(&mut self, t: f64, h: f64) -> Option<Result<Fmi2Res, Fmi2Error>> {
        Stepping::step(self, t, h)
    }
    fn reset_instance(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        Common::reset(self)
    }
    fn terminate_instance(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        Common::terminate(self)
    }
}

/// A Co-Simulation instance of either FMI version, or an FMI 3.0 Scheduled Execution one run as
/// a task on the points of the session (`crate::fmi3::Instance`). (The `fmi` crate's instance
/// is the larger by far; a session holds a few, so neither is boxed.)
#[allow(clippy::large_enum_variant)]
pub enum Cs {
    V2(InstanceCS),
    V3(crate::fmi3::Instance),
}

impl Calls for Cs {
    fn named(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str {
        match self {
            Cs::V2(_) => fmi2,
            Cs::V3(_) => fmi3,
        }
    }
    fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<Fmi2Res, Fmi2Error> {
        match self {
            Cs::V2(i) => i.setup(start, stop),
            Cs::V3(i) => i.setup(start, stop),
        }
    }
    fn set_value(&mut self, vr: u32, v: &Value) -> Result<Fmi2Res, Fmi2Error> {
        match (self, v) {
            (Cs::V2(i), v) => i.set_value(vr, v),
            (Cs::V3(i), Value::Real(x)) => i.set_real(&[vr], &[*x]),
            (Cs::V3(i), Value::Integer(x)) => i.set_integer(vr, *x),
            (Cs::V3(i), Value::Boolean(x)) => i.set_boolean(vr, *x),
            (Cs::V3(i), Value::String(x)) => i.set_string(vr, x),
        }
    }
    fn enter_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        match self {
            Cs::V2(i) => i.enter_initialization(),
            Cs::V3(i) => i.enter_initialization(),
        }
    }
    fn exit_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        match self {
            Cs::V2(i) => i.exit_initialization(),
            Cs::V3(i) => i.exit_initialization(),
        }
    }
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<Fmi2Res, Fmi2Error> {
        match self {
            Cs::V2(i) => i.get_reals(vrs, out),
            Cs::V3(i) => i.get_real(vrs, out),
        }
    }
    fn get_boolean(&mut self, vr: u32) -> Result<bool, Fmi2Error> {
        match self {
            Cs::V2(i) => Calls::get_boolean(i, vr),
            Cs::V3(i) => i.get_boolean(vr),
        }
    }
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<Fmi2Res, Fmi2Error> {
        match self {
            Cs::V2(i) => i.set_reals(vrs, values),
            Cs::V3(i) => i.set_real(vrs, values),
        }
    }
    fn step(&mut self, t: f64, h: f64) -> Option<Result<Fmi2Res, Fmi2Error>> {
        match self {
            Cs::V2(i) => Calls::step(i, t, h),
            Cs::V3(i) => Some(i.do_step(t, h)),
        }
    }
    fn reset_instance(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        match self {
            Cs::V2(i) => i.reset_instance(),
            Cs::V3(i) => i.reset(),
        }
    }
    fn terminate_instance(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        match self {
            Cs::V2(i) => i.terminate_instance(),
            Cs::V3(i) => i.terminate(),
        }
    }
    fn tick(&mut self, t: f64) {
        if let Cs::V3(i) = self {
            i.tick(t);
        }
    }
}

impl<I: Calls> Slave for Member<I> {
    type Error = UsageError;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), UsageError> {
        let r = self.inst.get_reals(vrs, out);
        let call = self.inst.named("fmi2GetReal", "fmi3GetFloat64");
        self.check(call, r)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), UsageError> {
        let r = self.inst.set_reals(vrs, values);
        let call = self.inst.named("fmi2SetReal", "fmi3SetFloat64");
        self.check(call, r)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), UsageError> {
        let call = self.inst.named("fmi2DoStep", "fmi3DoStep");
        match self.inst.step(t, h) {
            Some(r) => self.check(call, r),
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
/// own call, which `call` names for an FMU: Co-Simulation, Model Exchange or Scheduled
/// Execution) under the component's name, with the FMU's log captured.
pub(crate) fn instantiate<I, E: std::fmt::Display>(
    system: &System,
    fmus: &[Fmu],
    call: impl Fn(&Fmu) -> &'static str,
    instantiate: impl Fn(&Fmu, &str) -> Result<I, E>,
) -> Result<Vec<Member<I>>, UsageError> {
    crate::capture_fmu_log();
    system
        .components
        .iter()
        .zip(fmus)
        .map(|(c, f)| {
            let inst = instantiate(f, &c.name).map_err(|e| fmi_error(&c.name, call(f), e))?;
            Ok(Member {
                name: c.name.clone(),
                inst,
                discarded: false,
            })
        })
        .collect()
}

/// The signals of a run as it goes: at each point, every output each component's wiring read
/// (the outputs `read`, per component, that the wiring was built to read).
pub(crate) struct Recording {
    components: usize,
    rows: Vec<f64>,
}

impl Recording {
    /// Room for `points` rows of the outputs `read`.
    pub fn new(read: &[Vec<String>], points: usize) -> Self {
        let width: usize = read.iter().map(Vec::len).sum();
        Self {
            components: read.len(),
            rows: Vec::with_capacity(points * width),
        }
    }

    /// One row: the outputs the last exchange of `wiring` read, components in order.
    pub fn sample(&mut self, wiring: &Wiring) {
        for i in 0..self.components {
            self.rows.extend_from_slice(wiring.outputs(i));
        }
    }

    /// The trace of the rows at `times`, named as [`crate::signal_names`] names the outputs
    /// `read`.
    pub fn trace(self, system: &System, read: &[Vec<String>], times: Vec<f64>) -> Trace {
        Trace {
            t: times,
            names: crate::signal_names(system, read),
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
pub fn initialize<I: Calls>(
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
        let r = m.inst.setup(system.experiment.start, stop);
        m.check("fmi2SetupExperiment", r)?;
    }
    for (i, vr, value) in values {
        let m = &mut members[i];
        let r = m.inst.set_value(vr, &value);
        let call = m.inst.named("fmi2Set", "fmi3Set");
        m.check(call, r)?;
    }
    for m in members.iter_mut() {
        let r = m.inst.enter_initialization();
        let call = m
            .inst
            .named("fmi2EnterInitializationMode", "fmi3EnterInitializationMode");
        m.check(call, r)?;
    }
    wiring.exchange(members).map_err(err_of)?;
    for m in members.iter_mut() {
        let r = m.inst.exit_initialization();
        let call = m
            .inst
            .named("fmi2ExitInitializationMode", "fmi3ExitInitializationMode");
        m.check(call, r)?;
    }
    Ok(())
}
