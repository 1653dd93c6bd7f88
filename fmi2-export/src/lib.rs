//! The FMI 2.0 layer over [`fmu_core`]: the 44 `fmi2*` functions of `fmi2Functions.h` ([`ffi`]
//! and, for Model Exchange, [`exchange`], emitted by [`export_fmi2!`]), the C types of
//! `fmi2TypesPlatform.h` ([`types`], [`access`]), the FMI 2.0 `modelDescription.xml`
//! ([`description`]) and the FMI 2.0 archive ([`pack`]); [`testing`] counts allocations through
//! this ABI for the model crates' tests. Everything else an FMU does is the core's.

pub mod access;
pub mod description;
pub mod exchange;
pub mod export;
pub mod ffi;
pub mod pack;
pub mod testing;
pub mod types;

#[cfg(test)]
mod tests;

pub use fmu_core;
