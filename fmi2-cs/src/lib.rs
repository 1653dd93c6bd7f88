//! A model-free FMI 2.0 Co-Simulation export layer.
//!
//! A model declares its variables once (a struct deriving [`fmu_decl::Declared`]), implements
//! [`Model`] (how it is built from parameter values, how it computes outputs and steps, how it
//! saves its state) and invokes [`export_fmi2!`] once in a `cdylib` crate; that emits all 34
//! common and Co-Simulation `fmi2*` functions. This crate supplies the rest of what a
//! professional FMU does: the FMI 2.0 state machine (one table, [`states`]), GUID and fmuType
//! checks, the logger with categories, checks of every value reference, type, causality,
//! variability and value, status escalation, FMU-state snapshots and their serialisation,
//! rollback of a failed step, and a panic barrier around every entry point. It knows nothing
//! of robots. `docs/design.md` follows one fmi2DoStep through these modules.
//!
//! Modules, each with one concern: [`model`] (the trait a model implements), [`states`] (which
//! function may run in which state), [`logger`], [`access`] (C value types), [`instance`] (the
//! life cycle), [`step`] (the step), [`io`] (get and set), [`snapshot`] and [`record`] (FMU states and
//! their bytes), [`description`] (modelDescription.xml), [`ffi`], [`ffi_state`] and [`export`]
//! (the C boundary), [`pack`] (the .fmu archive), [`testing`] (allocation counting for model crates).

pub mod access;
pub mod description;
pub mod export;
pub mod ffi;
pub mod ffi_state;
pub mod idle;
pub mod instance;
pub mod io;
pub mod logger;
pub mod model;
pub mod pack;
pub mod record;
pub mod snapshot;
pub mod states;
pub mod step;
pub mod testing;
pub mod types;

#[cfg(test)]
mod tests;

pub use fmu_decl;
pub use instance::Instance;
pub use logger::LogCategory;
pub use model::{
    Capabilities, DefaultExperiment, Model, ModelError, ModelInfo, StepError, StepReport,
};
pub use record::{StateReader, StateWriter};
pub use states::{FmiState, Function};
pub use types::Status;
