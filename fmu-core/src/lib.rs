//! The FMI-version-free core of the FMU layers `fmi2-export` and `fmi3-export`.
//!
//! A model declares its variables once (a struct deriving [`fmu_decl::Declared`]), implements
//! [`Model`] (how it is built from parameter values, how it computes outputs and steps, how it
//! saves its state) and invokes each version's export macro (`fmi2_export::export_fmi2!`,
//! `fmi3_export::export_fmi3!`) once in a `cdylib` crate. This crate supplies what every version
//! shares: the instance and its life cycle, the state machine (one table with a column per FMI
//! version, [`states`], and what an error does to the state), the logger with categories, the
//! checks of every value reference, type, causality, variability and value, rollback of a
//! failed step, FMU-state snapshots and their serialisation, the panic barrier, and the parts of
//! `modelDescription.xml` and of the `.fmu` archive that both versions write alike. It knows
//! nothing of robots. `docs/design.md` follows one doStep through these modules.
//!
//! Modules, each with one concern: [`model`] (the trait a model implements), [`status`],
//! [`states`] (which function may run in which state, per version), [`logger`], [`access`] (C
//! value types), [`instance`] (the life cycle), [`step`] (the step), [`io`] (get and set),
//! [`snapshot`] and [`record`] (FMU states and their bytes), [`boundary`] and [`fmu_state`] (the
//! version-free half of the C boundary), [`exchange`] and [`exchange_boundary`] (Model Exchange
//! and its C boundary), [`scheduled`] (Scheduled Execution's clock and activation), [`declaration`] and [`archive`] (what both versions'
//! descriptions and archives share), [`release`] (the version, licence and copyright every FMU
//! states), [`idle`] (a model that does nothing, for tests).

pub mod access;
pub mod archive;
pub mod boundary;
pub mod declaration;
pub mod error;
pub mod exchange;
pub mod exchange_boundary;
pub mod fmu_state;
pub mod guard;
pub mod idle;
pub mod instance;
pub mod io;
pub mod logger;
pub mod model;
pub mod record;
pub mod release;
pub mod scheduled;
pub mod snapshot;
pub mod states;
pub mod status;
pub mod step;

pub use fmu_decl;
pub use fmu_decl::state::StateVisitor;
pub use instance::Instance;
pub use logger::LogCategory;
pub use model::{
    Capabilities, DefaultExperiment, Environment, Model, ModelError, ModelInfo, StepError,
    StepReport,
};
pub use record::{StateReader, StateWriter};
pub use states::{FmiState, Function, Interface, Version};
pub use status::Status;
