//! The C boundary of FMI 3.0: generic bodies of the `fmi3*` functions over the same
//! [`Instance`] the FMI 2.0 functions drive (created with [`Version::Fmi3`], so messages name
//! FMI 3.0 functions and the FMI 3.0 column of the state table applies), and [`crate::export_fmi3!`]
//! that emits them. The FMU-state functions have the same shape in both versions and are the
//! core's; the Model Exchange ones are in [`crate::exchange`].
//!
//! # Safety
//! Each function takes the arguments the FMI 3.0 standard defines for its `fmi3*` namesake: an
//! instance returned by this model's fmi3InstantiateCoSimulation or
//! fmi3InstantiateModelExchange and arrays of the stated
//! lengths. NULL arrays of non-zero length are refused. Every body runs inside the panic
//! barrier of the core.

#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmu_core::access::CValue;
use fmu_core::boundary::{cstr, into_component, null_arg, out, slice, slice_mut, with, with_named};
use fmu_core::logger::{LogMessage3, LogSink, Logger};
use fmu_core::states::{FmiState, Function, Interface, Version};
use fmu_core::{Instance, Model, Status};
use fmu_decl::{Kind, Value};

use crate::description::{model_description_xml, time_reference};

pub type Fmi3Instance = *mut c_void;
pub type Fmi3ValueReference = u32;

/// fmi3Boolean (a C `bool`) as a byte, so that a byte other than 0 or 1 is refused rather than
/// read as a Rust `bool`.
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Fmi3Bool(pub u8);

impl CValue for Fmi3Bool {
    const KIND: Kind = Kind::Boolean;
    const GET: Function = Function::GetBoolean;
    const SET: Function = Function::SetBoolean;
    fn from_value(v: Value<'_>) -> Self {
        Fmi3Bool(matches!(v, Value::Boolean(true)) as u8)
    }
    fn to_value(self) -> Result<Value<'static>, String> {
        match self.0 {
            0 => Ok(Value::Boolean(false)),
            1 => Ok(Value::Boolean(true)),
            b => Err(format!("{b} is neither true (1) nor false (0)")),
        }
    }
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// fmi3InstantiateModelExchange or fmi3InstantiateScheduledExecution of a model without that
/// interface: refused. The reason goes to `logger` if the importer gave one and `logging_on`.
pub unsafe fn instantiate_other<M: Model>(
    interface: &str,
    name: *const c_char,
    logging_on: bool,
    env: *mut c_void,
    logger: Option<LogMessage3>,
) -> Fmi3Instance {
    let body = || {
        let shown = unsafe { cstr(name) }.unwrap_or("");
        let offered: Vec<Interface> = [
            (M::MODEL_EXCHANGE, Interface::ModelExchange),
            (true, Interface::CoSimulation),
            (M::SCHEDULED_EXECUTION, Interface::ScheduledExecution),
        ]
        .into_iter()
        .filter_map(|(has, i)| has.then_some(i))
        .collect();
        let names: Vec<&str> = offered.iter().map(|i| i.name()).collect();
        let calls: Vec<String> = names
            .iter()
            .map(|i| format!("fmi3Instantiate{}", i.replace([' ', '-'], "")))
            .collect();
        let (last, rest) = names.split_last().expect("Co-Simulation is always offered");
        let offered = match rest {
            [] => last.to_string(),
            _ => format!("{} and {last}", rest.join(", ")),
        };
        let msg = format!(
            "fmi3Instantiate{interface}: {} provides {offered} only (use {})",
            M::info().model_identifier,
            calls.join(" or ")
        );
        if let Some(logger) = logger {
            let sink = LogSink::C3 { logger, env };
            Logger::new(Version::Fmi3, sink, shown, logging_on).log(Status::Error, &msg);
        }
    };
    let _ = catch_unwind(AssertUnwindSafe(body));
    std::ptr::null_mut()
}

/// The arguments fmi3InstantiateModelExchange and fmi3InstantiateCoSimulation share.
pub struct Instantiation {
    pub name: *const c_char,
    pub token: *const c_char,
    pub resource_path: *const c_char,
    pub logging_on: bool,
    pub env: *mut c_void,
    pub logger: Option<LogMessage3>,
}

/// An instance of `interface` for the importer's arguments, or NULL with the reason logged:
/// `refusal` is what the interface's own arguments ask that this FMU cannot give.
unsafe fn instantiate<M: Model>(
    interface: Interface,
    a: Instantiation,
    refusal: Option<String>,
) -> Fmi3Instance {
    let f = match interface {
        Interface::CoSimulation => "fmi3InstantiateCoSimulation",
        Interface::ModelExchange => "fmi3InstantiateModelExchange",
        Interface::ScheduledExecution => "fmi3InstantiateScheduledExecution",
    };
    let body = || -> Fmi3Instance {
        let shown = unsafe { cstr(a.name) }.unwrap_or("");
        let sink = match a.logger {
            Some(logger) => LogSink::C3 { logger, env: a.env },
            // FMI 3.0 allows no logger: messages then go nowhere.
            None => LogSink::Rust(Box::new(|_, _, _| {})),
        };
        let mut log = Logger::new(Version::Fmi3, sink, shown, a.logging_on);
        let mut refuse = |msg: String| {
            log.log(Status::Error, &format!("{f}: {msg}"));
            std::ptr::null_mut()
        };
        if a.name.is_null() || shown.trim().is_empty() {
            return refuse(
                "instanceName is NULL, not UTF-8, or has no character other than white space"
                    .into(),
            );
        }
        if let Some(why) = refusal {
            return refuse(why);
        }
        let expected = match fmu_core::declaration::cached_token::<M>(Version::Fmi3, || {
            model_description_xml::<M>().map(|(_, t)| t)
        }) {
            Ok(t) => t,
            Err(e) => return refuse(format!("internal: cannot build the model description: {e}")),
        };
        match unsafe { cstr(a.token) } {
            Some(t) if t == expected => {}
            Some(t) => {
                return refuse(format!(
                    "instantiationToken {t} does not match this binary's {expected}: the modelDescription.xml comes from another build, version or FMI version of {}",
                    M::info().model_identifier
                ));
            }
            None => return refuse("instantiationToken is NULL or not UTF-8".into()),
        }
        let mut inst = Instance::<M>::new_for(Version::Fmi3, interface, log, expected);
        // FMI 3.0 section 2.3.1: resourcePath is the absolute file path of the resources
        // folder, with a trailing separator; NULL if the importer has none.
        if !M::info().resources.is_empty() {
            match unsafe { cstr(a.resource_path) } {
                Some(p) if !p.is_empty() => {
                    inst.event(&format!("resource location {p}"));
                    inst.set_resources(Some(std::path::PathBuf::from(p)));
                }
                _ => inst.event(
                    "no resource location (resourcePath) given: files of resources/ are not found",
                ),
            }
        }
        into_component(inst)
    };
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(std::ptr::null_mut())
}

pub unsafe fn instantiate_co_simulation<M: Model>(
    a: Instantiation,
    event_mode_used: bool,
    n_required_intermediate: usize,
) -> Fmi3Instance {
    let refusal = if event_mode_used {
        Some("eventModeUsed = true, but this FMU has no event mode (hasEventMode = false)".into())
    } else if n_required_intermediate > 0 {
        Some(format!(
            "{n_required_intermediate} requiredIntermediateVariables, but this FMU provides no intermediate update"
        ))
    } else {
        None
    };
    unsafe { instantiate::<M>(Interface::CoSimulation, a, refusal) }
}

pub unsafe fn instantiate_model_exchange<M: Model>(a: Instantiation) -> Fmi3Instance {
    if !M::MODEL_EXCHANGE {
        return unsafe {
            instantiate_other::<M>("ModelExchange", a.name, a.logging_on, a.env, a.logger)
        };
    }
    unsafe { instantiate::<M>(Interface::ModelExchange, a, None) }
}

/// fmi3InstantiateScheduledExecution. The importer's clockUpdate, lockPreemption and
/// unlockPreemption callbacks are not needed: the FMU has no output or countdown clock to
/// announce, and its one model partition shares no data with another partition that could
/// preempt it (FMI 3.0 section 5.1, preemption support).
pub unsafe fn instantiate_scheduled_execution<M: Model>(a: Instantiation) -> Fmi3Instance {
    if !M::SCHEDULED_EXECUTION {
        return unsafe {
            instantiate_other::<M>("ScheduledExecution", a.name, a.logging_on, a.env, a.logger)
        };
    }
    unsafe { instantiate::<M>(Interface::ScheduledExecution, a, None) }
}

pub unsafe fn enter_initialization_mode<M: Model>(
    c: Fmi3Instance,
    tolerance_defined: bool,
    tolerance: f64,
    start: f64,
    stop_defined: bool,
    stop: f64,
) -> c_int {
    unsafe {
        with::<M>(c, Function::EnterInitializationMode, |inst| {
            inst.enter_initialization_mode_with(
                tolerance_defined.then_some(tolerance),
                start,
                stop_defined.then_some(stop),
            )
        })
    }
}

/// fmi3DoStep: the step of FMI 2.0 and its outcome in the output arguments (this FMU never
/// needs event handling and never returns early).
pub unsafe fn do_step<M: Model>(
    c: Fmi3Instance,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    const F: Function = Function::DoStep;
    unsafe {
        with::<M>(c, F, |inst| {
            let (Some(event), Some(stop), Some(early), Some(last)) = (
                out(event_handling_needed),
                out(terminate_simulation),
                out(early_return),
                out(last_successful_time),
            ) else {
                return null_arg(
                    inst,
                    F,
                    "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime",
                );
            };
            let s = inst.do_step(t, h);
            *event = false;
            *early = false;
            *stop = inst.terminated();
            *last = inst.last_successful_time();
            s
        })
    }
}

/// Checks the argument counts of a get or set: nValues must equal nValueReferences (every
/// variable is a scalar).
fn counts<M: Model>(
    inst: &mut Instance<M>,
    f: Function,
    nvr: usize,
    nv: usize,
) -> Result<(), Status> {
    if nvr == nv {
        return Ok(());
    }
    let name = inst.name(f);
    Err(inst.fail(
        Status::Error,
        name,
        &format!("nValues = {nv} differs from nValueReferences = {nvr} (this FMU has scalar variables only)"),
    ))
}

/// fmi3GetFloat64, fmi3GetInt32, fmi3GetBoolean. Float64 includes the independent variable
/// `time`, which is read from the instance.
pub unsafe fn get<M: Model, T: CValue>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut T,
    nv: usize,
) -> c_int {
    unsafe {
        with::<M>(c, T::GET, |inst| {
            if let Err(s) = counts(inst, T::GET, nvr, nv) {
                return s;
            }
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(values, nv)) else {
                return null_arg(inst, T::GET, "valueReferences or values");
            };
            let time = time_reference(inst.variable_count());
            if T::KIND != Kind::Real || !vrs.contains(&time) {
                return inst.get(vrs, out);
            }
            if inst.state() == FmiState::Instantiated {
                // The independent variable has no start value (FMI 3.0 section 2.4.7).
                let why = inst.no_start_value("time");
                return inst.fail(Status::Error, inst.name(T::GET), &why);
            }
            // A request that includes `time`: the declared variables first, then the time.
            let others: Vec<u32> = vrs.iter().copied().filter(|&v| v != time).collect();
            let mut read = vec![T::from_value(Value::Real(0.0)); others.len()];
            let s = inst.get(&others, &mut read);
            if s > Status::Warning {
                return s;
            }
            let now = T::from_value(Value::Real(inst.current_time()));
            let mut rest = read.into_iter();
            for (o, &v) in out.iter_mut().zip(vrs) {
                *o = if v == time {
                    now
                } else {
                    rest.next().expect("one value per reference")
                };
            }
            s
        })
    }
}

/// fmi3SetFloat64, fmi3SetInt32, fmi3SetBoolean; all or nothing.
pub unsafe fn set<M: Model, T: CValue>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const T,
    nv: usize,
) -> c_int {
    unsafe {
        with::<M>(c, T::SET, |inst| {
            if let Err(s) = counts(inst, T::SET, nvr, nv) {
                return s;
            }
            let (Some(vrs), Some(vals)) = (slice(vr, nvr), slice(values, nv)) else {
                return null_arg(inst, T::SET, "valueReferences or values");
            };
            let time = time_reference(inst.variable_count());
            if T::KIND == Kind::Real && vrs.contains(&time) {
                if let Err(s) = inst.require(T::SET) {
                    return s;
                }
                let name = inst.name(T::SET);
                return inst.fail(
                    Status::Error,
                    name,
                    &format!("value reference {time} is `time`, the independent variable: it cannot be set"),
                );
            }
            inst.set(vrs, vals)
        })
    }
}

/// fmi3GetString: the strings stay valid until the next fmi3GetString of the instance.
pub unsafe fn get_string<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut *const c_char,
    nv: usize,
) -> c_int {
    const F: Function = Function::GetString;
    unsafe {
        with::<M>(c, F, |inst| {
            if let Err(s) = counts(inst, F, nvr, nv) {
                return s;
            }
            match (slice(vr, nvr), slice_mut(values, nv)) {
                (Some(vr), Some(out)) => inst.get_strings(vr, out),
                _ => null_arg(inst, F, "valueReferences or values"),
            }
        })
    }
}

/// fmi3SetString: the FMU copies the strings.
pub unsafe fn set_string<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const *const c_char,
    nv: usize,
) -> c_int {
    const F: Function = Function::SetString;
    unsafe {
        with::<M>(c, F, |inst| {
            if let Err(s) = counts(inst, F, nvr, nv) {
                return s;
            }
            match (slice(vr, nvr), slice(values, nv)) {
                (Some(vr), Some(ptrs)) => {
                    let texts: Vec<Option<&str>> = ptrs.iter().map(|&p| cstr(p)).collect();
                    inst.set_strings(vr, &texts)
                }
                _ => null_arg(inst, F, "valueReferences or values"),
            }
        })
    }
}

/// A getter or setter of a type this FMU has no variable of (Float32, Int8 to UInt64 but
/// Int32, Binary): allowed where its type's functions are, OK for zero references, and an error
/// naming the type for any reference.
pub unsafe fn no_such_type<M: Model>(
    c: Fmi3Instance,
    name: &'static str,
    like: Function,
    nvr: usize,
) -> c_int {
    unsafe {
        with_named::<M>(
            c,
            |_| name,
            |inst| {
                if let Err(s) = inst.require_in(like.allowed_in(Version::Fmi3), name) {
                    return s;
                }
                if nvr == 0 {
                    return Status::Ok;
                }
                inst.fail(
                Status::Error,
                name,
                "this FMU has no variable of this type (its variables are Float64, Int32, Boolean and String)",
            )
            },
        )
    }
}

/// A function this FMU does not provide: fmi3Error with the reason, in any state.
pub unsafe fn unsupported<M: Model>(c: Fmi3Instance, name: &'static str, why: &str) -> c_int {
    unsafe { with_named::<M>(c, |_| name, |inst| not_provided(inst, name, why)) }
}

/// The refusal of a function `name` this instance does not provide: Error with `why` (in Fatal,
/// the reason that only fmi3FreeInstance goes on).
pub fn not_provided<M: Model>(inst: &mut Instance<M>, name: &str, why: &str) -> Status {
    if inst.state() == FmiState::Fatal {
        return inst.require_in(&[], name).err().unwrap_or(Status::Error);
    }
    inst.fail(Status::Error, name, why)
}
