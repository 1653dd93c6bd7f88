//! What a model gives the layer: its declared variables, its static description, and how it is
//! built, evaluated, stepped and saved.

use fmu_decl::{Declared, Unit};

use fmu_decl::state::StateVisitor;

pub use crate::error::ModelError;

/// Why a step was not taken: the status the importer gets. The instance is rolled back in
/// both cases and stays usable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StepError {
    /// The step cannot be taken as asked (too long for the model's integrator or its
    /// stability limit): fmi2Discard, fmi2LastSuccessfulTime = the current time, and a master
    /// may retry with a shorter step.
    Rejected(String),
    /// The model diverged: fmi2Discard with fmi2Terminated = true (it cannot go on from here
    /// with these parameters).
    Diverged(String),
}

/// What a successful step may add: a warning to log (status fmi2Warning).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct StepReport {
    pub warning: Option<String>,
}

/// The default experiment of the model description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// Capability flags a model declares; the layer honours each of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    /// False: every fmi2DoStep must use the step of the first one.
    pub variable_step: bool,
    /// fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate.
    pub get_set_state: bool,
    /// fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate.
    pub serialize_state: bool,
}

impl Capabilities {
    pub const ALL: Self = Self {
        variable_step: true,
        get_set_state: true,
        serialize_state: true,
    };
}

/// Everything static about a model but its variables (those come from [`Model::Vars`]).
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Also the name of the shared library and of the .fmu file.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub default_experiment: DefaultExperiment,
    pub capabilities: Capabilities,
    /// The units the variables use (every variable's unit must be one of them).
    pub units: &'static [Unit],
    /// HTML fragment for documentation/index.html: the model's equations.
    pub documentation: &'static str,
    /// The files of the archive's `resources/` folder: (name, contents). An instance finds them
    /// where the importer unpacked them ([`Environment::resources`]).
    pub resources: &'static [(&'static str, &'static [u8])],
}

/// What an instance knows of where it runs, from its instantiation.
#[derive(Debug, Clone, Copy, Default)]
pub struct Environment<'a> {
    /// The folder holding the files of the FMU's `resources/`: FMI 2.0's fmuResourceLocation
    /// as a path (a `file:` URI), FMI 3.0's resourcePath; `None` if the importer gave none
    /// (or no local folder).
    pub resources: Option<&'a std::path::Path>,
    /// The interface the instance was instantiated for: a model with Model Exchange may build
    /// its continuous-time form there.
    pub interface: crate::states::Interface,
}

/// A simulation model behind an FMI Co-Simulation interface.
///
/// The layer owns a [`Model::Vars`] value holding every variable: the importer writes
/// parameters and inputs there, [`Model::calculate`] writes the outputs. The variable's index in
/// the declaration is its value reference.
pub trait Model: Clone + Send + Sized + 'static {
    /// Every variable of the model, declared once with `#[derive(Declared)]`.
    type Vars: Declared + Send;

    /// The static description: names, default experiment, capabilities, units.
    fn info() -> &'static ModelInfo;

    /// Builds the model at `start_time` from the parameter and input values (called when the
    /// importer first needs outputs in initialisation mode and at fmi2ExitInitializationMode).
    /// An invalid parameter is an error naming it.
    fn configure(vars: &Self::Vars, start_time: f64) -> Result<Self, ModelError>;

    /// [`Model::configure`] for an instance that runs in `env` (a model that reads files of its
    /// `resources/` folder implements this one; the layer always calls it).
    fn configure_in(
        vars: &Self::Vars,
        start_time: f64,
        env: &Environment<'_>,
    ) -> Result<Self, ModelError> {
        let _ = env;
        Self::configure(vars, start_time)
    }

    /// Applies the tunable parameters' values in `vars` to the running model after the importer
    /// set one at a communication point or in Event Mode (FMI 3.0 section 2.4.7.4; FMI 2.0
    /// section 2.2.7): they act from the next step, or the next evaluation, on. The fixed
    /// parameters in `vars` are those the model was configured with (the layer refuses to set
    /// them after initialisation). The rules are [`Model::configure`]'s: a value they refuse is
    /// an error naming the rule, with the model unchanged (the layer puts the variables back).
    /// Must not allocate.
    ///
    /// The default refuses every change: a model that declares a tunable parameter implements
    /// this.
    fn retune(&mut self, vars: &Self::Vars) -> Result<(), ModelError> {
        let _ = vars;
        Err(ModelError::new(
            "this model takes no parameter change during a run",
        ))
    }

    /// Writes every output for the present inputs into `vars`. Must not allocate.
    fn calculate(&mut self, vars: &mut Self::Vars);

    /// Advances from the communication point `t` by `h` > 0 with the present inputs. Must not
    /// allocate on success without a warning.
    fn do_step(&mut self, vars: &Self::Vars, t: f64, h: f64) -> Result<StepReport, StepError>;

    /// `Err(reason)` when the state is no longer finite or has left its physical range. Checked
    /// after every step (by `do_step` itself if [`Model::RESTORES_FAILED_STEPS`]); a failed
    /// step is rolled back.
    fn health(&self) -> Result<(), String>;

    /// The version of the record [`Model::visit_state`] lays out; a buffer of another version is
    /// refused.
    const STATE_VERSION: u32;

    /// Whether `do_step` leaves the model exactly as it was when it fails, having checked its
    /// own [`Model::health`] (a diverged state is `StepError::Diverged`, already undone). Then
    /// the layer keeps no copy of the model for the rollback of a failed step. By default the
    /// layer copies the model before every step and restores the copy when the step fails.
    const RESTORES_FAILED_STEPS: bool = false;

    /// The dynamic state (everything [`Model::configure`] does not rebuild), field by field in
    /// one fixed order: the layer saves it by visiting a copy of the model with a
    /// [`crate::StateWriter`] and restores it by visiting a freshly configured model with a
    /// [`crate::StateReader`], so the record's layout is written once, here.
    fn visit_state(&mut self, v: &mut dyn StateVisitor);

    /// Whether the model also offers Model Exchange: the importer's solver integrates its
    /// continuous states, the states of its declared derivatives
    /// ([`fmu_decl::continuous_states`], which give the order of the state vector). Such a
    /// model implements the methods below; `calculate` writes the outputs from the time and
    /// states they set.
    const MODEL_EXCHANGE: bool = false;

    /// Model Exchange: the time the next evaluation is at.
    fn set_time(&mut self, t: f64) {
        let _ = t;
    }

    /// The continuous states into `x` (one per declared derivative, in order): what the state
    /// variables read, in either interface, and Model Exchange's state vector.
    fn continuous_states(&self, x: &mut [f64]) {
        let _ = x;
    }

    /// Model Exchange: the continuous states from `x`; checked by the layer through
    /// [`Model::health`] after (and put back if unhealthy).
    fn set_continuous_states(&mut self, x: &[f64]) {
        let _ = x;
    }

    /// Writes the declared derivatives into `vars` for the present time, states and inputs of
    /// `vars` (after [`Model::calculate`] for the same; a model may reuse what it computed
    /// there). Must not allocate.
    fn derivatives(&mut self, vars: &mut Self::Vars) {
        let _ = vars;
    }

    /// The nominal magnitude of each continuous state for the values of `vars` (default 1,
    /// FMI 2.0 section 3.2.2); also asked before initialisation.
    fn nominals(vars: &Self::Vars, n: &mut [f64]) {
        let _ = vars;
        n.fill(1.0);
    }

    /// Whether the model is a sampled-data model that FMI 3.0's Scheduled Execution may run as a
    /// task: one periodic input clock (`sample`, ticking every `default_experiment.step` unless
    /// the importer sets another interval in Initialization Mode) whose model partition is one
    /// [`Model::do_step`] over the interval, with the outputs [`Model::calculate`] gives at the
    /// tick ([`crate::scheduled`]).
    const SCHEDULED_EXECUTION: bool = false;

    /// A deliberately injected fault for tests of the panic barrier (never true otherwise):
    /// the layer panics in the entry point named, after its checks.
    fn injected_panic(_vars: &Self::Vars, _function: &str) -> bool {
        false
    }
}
