//! The C boundary: generic bodies of the 34 `fmi2*` functions, and [`export_fmi2!`] that emits
//! them as `#[no_mangle] extern "C"` symbols for one model type.
//!
//! # Safety
//! Each function takes the arguments the FMI 2.0 standard defines for its `fmi2*` namesake: a
//! component returned by this model's fmi2Instantiate (anything else is detected by its tag only
//! on a best-effort basis), and arrays of the stated lengths. NULL arrays are refused.
//!
//! Every body runs inside `catch_unwind`: a panic becomes fmi2Fatal (or NULL from
//! fmi2Instantiate) with the panic message logged, never an unwind into the host.

#![allow(clippy::missing_safety_doc)]

use std::any::Any;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::access::{CValue, Fmi2Bool};
use crate::instance::Instance;
use crate::logger::{LogSink, Logger};
use crate::model::Model;
use crate::states::{Function, Version};
use crate::types::*;

pub use crate::ffi_state::*;

/// The instance behind an fmi2Component, with a tag that tells our instances from foreign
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
unsafe fn instance<'a, M: Model>(c: Fmi2Component) -> Option<&'a mut Handle<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Handle<M>>()) {
        return None;
    }
    let h = unsafe { &mut *(c as *mut Handle<M>) };
    (h.tag == tag_of::<M>(0)).then_some(h)
}

/// Runs `f` on the instance behind `c` inside the panic barrier; the status it returns passes
/// through [`Instance::returned`], so what an error does to the state is decided in one place.
pub unsafe fn with<M: Model>(
    c: Fmi2Component,
    func: Function,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> c_int {
    unsafe { with_named::<M>(c, |inst| inst.name(func), f) }
}

/// [`with`] for a function the table does not hold (one a version adds that this layer does
/// not provide): `name` gives its C name for the panic message.
pub unsafe fn with_named<M: Model>(
    c: Fmi2Component,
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

pub fn null_arg<M: Model>(inst: &mut Instance<M>, func: Function, what: &str) -> Status {
    inst.fail(Status::Error, inst.name(func), &format!("{what} is NULL"))
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    name: Fmi2String,
    fmu_type: c_int,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let body = || -> Fmi2Component {
        if functions.is_null()
            || !(functions as usize).is_multiple_of(std::mem::align_of::<CallbackFunctions>())
        {
            return std::ptr::null_mut();
        }
        let cb = unsafe { *functions };
        let Some(logger) = cb.logger else {
            return std::ptr::null_mut();
        };
        let shown = unsafe { cstr(name) }.unwrap_or("");
        let mut log = Logger::new(
            Version::Fmi2,
            LogSink::C {
                logger,
                env: cb.component_environment,
            },
            shown,
            logging_on != FMI2_FALSE,
        );
        let mut refuse = |msg: String| {
            log.log(Status::Error, &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        if name.is_null() || shown.trim().is_empty() {
            return refuse(
                "instanceName is NULL, not UTF-8, or has no character other than white space"
                    .into(),
            );
        }
        if fmu_type != FMI2_CO_SIMULATION {
            return refuse(format!(
                "fmuType = {fmu_type}: this FMU supports only fmi2CoSimulation ({FMI2_CO_SIMULATION})"
            ));
        }
        let expected = match crate::description::model_description_xml::<M>() {
            Ok((_, g)) => g,
            Err(e) => return refuse(format!("internal: cannot build the model description: {e}")),
        };
        match unsafe { cstr(guid) } {
            Some(g) if g == expected => {}
            Some(g) => {
                return refuse(format!(
                    "GUID {g} does not match this binary's {expected}: the modelDescription.xml comes from another build or version of {}",
                    M::info().model_identifier
                ));
            }
            None => return refuse("fmuGUID is NULL or not UTF-8".into()),
        }
        let mut inst = Instance::<M>::new(log, expected);
        match unsafe { cstr(resource_location) } {
            Some(r) => inst.event(&format!(
                "resource location {r} (this FMU has no resources)"
            )),
            None => inst.event("no resource location given (this FMU needs none)"),
        }
        into_component(inst)
    };
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(std::ptr::null_mut())
}

/// The component handle of a new instance (freed by [`free_instance`]).
pub fn into_component<M: Model>(instance: Instance<M>) -> Fmi2Component {
    Box::into_raw(Box::new(Handle {
        tag: tag_of::<M>(0),
        instance,
    })) as Fmi2Component
}

pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    if let Some(h) = unsafe { instance::<M>(c) } {
        h.tag = FREED;
        let boxed = unsafe { Box::from_raw(c as *mut Handle<M>) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
    }
}

pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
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
                    None => return null_arg(inst, F, "a category name"),
                }
            }
            inst.set_debug_logging(on != FMI2_FALSE, &names)
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    tol_defined: Fmi2Boolean,
    tol: f64,
    start: f64,
    stop_defined: Fmi2Boolean,
    stop: f64,
) -> c_int {
    unsafe {
        with::<M>(c, Function::SetupExperiment, |inst| {
            inst.setup_experiment(
                (tol_defined != FMI2_FALSE).then_some(tol),
                start,
                (stop_defined != FMI2_FALSE).then_some(stop),
            )
        })
    }
}

macro_rules! simple {
    ($fn:ident, $method:ident, $f:ident) => {
        pub unsafe fn $fn<M: Model>(c: Fmi2Component) -> c_int {
            unsafe { with::<M>(c, Function::$f, |inst| inst.$method()) }
        }
    };
}
simple!(
    enter_initialization_mode,
    enter_initialization_mode,
    EnterInitializationMode
);
simple!(
    exit_initialization_mode,
    exit_initialization_mode,
    ExitInitializationMode
);
simple!(terminate, terminate, Terminate);
simple!(reset, reset, Reset);

/// fmi2GetReal, fmi2GetInteger, fmi2GetBoolean (`T` = [`Fmi2Bool`] for fmi2Boolean arrays).
pub unsafe fn get<M: Model, T: CValue>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut T,
) -> c_int {
    unsafe {
        with::<M>(c, T::GET, |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(out)) => inst.get(vr, out),
                _ => null_arg(inst, T::GET, "vr or value"),
            }
        })
    }
}

/// fmi2SetReal, fmi2SetInteger, fmi2SetBoolean.
pub unsafe fn set<M: Model, T: CValue>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const T,
) -> c_int {
    unsafe {
        with::<M>(c, T::SET, |inst| match (slice(vr, n), slice(value, n)) {
            (Some(vr), Some(v)) => inst.set(vr, v),
            _ => null_arg(inst, T::SET, "vr or value"),
        })
    }
}

/// fmi2GetBoolean: fmi2Boolean is a C int.
pub unsafe fn get_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut Fmi2Boolean,
) -> c_int {
    unsafe { get::<M, Fmi2Bool>(c, vr, n, value as *mut Fmi2Bool) }
}

/// fmi2SetBoolean.
pub unsafe fn set_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const Fmi2Boolean,
) -> c_int {
    unsafe { set::<M, Fmi2Bool>(c, vr, n, value as *const Fmi2Bool) }
}

/// fmi2GetString: the strings stay valid until the next fmi2GetString of the instance.
pub unsafe fn get_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut Fmi2String,
) -> c_int {
    const F: Function = Function::GetString;
    unsafe {
        with::<M>(c, F, |inst| match (slice(vr, n), slice_mut(value, n)) {
            (Some(vr), Some(out)) => inst.get_strings(vr, out),
            _ => null_arg(inst, F, "vr or value"),
        })
    }
}

/// fmi2SetString: the FMU copies the strings.
pub unsafe fn set_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const Fmi2String,
) -> c_int {
    const F: Function = Function::SetString;
    unsafe {
        with::<M>(c, F, |inst| match (slice(vr, n), slice(value, n)) {
            (Some(vr), Some(ptrs)) => {
                let texts: Vec<Option<&str>> = ptrs.iter().map(|&p| cstr(p)).collect();
                inst.set_strings(vr, &texts)
            }
            _ => null_arg(inst, F, "vr or value"),
        })
    }
}

/// Functions whose capability flag is false: fmi2Error with the reason.
pub unsafe fn unsupported<M: Model>(c: Fmi2Component, f: Function, why: &'static str) -> c_int {
    unsafe { with::<M>(c, f, |inst| inst.unsupported(f, why)) }
}

pub unsafe fn do_step<M: Model>(c: Fmi2Component, t: f64, h: f64, _no_prior: Fmi2Boolean) -> c_int {
    unsafe { with::<M>(c, Function::DoStep, |inst| inst.do_step(t, h)) }
}

/// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus.
pub unsafe fn get_status<M: Model>(
    c: Fmi2Component,
    f: Function,
    kind: c_int,
    out: *mut c_void,
) -> c_int {
    unsafe {
        with::<M>(c, f, |inst| {
            if out.is_null() {
                return null_arg(inst, f, "value");
            }
            inst.no_status(f, kind)
        })
    }
}

pub unsafe fn get_real_status<M: Model>(c: Fmi2Component, kind: c_int, out: *mut f64) -> c_int {
    const F: Function = Function::GetRealStatus;
    unsafe {
        with::<M>(c, F, |inst| match out.as_mut() {
            Some(o) => inst.real_status(kind, o),
            None => null_arg(inst, F, "value"),
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: Fmi2Component,
    kind: c_int,
    out: *mut Fmi2Boolean,
) -> c_int {
    const F: Function = Function::GetBooleanStatus;
    unsafe {
        with::<M>(c, F, |inst| match out.as_mut() {
            Some(o) => {
                let mut b = false;
                let s = inst.boolean_status(kind, &mut b);
                if s == Status::Ok {
                    *o = b as Fmi2Boolean;
                }
                s
            }
            None => null_arg(inst, F, "value"),
        })
    }
}
