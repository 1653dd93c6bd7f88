//! Model Exchange instances of the raw ABIs ([`crate::raw::Api`], [`crate::raw3::Api3`]) for the
//! tests that drive them (tests/rust/model_exchange*.rs): the states a test drives an instance
//! into, the table's column of each version for them, and (FMI 3.0) one call of each function
//! with valid arguments. Like [`crate::raw3`], the helpers hand instance pointers to
//! the FMU unchecked on purpose.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::c_int;

use fmu_core::{FmiState, Function, Interface, states::Version};

use crate::description;
use crate::raw::{self, Api, Comp};
use crate::raw3::{Api3, Inst, Log3, OK, Vr};

/// The states of the Model Exchange state machine (the same five in both versions) a test drives
/// an instance into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Me {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
}

impl Me {
    pub const ALL: [Me; 5] = [
        Me::Instantiated,
        Me::InitializationMode,
        Me::EventMode,
        Me::ContinuousTimeMode,
        Me::Terminated,
    ];

    pub fn of(s: FmiState) -> Me {
        match s {
            FmiState::Instantiated => Me::Instantiated,
            FmiState::InitializationMode => Me::InitializationMode,
            FmiState::EventMode => Me::EventMode,
            FmiState::ContinuousTimeMode => Me::ContinuousTimeMode,
            FmiState::Terminated => Me::Terminated,
            other => unreachable!("{other:?} is no state of a Model Exchange instance"),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Me::Instantiated => "Instantiated",
            Me::InitializationMode => "InitializationMode",
            Me::EventMode => "EventMode",
            Me::ContinuousTimeMode => "ContinuousTimeMode",
            Me::Terminated => "Terminated",
        }
    }
}

/// The states of a Model Exchange instance of version `v` in which the table allows `f`.
pub fn allowed(v: Version, f: Function) -> Vec<Me> {
    if f.interface() == Some(Interface::CoSimulation) {
        return vec![];
    }
    f.allowed_in(v)
        .iter()
        .filter(|s| Interface::ModelExchange.has(**s))
        .map(|s| Me::of(*s))
        .collect()
}

/// The number of continuous states of `id`.
pub fn nx(id: &str) -> usize {
    description(id)
        .model_structure
        .derivatives
        .as_ref()
        .map_or(0, |d| d.unknowns.len())
}

/// A fresh FMI 2.0 Model Exchange instance of the FMU of `api` driven legally into `st`.
pub fn me2_in(api: &Api, log: &raw::Log, st: Me) -> Comp {
    let cb = log.callbacks();
    let c = api.new_instance_of(0, c"me", &cb, false);
    assert!(!c.is_null(), "{:?}", log.take());
    if st >= Me::InitializationMode {
        api.enter_init(c);
    }
    if st >= Me::EventMode {
        assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    }
    if st >= Me::ContinuousTimeMode {
        assert_eq!(unsafe { (api.enter_continuous_time_mode)(c) }, OK);
    }
    if st >= Me::Terminated {
        assert_eq!(unsafe { (api.terminate)(c) }, OK);
    }
    log.take();
    c
}

/// A fresh FMI 3.0 Model Exchange instance of `api` driven legally into `st` (loggingOn =
/// true).
pub fn me3_in(api: &Api3, log: &Log3, st: Me) -> Inst {
    let c = api.new_me_instance(c"me3", log);
    assert!(!c.is_null(), "{:?}", log.take());
    if st >= Me::InitializationMode {
        assert_eq!(api.enter_init(c), OK);
    }
    if st >= Me::EventMode {
        assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    }
    if st >= Me::ContinuousTimeMode {
        assert_eq!(unsafe { (api.enter_continuous_time_mode)(c) }, OK);
    }
    if st >= Me::Terminated {
        assert_eq!(unsafe { (api.terminate)(c) }, OK);
    }
    log.take();
    c
}

pub fn update(api: &Api3, c: Inst) -> (c_int, [bool; 5], f64) {
    let mut flags = [true; 5];
    let mut next = f64::NAN;
    let [a, b, d, e, f] = &mut flags;
    let s = unsafe { (api.update_discrete_states)(c, a, b, d, e, f, &mut next) };
    (s, flags, next)
}

pub fn vector(api: &Api3, c: Inst, f: Function, n: usize) -> (c_int, Vec<f64>) {
    let mut x = vec![f64::NAN; n];
    let call = match f {
        Function::GetContinuousStates => api.get_continuous_states,
        Function::GetDerivatives => api.get_continuous_state_derivatives,
        Function::GetNominalsOfContinuousStates => api.get_nominals_of_continuous_states,
        _ => unreachable!("{f:?} does not read a vector"),
    };
    let s = unsafe { call(c, x.as_mut_ptr(), n) };
    (s, x)
}

pub fn count(api: &Api3, c: Inst, f: Function) -> (c_int, usize) {
    let mut n = usize::MAX;
    let call = match f {
        Function::GetNumberOfContinuousStates => api.get_number_of_continuous_states,
        _ => api.get_number_of_event_indicators,
    };
    let s = unsafe { call(c, &mut n) };
    (s, n)
}

/// A call of `f` with valid arguments for an FMU with `n` states; `input` a Float64 input.
pub fn call(api: &Api3, c: Inst, f: Function, input: Vr, n: usize) -> c_int {
    match f {
        Function::EnterInitializationMode => api.enter_init(c),
        Function::ExitInitializationMode => unsafe { (api.exit_initialization_mode)(c) },
        Function::Terminate => unsafe { (api.terminate)(c) },
        Function::GetReal => api.get(c, &[input]).0,
        Function::SetReal => api.set(c, &[input], &[0.0]),
        Function::DoStep => api.step(c, 0.0, 1e-3).0,
        Function::EnterEventMode => unsafe { (api.enter_event_mode)(c) },
        Function::NewDiscreteStates => update(api, c).0,
        Function::EnterContinuousTimeMode => unsafe { (api.enter_continuous_time_mode)(c) },
        Function::CompletedIntegratorStep => {
            let (mut e, mut t) = (true, true);
            unsafe { (api.completed_integrator_step)(c, true, &mut e, &mut t) }
        }
        Function::SetTime => unsafe { (api.set_time)(c, 0.0) },
        Function::SetContinuousStates => {
            let x = vec![0.1; n];
            unsafe { (api.set_continuous_states)(c, x.as_ptr(), n) }
        }
        Function::GetEventIndicators => unsafe {
            (api.get_event_indicators)(c, std::ptr::null_mut(), 0)
        },
        Function::GetContinuousStates
        | Function::GetDerivatives
        | Function::GetNominalsOfContinuousStates => vector(api, c, f, n).0,
        Function::GetNumberOfContinuousStates | Function::GetNumberOfEventIndicators => {
            count(api, c, f).0
        }
        Function::GetRealOutputDerivatives => unsafe {
            let mut v = 0.0;
            (api.get_output_derivatives)(c, &input, 1, &1, &mut v, 1)
        },
        other => unreachable!("{other:?} is not called here"),
    }
}

/// The functions [`call`] calls.
pub const CALLED: [Function; 19] = [
    Function::EnterInitializationMode,
    Function::ExitInitializationMode,
    Function::Terminate,
    Function::GetReal,
    Function::SetReal,
    Function::DoStep,
    Function::EnterEventMode,
    Function::NewDiscreteStates,
    Function::EnterContinuousTimeMode,
    Function::CompletedIntegratorStep,
    Function::SetTime,
    Function::SetContinuousStates,
    Function::GetEventIndicators,
    Function::GetContinuousStates,
    Function::GetDerivatives,
    Function::GetNominalsOfContinuousStates,
    Function::GetNumberOfContinuousStates,
    Function::GetNumberOfEventIndicators,
    Function::GetRealOutputDerivatives,
];
