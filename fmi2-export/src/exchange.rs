//! The C boundary of Model Exchange (FMI 2.0 section 3.2): the bodies of the two functions with
//! FMI 2.0's own argument types (fmi2EventInfo, fmi2Boolean), checked calls of the core's
//! instance inside the panic barrier. The other eight are the core's, shared with FMI 3.0
//! (`fmu_core::exchange_boundary`).

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_int;

use fmu_core::Model;
use fmu_core::boundary::{null_arg, out, with};
use fmu_core::states::Function;

use crate::types::*;

/// fmi2NewDiscreteStates: the event iteration ends at once (no discrete states, no time
/// events); `info` is written only on success.
pub unsafe fn new_discrete_states<M: Model>(c: Fmi2Component, info: *mut EventInfo) -> c_int {
    const F: Function = Function::NewDiscreteStates;
    unsafe {
        with::<M>(c, F, |inst| {
            let Some(info) = out(info) else {
                return null_arg(inst, F, "fmi2EventInfo");
            };
            let s = inst.new_discrete_states();
            if s == Status::Ok {
                *info = EventInfo::default();
            }
            s
        })
    }
}

/// fmi2CompletedIntegratorStep, with fmi2Boolean results.
pub unsafe fn completed_integrator_step<M: Model>(
    c: Fmi2Component,
    _no_set_fmu_state_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate_simulation: *mut Fmi2Boolean,
) -> c_int {
    unsafe {
        fmu_core::exchange_boundary::completed_integrator_step::<M, Fmi2Boolean>(
            c,
            enter_event_mode,
            terminate_simulation,
            FMI2_FALSE,
        )
    }
}
