//! The C boundary's version-free half: the handle behind every instance pointer (with a tag
//! that tells this model's live instances from foreign or freed pointers), the panic barrier
//! every entry point runs in, and the checks of C arrays and strings. The FMI 2.0 and FMI 3.0
//! layers call their functions through [`with`].
//!
//! # Safety
//! An instance pointer is one returned by [`into_component`] (anything else is detected by its
//! tag only on a best-effort basis); arrays have the stated lengths.

#![allow(clippy::missing_safety_doc)]

use std::any::Any;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::instance::Instance;
use crate::model::Model;
use crate::states::Function;
use crate::status::Status;

/// An instance as the importer holds it (fmi2Component, fmi3Instance).
pub type InstancePtr = *mut c_void;

/// The instance behind an instance pointer, with a tag that tells our instances from foreign
/// pointers (another model's instance, a freed one).
#[repr(C)]
pub struct Handle<M: Model> {
    tag: u64,
    instance: Instance<M>,
}

/// The tag of `M`'s instances and states: a hash of its model identifier.
pub(crate) fn tag_of<M: Model>(salt: u64) -> u64 {
    M::info()
        .model_identifier
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325 ^ salt, |h, b| {
            (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
        })
}

pub(crate) const FREED: u64 = 0xdead_dead_dead_dead;

fn panic_message(p: &(dyn Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

pub unsafe fn cstr<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// The instance behind `c`, if it is one of `M`'s live instances.
unsafe fn instance<'a, M: Model>(c: InstancePtr) -> Option<&'a mut Handle<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Handle<M>>()) {
        return None;
    }
    let h = unsafe { &mut *(c as *mut Handle<M>) };
    (h.tag == tag_of::<M>(0)).then_some(h)
}

/// Runs `f` on the instance behind `c` inside the panic barrier; the status it returns passes
/// through [`Instance::returned`], so what an error does to the state is decided in one place.
pub unsafe fn with<M: Model>(
    c: InstancePtr,
    func: Function,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> c_int {
    unsafe { with_named::<M>(c, |inst| inst.name(func), f) }
}

/// [`with`] for a function the table does not hold (one a version adds that this layer does
/// not provide): `name` gives its C name for the panic message.
pub unsafe fn with_named<M: Model>(
    c: InstancePtr,
    name: impl FnOnce(&Instance<M>) -> &'static str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> c_int {
    let Some(h) = (unsafe { instance::<M>(c) }) else {
        return Status::Error as c_int;
    };
    let inst: *mut Instance<M> = &mut h.instance;
    match catch_unwind(AssertUnwindSafe(|| {
        let inst = unsafe { &mut *inst };
        let status = f(inst);
        inst.returned(status)
    })) {
        Ok(s) => s as c_int,
        Err(p) => {
            let inst = unsafe { &mut *inst };
            let name = name(inst);
            inst.on_panic(name, &panic_message(&*p)) as c_int
        }
    }
}

/// A slice from a C array, empty when `n` is 0 (the pointer may then be NULL); `None` when the
/// pointer is NULL for a non-empty array.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The value a C output argument points to; `None` when the pointer is NULL or misaligned for
/// `T` (writing through it would be undefined).
pub unsafe fn out<'a, T>(p: *mut T) -> Option<&'a mut T> {
    if p.is_null() || !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        None
    } else {
        Some(unsafe { &mut *p })
    }
}

/// The Error of a pointer argument `what` that is NULL or misaligned for its type (every check
/// of one, [`slice`], [`slice_mut`] and [`out`], refuses both).
pub fn null_arg<M: Model>(inst: &mut Instance<M>, func: Function, what: &str) -> Status {
    inst.fail(
        Status::Error,
        inst.name(func),
        &format!("{what} is NULL or misaligned"),
    )
}

/// The component handle of a new instance (freed by [`free_instance`]).
pub fn into_component<M: Model>(instance: Instance<M>) -> InstancePtr {
    Box::into_raw(Box::new(Handle {
        tag: tag_of::<M>(0),
        instance,
    })) as InstancePtr
}

pub unsafe fn free_instance<M: Model>(c: InstancePtr) {
    if let Some(h) = unsafe { instance::<M>(c) } {
        h.tag = FREED;
        let boxed = unsafe { Box::from_raw(c as *mut Handle<M>) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
    }
}

/// SetDebugLogging (both versions): `categories` is an array of `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: InstancePtr,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> c_int {
    const F: Function = Function::SetDebugLogging;
    unsafe {
        with::<M>(c, F, |inst| {
            let Some(cats) = slice(categories, n) else {
                return null_arg(inst, F, "categories");
            };
            let mut names = Vec::with_capacity(n);
            for &p in cats {
                match cstr(p) {
                    Some(s) => names.push(s),
                    None => {
                        let name = inst.name(F);
                        return inst.fail(
                            Status::Error,
                            name,
                            "a category name is NULL or not UTF-8",
                        );
                    }
                }
            }
            inst.set_debug_logging(on, &names)
        })
    }
}

macro_rules! simple {
    ($fn:ident, $f:ident) => {
        /// The function of that name, the same in both versions.
        pub unsafe fn $fn<M: Model>(c: InstancePtr) -> c_int {
            unsafe { with::<M>(c, Function::$f, |inst| inst.$fn()) }
        }
    };
}
simple!(enter_initialization_mode, EnterInitializationMode);
simple!(exit_initialization_mode, ExitInitializationMode);
simple!(terminate, Terminate);
simple!(reset, Reset);
