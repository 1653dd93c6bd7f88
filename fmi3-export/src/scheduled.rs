//! The C boundary of FMI 3.0 Scheduled Execution (chapter 5) and of the clock `sample`:
//! fmi3ActivateModelPartition, fmi3SetIntervalDecimal, and the refusals of the clock functions
//! these FMUs do not provide, with the reason FMI 3.0 section 2.2.9 gives for this clock's type.
//! The activation itself is the core's (`fmu_core::scheduled`); fmi3InstantiateScheduledExecution
//! is [`crate::ffi`]'s, beside the other instantiations.

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_int;

use fmu_core::boundary::{null_arg, slice, with, with_named};
use fmu_core::states::Function;
use fmu_core::{Instance, Model, Status};

use crate::description::clock_reference;
use crate::ffi::{Fmi3Instance, Fmi3ValueReference, not_provided};

/// The Error of a clock argument that is not the clock `sample`.
fn not_the_clock<M: Model>(inst: &mut Instance<M>, f: Function, vr: Fmi3ValueReference) -> Status {
    let clock = clock_reference(inst.variable_count());
    let why = format!(
        "value reference {vr} is not a clock of this FMU (its one clock, `{}`, has value reference {clock})",
        fmu_core::scheduled::CLOCK_NAME
    );
    let name = inst.name(f);
    inst.fail(Status::Error, name, &why)
}

/// fmi3ActivateModelPartition: the clock's partition at `activation_time`.
pub unsafe fn activate_model_partition<M: Model>(
    c: Fmi3Instance,
    clock: Fmi3ValueReference,
    activation_time: f64,
) -> c_int {
    const F: Function = Function::ActivateModelPartition;
    unsafe {
        with::<M>(c, F, |inst| {
            if let Err(s) = inst.require(F) {
                return s;
            }
            if clock != clock_reference(inst.variable_count()) {
                return not_the_clock(inst, F, clock);
            }
            inst.activate(activation_time)
        })
    }
}

/// fmi3SetIntervalDecimal of the clock; all or nothing.
pub unsafe fn set_interval_decimal<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    intervals: *const f64,
) -> c_int {
    const F: Function = Function::SetIntervalDecimal;
    unsafe {
        with::<M>(c, F, |inst| {
            if let Err(s) = inst.require(F) {
                return s;
            }
            let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(intervals, nvr)) else {
                return null_arg(inst, F, "valueReferences or intervals");
            };
            if let Some(&bad) = vrs
                .iter()
                .find(|&&v| v != clock_reference(inst.variable_count()))
            {
                return not_the_clock(inst, F, bad);
            }
            // The clock may be named more than once: the last interval holds, each checked.
            let kept = inst.clock();
            for &x in values {
                let s = inst.set_clock_interval(x);
                if s != Status::Ok {
                    inst.restore_clock(kept);
                    return s;
                }
            }
            Status::Ok
        })
    }
}

/// The clock functions this FMU does not provide, and why.
#[derive(Debug, Clone, Copy)]
pub enum ClockCall {
    GetClock,
    SetClock,
    GetInterval,
    GetShift,
    SetIntervalFraction,
    SetShift,
}

/// The refusal of a clock function this FMU does not provide: with the clock, the reason FMI
/// 3.0 section 2.2.9 gives for its type; without, that it has none.
pub unsafe fn clock_refusal<M: Model>(
    c: Fmi3Instance,
    name: &'static str,
    call: ClockCall,
) -> c_int {
    let why = if !M::SCHEDULED_EXECUTION {
        "this FMU has no clocks".to_string()
    } else {
        let clock = fmu_core::scheduled::CLOCK_NAME;
        match call {
            ClockCall::GetClock => format!(
                "`{clock}` is an input clock; fmi3GetClock reads output clocks, and this FMU has none"
            ),
            ClockCall::SetClock => format!(
                "`{clock}` is Scheduled Execution's: its partition is activated by fmi3ActivateModelPartition (fmi3SetClock must not be called in Scheduled Execution), and in Co-Simulation each communication step is one sample (no event mode, hasEventMode = false)"
            ),
            ClockCall::GetInterval | ClockCall::GetShift => format!(
                "`{clock}` is a fixed periodic clock with intervalDecimal: it ticks from the start time every intervalDecimal seconds or the interval fmi3SetIntervalDecimal sets in Initialization Mode; FMI 3.0 section 2.2.9 has fmi3GetInterval and fmi3GetShift for such a clock only without intervalDecimal"
            ),
            ClockCall::SetIntervalFraction => format!(
                "`{clock}` has supportsFraction = false: set its interval with fmi3SetIntervalDecimal"
            ),
            ClockCall::SetShift => format!(
                "the first tick of `{clock}` is at the start time (shift 0): FMI 3.0 section 2.2.9 lets the importer set only the interval of a fixed periodic clock with intervalDecimal"
            ),
        }
    };
    unsafe { with_named::<M>(c, |_| name, |inst| not_provided(inst, name, &why)) }
}
