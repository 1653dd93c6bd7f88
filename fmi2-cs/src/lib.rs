//! A model-free FMI 2.0 Co-Simulation export layer.
//!
//! A model implements [`Model`] (its variable table, how it is built from parameter values, how
//! it computes outputs and steps) and invokes [`export_fmi2!`] once in a `cdylib` crate; that
//! emits all 34 common and Co-Simulation `fmi2*` functions. This crate supplies the rest of what
//! a professional FMU does: the FMI 2.0 state machine, GUID and fmuType checks, the logger with
//! categories, checks of every value reference, causality, variability and value, status
//! escalation, FMU-state snapshots and their serialisation, rollback of a failed step, and a
//! panic barrier around every entry point. It knows nothing of robots.

pub mod description;
pub mod ffi;
pub mod instance;
pub mod pack;
pub mod snapshot;
pub mod testing;
pub mod types;
pub mod variables;

#[cfg(test)]
mod tests;

pub use instance::{Instance, LogCategory, Values};
pub use types::Status;
pub use variables::{Causality, ModelInfo, Start, Variability, Variable};

/// A failure a model reports (an invalid parameter, a diverged step). The message should name
/// the variable concerned; it reaches the importer's logger.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelError(pub String);

impl ModelError {
    pub fn new(msg: impl std::fmt::Display) -> Self {
        Self(msg.to_string())
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// What a successful step may add: a warning to log (status fmi2Warning).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct StepReport {
    pub warning: Option<String>,
}

/// A simulation model behind an FMI 2.0 Co-Simulation interface.
///
/// Values of every variable live in a [`Values`] store owned by the FMI layer, indexed by value
/// reference per type (value references are dense per type: 0, 1, 2, ...). Parameters and inputs
/// are written there by the importer; the model writes its outputs there in [`Model::calculate`].
pub trait Model: Clone + Send + Sized + 'static {
    /// The static description: names, variable table, default experiment.
    fn info() -> &'static ModelInfo;

    /// Builds the model at `start_time` from the parameter and input values (called when the
    /// importer first needs outputs in initialisation mode and at fmi2ExitInitializationMode).
    /// An invalid parameter is an error naming it.
    fn configure(values: &Values, start_time: f64) -> Result<Self, ModelError>;

    /// Writes every output (and other calculated variable) for the current inputs into `values`.
    /// Must not allocate.
    fn calculate(&mut self, values: &mut Values);

    /// Advances from the communication point `t` by `h` > 0 with the current inputs. Must not
    /// allocate on success without a warning.
    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepReport, ModelError>;

    /// `Err(reason)` when the state is no longer finite or has left its physical range. Checked
    /// after every step; a failed step is rolled back.
    fn health(&self) -> Result<(), String>;

    /// The dynamic state as numbers (everything that [`Model::configure`] does not rebuild).
    fn save_state(&self, out: &mut Vec<f64>);

    /// Restores a state written by [`Model::save_state`] into a freshly configured model.
    fn load_state(&mut self, state: &[f64]) -> Result<(), ModelError>;

    /// A deliberately injected fault for tests of the panic barrier (never called otherwise).
    fn injected_panic(_values: &Values) -> bool {
        false
    }
}
