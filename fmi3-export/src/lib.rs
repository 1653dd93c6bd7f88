//! The FMI 3.0 layer over [`fmu_core`]: Co-Simulation, and Model Exchange and Scheduled
//! Execution for a model that has them.
//!
//! The [`fmu_core::Model`] a model implements is exported as FMI 3.0 by invoking
//! [`export_fmi3!`] beside `fmi2_export::export_fmi2!` in its `cdylib` crate: one library then has
//! both function sets, and its `pack` binary writes an archive per version around it, each
//! with its own `modelDescription.xml`. Everything version-independent is the core's: the
//! instance and its life cycle, the one state table (with an FMI 3.0 column), the checks of
//! every value reference, type and value, snapshots and their serialisation, rollback of a
//! failed step, the logger and the panic barrier. This crate adds what FMI 3.0 says
//! differently: the C signatures ([`ffi`], [`export`], [`exchange`], [`scheduled`]), the FMI 3.0 description
//! ([`description`], with the independent variable `time`), and the archive layout ([`pack`]).
//!
//! What an FMU of this layer declares in FMI 3.0: Co-Simulation (and Model Exchange where
//! [`fmu_core::Model::MODEL_EXCHANGE`]: no event indicators, no step events,
//! `needsCompletedIntegratorStep = false`; and Scheduled Execution with one fixed periodic
//! input clock, `sample`, where [`fmu_core::Model::SCHEDULED_EXECUTION`]), no Co-Simulation
//! event mode, no early
//! return (a step always completes or is discarded whole: the models step in one call and have
//! nothing to report mid-step), no intermediate update, no structural parameters,
//! variable communication steps and FMU states as the model's capabilities say, no
//! `fixedInternalStepSize` (the plant subdivides its step internally).

pub mod description;
pub mod exchange;
pub mod export;
pub mod ffi;
pub mod pack;
pub mod scheduled;

pub use fmu_core;
