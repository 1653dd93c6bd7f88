//! The C boundary of Model Exchange (FMI 2.0 section 3.2): the generic bodies of its ten
//! functions, each a checked call of the core's [`Instance`] (fmu-core's `exchange`), inside
//! the panic barrier like every other entry point.

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_int;

use fmu_core::boundary::{null_arg, slice, slice_mut, with};
use fmu_core::states::Function;
use fmu_core::{Instance, Model};

use crate::types::*;

pub unsafe fn enter_event_mode<M: Model>(c: Fmi2Component) -> c_int {
    unsafe { with::<M>(c, Function::EnterEventMode, Instance::enter_event_mode) }
}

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

pub unsafe fn enter_continuous_time_mode<M: Model>(c: Fmi2Component) -> c_int {
    unsafe {
        with::<M>(
            c,
            Function::EnterContinuousTimeMode,
            Instance::enter_continuous_time_mode,
        )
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

pub unsafe fn set_time<M: Model>(c: Fmi2Component, t: f64) -> c_int {
    unsafe { with::<M>(c, Function::SetTime, |inst| inst.set_time(t)) }
}

pub unsafe fn set_continuous_states<M: Model>(c: Fmi2Component, x: *const f64, n: usize) -> c_int {
    const F: Function = Function::SetContinuousStates;
    unsafe {
        with::<M>(c, F, |inst| match slice(x, n) {
            Some(x) => inst.set_continuous_states(x),
            None => null_arg(inst, F, "x (NULL or misaligned)"),
        })
    }
}

/// fmi2GetContinuousStates, fmi2GetDerivatives and fmi2GetNominalsOfContinuousStates: a
/// vector of the continuous states' length written by `get`.
unsafe fn vector<M: Model>(
    c: Fmi2Component,
    f: Function,
    out: *mut f64,
    n: usize,
    get: fn(&mut Instance<M>, &mut [f64]) -> Status,
) -> c_int {
    unsafe {
        with::<M>(c, f, |inst| match slice_mut(out, n) {
            Some(out) => get(inst, out),
            None => null_arg(inst, f, "the vector (NULL or misaligned)"),
        })
    }
}

pub unsafe fn get_continuous_states<M: Model>(c: Fmi2Component, x: *mut f64, n: usize) -> c_int {
    unsafe {
        vector::<M>(
            c,
            Function::GetContinuousStates,
            x,
            n,
            Instance::get_continuous_states,
        )
    }
}

pub unsafe fn get_derivatives<M: Model>(c: Fmi2Component, dx: *mut f64, n: usize) -> c_int {
    unsafe {
        vector::<M>(
            c,
            Function::GetDerivatives,
            dx,
            n,
            Instance::get_derivatives,
        )
    }
}

pub unsafe fn get_nominals<M: Model>(c: Fmi2Component, x: *mut f64, n: usize) -> c_int {
    unsafe {
        vector::<M>(
            c,
            Function::GetNominalsOfContinuousStates,
            x,
            n,
            Instance::get_nominals,
        )
    }
}

/// fmi2GetEventIndicators: there are none, so only ni = 0 is right (the array is not read).
pub unsafe fn get_event_indicators<M: Model>(c: Fmi2Component, _z: *mut f64, n: usize) -> c_int {
    unsafe {
        with::<M>(c, Function::GetEventIndicators, |inst| {
            inst.get_event_indicators(n)
        })
    }
}
