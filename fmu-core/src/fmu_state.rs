//! The C boundary of FMU states, the same in both versions: Get/Set/FreeFMUState and their
//! serialisation (fmi2GetFMUstate, fmi3GetFMUState, ...). A state handle carries a tag, like an
//! instance, so a pointer from another model or one already freed is refused.

#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_int, c_void};

use crate::boundary::{FREED, InstancePtr, null_arg, slice, slice_mut, tag_of, with};
use crate::model::Model;
use crate::snapshot::Snapshot;
use crate::states::Function;
use crate::status::Status;

/// An FMU state as the importer holds it (fmi2FMUstate, fmi3FMUState).
pub type FmuStatePtr = *mut c_void;

#[repr(C)]
pub(crate) struct StateHandle<M: Model> {
    tag: u64,
    snapshot: Snapshot<M>,
}

pub unsafe fn get_fmu_state<M: Model>(c: InstancePtr, state: *mut FmuStatePtr) -> c_int {
    const F: Function = Function::GetFMUstate;
    unsafe {
        with::<M>(c, F, |inst| {
            if state.is_null() {
                return null_arg(inst, F, "FMUstate");
            }
            if let Some(existing) = state_handle::<M>(*state) {
                return inst.snapshot_into(&mut existing.snapshot);
            }
            if !(*state).is_null() {
                return inst.fail(
                    Status::Error,
                    inst.name(F),
                    "*FMUstate is neither NULL nor a state of this model",
                );
            }
            match inst.snapshot() {
                Ok(snapshot) => {
                    *state = Box::into_raw(Box::new(StateHandle {
                        tag: tag_of::<M>(1),
                        snapshot,
                    })) as FmuStatePtr;
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

unsafe fn state_handle<'a, M: Model>(s: FmuStatePtr) -> Option<&'a mut StateHandle<M>> {
    if s.is_null() || !(s as usize).is_multiple_of(std::mem::align_of::<StateHandle<M>>()) {
        return None;
    }
    let h = unsafe { &mut *(s as *mut StateHandle<M>) };
    (h.tag == tag_of::<M>(1)).then_some(h)
}

pub unsafe fn set_fmu_state<M: Model>(c: InstancePtr, state: FmuStatePtr) -> c_int {
    const F: Function = Function::SetFMUstate;
    unsafe {
        with::<M>(c, F, |inst| match state_handle::<M>(state) {
            Some(h) => inst.restore(&h.snapshot),
            None => inst.fail(
                Status::Error,
                inst.name(F),
                "FMUstate is NULL or not a state of this model",
            ),
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: InstancePtr, state: *mut FmuStatePtr) -> c_int {
    const F: Function = Function::FreeFMUstate;
    unsafe {
        with::<M>(c, F, |inst| {
            if let Err(s) = inst.require(F) {
                return s;
            }
            if state.is_null() {
                return null_arg(inst, F, "FMUstate");
            }
            if (*state).is_null() {
                return Status::Ok;
            }
            match state_handle::<M>(*state) {
                Some(h) => {
                    h.tag = FREED;
                    drop(Box::from_raw(*state as *mut StateHandle<M>));
                    *state = std::ptr::null_mut();
                    Status::Ok
                }
                None => inst.fail(
                    Status::Error,
                    inst.name(F),
                    "*FMUstate is not a state of this model",
                ),
            }
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: InstancePtr,
    state: FmuStatePtr,
    size: *mut usize,
) -> c_int {
    const F: Function = Function::SerializedFMUstateSize;
    unsafe {
        with::<M>(c, F, |inst| {
            match (state_handle::<M>(state), size.is_null()) {
                (Some(h), false) => match inst.serialize(F, &h.snapshot) {
                    Ok(bytes) => {
                        *size = bytes.len();
                        Status::Ok
                    }
                    Err(s) => s,
                },
                _ => inst.fail(
                    Status::Error,
                    inst.name(F),
                    "FMUstate is not a state of this model, or size is NULL",
                ),
            }
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: InstancePtr,
    state: FmuStatePtr,
    out: *mut std::ffi::c_char,
    size: usize,
) -> c_int {
    const F: Function = Function::SerializeFMUstate;
    unsafe {
        with::<M>(c, F, |inst| {
            let Some(h) = state_handle::<M>(state) else {
                return inst.fail(
                    Status::Error,
                    inst.name(F),
                    "FMUstate is not a state of this model",
                );
            };
            let bytes = match inst.serialize(F, &h.snapshot) {
                Ok(b) => b,
                Err(s) => return s,
            };
            if bytes.len() > size {
                let msg = format!(
                    "buffer of {size} bytes is too small; {} says {}",
                    inst.name(Function::SerializedFMUstateSize),
                    bytes.len()
                );
                return inst.fail(Status::Error, inst.name(F), &msg);
            }
            match slice_mut(out as *mut u8, bytes.len()) {
                Some(dst) => {
                    dst.copy_from_slice(&bytes);
                    Status::Ok
                }
                None => null_arg(inst, F, "serializedState"),
            }
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: InstancePtr,
    data: *const std::ffi::c_char,
    size: usize,
    state: *mut FmuStatePtr,
) -> c_int {
    const F: Function = Function::DeSerializeFMUstate;
    unsafe {
        with::<M>(c, F, |inst| {
            let (Some(bytes), false) = (slice(data as *const u8, size), state.is_null()) else {
                return null_arg(inst, F, "serializedState or FMUstate");
            };
            match inst.deserialize(bytes) {
                Ok(snapshot) => {
                    if let Some(existing) = state_handle::<M>(*state) {
                        existing.snapshot = snapshot;
                    } else {
                        *state = Box::into_raw(Box::new(StateHandle {
                            tag: tag_of::<M>(1),
                            snapshot,
                        })) as FmuStatePtr;
                    }
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}
