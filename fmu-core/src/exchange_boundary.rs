//! The version-free half of Model Exchange's C boundary: the bodies of the functions whose C
//! signatures FMI 2.0 and FMI 3.0 share (an instance, a time, a vector of doubles and its
//! length), each a checked call of the instance's [`crate::exchange`] methods inside the panic
//! barrier (CompletedIntegratorStep generic over the version's Boolean). The functions with
//! version-specific event arguments are the layers'.
//!
//! # Safety
//! As for [`crate::boundary`]: an instance pointer from this model's instantiation, arrays of
//! the stated lengths (NULL or misaligned ones of non-zero length are refused).

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_int;

use crate::boundary::{InstancePtr, null_arg, out, slice, slice_mut, with};
use crate::instance::Instance;
use crate::model::Model;
use crate::states::Function;
use crate::status::Status;

pub unsafe fn enter_event_mode<M: Model>(c: InstancePtr) -> c_int {
    unsafe { with::<M>(c, Function::EnterEventMode, Instance::enter_event_mode) }
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: InstancePtr) -> c_int {
    unsafe {
        with::<M>(
            c,
            Function::EnterContinuousTimeMode,
            Instance::enter_continuous_time_mode,
        )
    }
}

pub unsafe fn set_time<M: Model>(c: InstancePtr, t: f64) -> c_int {
    unsafe { with::<M>(c, Function::SetTime, |inst| inst.set_time(t)) }
}

pub unsafe fn set_continuous_states<M: Model>(c: InstancePtr, x: *const f64, n: usize) -> c_int {
    const F: Function = Function::SetContinuousStates;
    unsafe {
        with::<M>(c, F, |inst| match slice(x, n) {
            Some(x) => inst.set_continuous_states(x),
            None => null_arg(inst, F, "the state vector"),
        })
    }
}

/// The continuous states, their derivatives and their nominals: a vector of the continuous
/// states' length written by `get`.
unsafe fn vector<M: Model>(
    c: InstancePtr,
    f: Function,
    out: *mut f64,
    n: usize,
    get: fn(&mut Instance<M>, &mut [f64]) -> Status,
) -> c_int {
    unsafe {
        with::<M>(c, f, |inst| match slice_mut(out, n) {
            Some(out) => get(inst, out),
            None => null_arg(inst, f, "the vector"),
        })
    }
}

pub unsafe fn get_continuous_states<M: Model>(c: InstancePtr, x: *mut f64, n: usize) -> c_int {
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

pub unsafe fn get_derivatives<M: Model>(c: InstancePtr, dx: *mut f64, n: usize) -> c_int {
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

pub unsafe fn get_nominals<M: Model>(c: InstancePtr, x: *mut f64, n: usize) -> c_int {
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

/// CompletedIntegratorStep: never asks for a step event or the end of the simulation. `B` is
/// the version's Boolean and `no` its false, written to both results only on success.
pub unsafe fn completed_integrator_step<M: Model, B: Copy>(
    c: InstancePtr,
    enter_event_mode: *mut B,
    terminate_simulation: *mut B,
    no: B,
) -> c_int {
    const F: Function = Function::CompletedIntegratorStep;
    unsafe {
        with::<M>(c, F, |inst| {
            let (Some(event), Some(stop)) = (out(enter_event_mode), out(terminate_simulation))
            else {
                return null_arg(inst, F, "enterEventMode or terminateSimulation");
            };
            let s = inst.completed_integrator_step();
            if s == Status::Ok {
                (*event, *stop) = (no, no);
            }
            s
        })
    }
}

/// There are no event indicators, so only a length of 0 is right (the array is not read).
pub unsafe fn get_event_indicators<M: Model>(c: InstancePtr, _z: *mut f64, n: usize) -> c_int {
    unsafe {
        with::<M>(c, Function::GetEventIndicators, |inst| {
            inst.get_event_indicators(n)
        })
    }
}
