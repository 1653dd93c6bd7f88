//! The C boundary of FMI 3.0 Model Exchange (section 3.2) where its signatures are its own:
//! fmi3UpdateDiscreteStates with its six results, fmi3CompletedIntegratorStep with C `bool`s,
//! the two counts, and fmi3EnterEventMode, which FMI 3.0 also gives Co-Simulation with an event
//! mode (which these FMUs do not have). The functions FMI 2.0 shares are
//! `fmu_core::exchange_boundary`'s.

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_int;

use fmu_core::boundary::{null_arg, out, with, with_named};
use fmu_core::exchange_boundary as shared;
use fmu_core::states::{Function, Interface};
use fmu_core::{Model, Status};

use crate::ffi::{Fmi3Instance, not_provided};

const NO_EVENT_MODE: &str = "this FMU has no event mode in Co-Simulation (hasEventMode = false)";

/// fmi3EnterEventMode: Model Exchange's, refused with the reason on a Co-Simulation instance.
pub unsafe fn enter_event_mode<M: Model>(c: Fmi3Instance) -> c_int {
    const F: Function = Function::EnterEventMode;
    unsafe {
        with::<M>(c, F, |inst| match inst.interface() {
            Interface::CoSimulation => not_provided(inst, "fmi3EnterEventMode", NO_EVENT_MODE),
            // Model Exchange's; refused by the table on a Scheduled Execution instance.
            Interface::ModelExchange | Interface::ScheduledExecution => inst.enter_event_mode(),
        })
    }
}

/// fmi3UpdateDiscreteStates: the event iteration ends at once (no discrete states, no time
/// events, no state changed); the results are written only on success.
pub unsafe fn update_discrete_states<M: Model>(
    c: Fmi3Instance,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> c_int {
    const F: Function = Function::NewDiscreteStates;
    const RESULTS: &str = "discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined or nextEventTime";
    unsafe {
        with::<M>(c, F, |inst| {
            if inst.interface() == Interface::CoSimulation {
                return not_provided(inst, "fmi3UpdateDiscreteStates", NO_EVENT_MODE);
            }
            let (Some(a), Some(b), Some(d), Some(e), Some(g), Some(next)) = (
                out(discrete_states_need_update),
                out(terminate_simulation),
                out(nominals_changed),
                out(values_changed),
                out(next_event_time_defined),
                out(next_event_time),
            ) else {
                return null_arg(inst, F, RESULTS);
            };
            let s = inst.new_discrete_states();
            if s == Status::Ok {
                for p in [a, b, d, e, g] {
                    *p = false;
                }
                *next = 0.0;
            }
            s
        })
    }
}

/// fmi3CompletedIntegratorStep, with C `bool` results.
pub unsafe fn completed_integrator_step<M: Model>(
    c: Fmi3Instance,
    _no_set_fmu_state_prior: bool,
    enter_event_mode: *mut bool,
    terminate_simulation: *mut bool,
) -> c_int {
    unsafe {
        shared::completed_integrator_step::<M, bool>(
            c,
            enter_event_mode,
            terminate_simulation,
            false,
        )
    }
}

/// fmi3GetNumberOfContinuousStates and fmi3GetNumberOfEventIndicators.
pub unsafe fn get_number_of<M: Model>(c: Fmi3Instance, f: Function, n: *mut usize) -> c_int {
    unsafe {
        with::<M>(c, f, |inst| {
            let Some(n) = out(n) else {
                return null_arg(inst, f, "the count");
            };
            match inst.get_number_of(f) {
                Ok(count) => {
                    *n = count;
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// A Co-Simulation function these FMUs do not provide (fmi3EnterStepMode,
/// fmi3GetOutputDerivatives): refused with `why` on a Co-Simulation instance, and as a function
/// of another interface on a Model Exchange or Scheduled Execution one.
pub unsafe fn co_simulation_only<M: Model>(
    c: Fmi3Instance,
    name: &'static str,
    why: &'static str,
) -> c_int {
    unsafe {
        with_named::<M>(
            c,
            |_| name,
            |inst| {
                let why = match inst.interface() {
                    Interface::CoSimulation => why.to_string(),
                    other => format!(
                        "illegal call: a Co-Simulation function, and this instance was instantiated for {}",
                        other.name()
                    ),
                };
                not_provided(inst, name, &why)
            },
        )
    }
}

pub use shared::{
    enter_continuous_time_mode, get_continuous_states, get_derivatives, get_event_indicators,
    get_nominals, set_continuous_states, set_time,
};
