//! The C boundary of Model Exchange (FMI 2.0 section 3.2): the bodies of the two functions with
//! FMI 2.0's own argument types (fmi2EventInfo, fmi2Boolean), each a checked call of the core's
//! [`Instance`] inside the panic barrier. The other eight are the core's, shared with FMI 3.0
//! (`fmu_core::exchange_boundary`).

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_int;

use fmu_core::Model;
use fmu_core::boundary::{null_arg, with};
use fmu_core::states::Function;

use crate::types::*;

/// fmi2NewDiscreteStates: the event iteration ends at once (no discrete states, no time
/// events); `info` is written only on success.
pub unsafe fn new_discrete_states<M: Model>(c: Fmi2Component, info: *mut EventInfo) -> c_int {
    const F: Function = Function::NewDiscreteStates;
    unsafe {
        with::<M>(c, F, |inst| {
            if info.is_null() || !(info as usize).is_multiple_of(std::mem::align_of::<EventInfo>())
            {
                return null_arg(inst, F, "fmi2EventInfo (NULL or misaligned)");
            }
            let s = inst.new_discrete_states();
            if s == Status::Ok {
                *info = EventInfo::default();
            }
            s
        })
    }
}

/// fmi2CompletedIntegratorStep: never asks for a step event or the end of the simulation.
pub unsafe fn completed_integrator_step<M: Model>(
    c: Fmi2Component,
    _no_set_fmu_state_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate_simulation: *mut Fmi2Boolean,
) -> c_int {
    const F: Function = Function::CompletedIntegratorStep;
    unsafe {
        with::<M>(c, F, |inst| {
            let (Some(event), Some(stop)) =
                (enter_event_mode.as_mut(), terminate_simulation.as_mut())
            else {
                return null_arg(inst, F, "enterEventMode or terminateSimulation");
            };
            let s = inst.completed_integrator_step();
            if s == Status::Ok {
                (*event, *stop) = (FMI2_FALSE, FMI2_FALSE);
            }
            s
        })
    }
}
