//! The C boundary: generic bodies of the 34 `fmi2*` functions, and [`export_fmi2!`](crate::export_fmi2) that emits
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

use std::ffi::{c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmu_core::access::CValue;
use fmu_core::boundary::{cstr, into_component, null_arg, slice, slice_mut, with};
use fmu_core::logger::{LogSink, Logger};
use fmu_core::states::{Function, Interface, Version};
use fmu_core::{Instance, Model};

use crate::access::Fmi2Bool;
use crate::types::*;

pub use fmu_core::boundary::free_instance;
pub use fmu_core::fmu_state::*;

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// The local folder of a `file:` URI (FMI 2.0 section 2.1.6: `file:///path`,
/// `file://localhost/path` or `file:/path`, percent-encoded), or `None` for any other URI.
pub fn local_folder(uri: &str) -> Option<std::path::PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = match rest.strip_prefix("//") {
        Some(authority_and_path) => {
            let slash = authority_and_path.find('/')?;
            let (host, path) = authority_and_path.split_at(slash);
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            path
        }
        None => rest,
    };
    if !path.starts_with('/') {
        return None;
    }
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(std::path::PathBuf::from(String::from_utf8(out).ok()?))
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
        let interface = match fmu_type {
            FMI2_CO_SIMULATION => Interface::CoSimulation,
            FMI2_MODEL_EXCHANGE if M::MODEL_EXCHANGE => Interface::ModelExchange,
            _ if M::MODEL_EXCHANGE => {
                return refuse(format!(
                    "fmuType = {fmu_type}: give fmi2ModelExchange ({FMI2_MODEL_EXCHANGE}) or fmi2CoSimulation ({FMI2_CO_SIMULATION})"
                ));
            }
            _ => {
                return refuse(format!(
                    "fmuType = {fmu_type}: this FMU supports only fmi2CoSimulation ({FMI2_CO_SIMULATION})"
                ));
            }
        };
        let expected = match fmu_core::declaration::cached_token::<M>(Version::Fmi2, || {
            crate::description::model_description_xml::<M>().map(|(_, g)| g)
        }) {
            Ok(g) => g,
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
        let mut inst = Instance::<M>::new_for(Version::Fmi2, interface, log, expected);
        let has_resources = !M::info().resources.is_empty();
        match unsafe { cstr(resource_location) } {
            Some(r) if !has_resources => inst.event(&format!(
                "resource location {r} (this FMU has no resources)"
            )),
            Some(r) => match local_folder(r) {
                Some(folder) => {
                    inst.event(&format!(
                        "resource location {r}: resources in {}",
                        folder.display()
                    ));
                    inst.set_resources(Some(folder));
                }
                None => inst.event(&format!(
                    "resource location {r} is not a file: URI; files of resources/ are not found"
                )),
            },
            None if !has_resources => {
                inst.event("no resource location given (this FMU needs none)")
            }
            None => inst.event("no resource location given: files of resources/ are not found"),
        }
        into_component(inst)
    };
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(std::ptr::null_mut())
}

pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> c_int {
    unsafe { fmu_core::boundary::set_debug_logging::<M>(c, on != FMI2_FALSE, n, categories) }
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

pub use fmu_core::boundary::{
    enter_initialization_mode, exit_initialization_mode, reset, terminate,
};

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
            // This FMU never steps asynchronously, so none of these kinds is provided.
            if let Err(s) = inst.require(f) {
                return s;
            }
            let why = format!("status kind {kind} is not provided (doStep is synchronous)");
            inst.fail(Status::Discard, inst.name(f), &why)
        })
    }
}

/// fmi2GetRealStatus of `inst`: fmi2LastSuccessfulTime is provided, any other kind is Discard.
pub fn real_status<M: Model>(inst: &mut Instance<M>, kind: c_int, out: &mut f64) -> Status {
    const F: Function = Function::GetRealStatus;
    if let Err(s) = inst.require(F) {
        return s;
    }
    if kind == FMI2_LAST_SUCCESSFUL_TIME {
        *out = inst.last_successful_time();
        Status::Ok
    } else {
        let why = format!("status kind {kind} is not provided (only fmi2LastSuccessfulTime)");
        inst.fail(Status::Discard, inst.name(F), &why)
    }
}

/// fmi2GetBooleanStatus of `inst`: fmi2Terminated is provided, any other kind is Discard.
pub fn boolean_status<M: Model>(inst: &mut Instance<M>, kind: c_int, out: &mut bool) -> Status {
    const F: Function = Function::GetBooleanStatus;
    if let Err(s) = inst.require(F) {
        return s;
    }
    if kind == FMI2_TERMINATED {
        *out = inst.terminated();
        Status::Ok
    } else {
        let why = format!("status kind {kind} is not provided (only fmi2Terminated)");
        inst.fail(Status::Discard, inst.name(F), &why)
    }
}

pub unsafe fn get_real_status<M: Model>(c: Fmi2Component, kind: c_int, out: *mut f64) -> c_int {
    const F: Function = Function::GetRealStatus;
    unsafe {
        with::<M>(c, F, |inst| match fmu_core::boundary::out(out) {
            Some(o) => real_status(inst, kind, o),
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
        with::<M>(c, F, |inst| match fmu_core::boundary::out(out) {
            Some(o) => {
                let mut b = false;
                let s = boolean_status(inst, kind, &mut b);
                if s == Status::Ok {
                    *o = b as Fmi2Boolean;
                }
                s
            }
            None => null_arg(inst, F, "value"),
        })
    }
}
