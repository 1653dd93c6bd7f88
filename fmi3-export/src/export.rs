//! [`export_fmi3!`](crate::export_fmi3): the `#[no_mangle] extern "C"` symbols of FMI 3.0 for one model type.
//! Every function of `fmi3Functions.h` is exported: Co-Simulation and (for a model that has
//! them) Model Exchange and Scheduled Execution with its clock's interval over the shared
//! instance, the FMU-state functions of the core, and the rest (Co-Simulation's event mode,
//! the other clock functions, configuration mode, directional and adjoint derivatives) as
//! fmi3Error with the reason.

/// Emits all FMI 3.0 functions for one [`fmu_core::Model`] type. Invoke once, in the `cdylib`
/// crate of the FMU, beside `fmi2_export::export_fmi2!`: one library then serves both versions.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        mod __fmi3_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use std::ffi::{c_char, c_int, c_void};
            use $crate::exchange as me;
            use $crate::scheduled as se;
            use $crate::ffi::{self, Fmi3Bool, Fmi3Instance, Fmi3ValueReference, Instantiation};
            use $crate::fmu_core::boundary as core;
            use $crate::fmu_core::fmu_state;
            use $crate::fmu_core::logger::LogMessage3;
            use $crate::fmu_core::states::Function;
            type M = $model;
            type Vr = *const Fmi3ValueReference;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                ffi::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: Fmi3Instance,
                on: bool,
                n: usize,
                cats: *const *const c_char,
            ) -> c_int {
                unsafe { core::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: *const c_char,
                token: *const c_char,
                resource_path: *const c_char,
                _visible: bool,
                logging_on: bool,
                env: *mut c_void,
                logger: Option<LogMessage3>,
            ) -> Fmi3Instance {
                let a = Instantiation { name, token, resource_path, logging_on, env, logger };
                unsafe { ffi::instantiate_model_exchange::<M>(a) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: *const c_char,
                token: *const c_char,
                resource_path: *const c_char,
                _visible: bool,
                logging_on: bool,
                event_mode_used: bool,
                _early_return_allowed: bool,
                _required: Vr,
                n_required: usize,
                env: *mut c_void,
                logger: Option<LogMessage3>,
                _intermediate_update: *const c_void,
            ) -> Fmi3Instance {
                let a = Instantiation { name, token, resource_path, logging_on, env, logger };
                unsafe { ffi::instantiate_co_simulation::<M>(a, event_mode_used, n_required) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: *const c_char,
                token: *const c_char,
                resource_path: *const c_char,
                _visible: bool,
                logging_on: bool,
                env: *mut c_void,
                logger: Option<LogMessage3>,
                _clock_update: *const c_void,
                _lock: *const c_void,
                _unlock: *const c_void,
            ) -> Fmi3Instance {
                let a = Instantiation { name, token, resource_path, logging_on, env, logger };
                unsafe { ffi::instantiate_scheduled_execution::<M>(a) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
                unsafe { core::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: Fmi3Instance,
                tol_defined: bool,
                tol: f64,
                start: f64,
                stop_defined: bool,
                stop: f64,
            ) -> c_int {
                unsafe {
                    ffi::enter_initialization_mode::<M>(c, tol_defined, tol, start, stop_defined, stop)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> c_int {
                unsafe { core::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> c_int {
                unsafe { core::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> c_int {
                unsafe { core::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(c: Fmi3Instance, vr: Vr, nvr: usize, v: *mut f64, nv: usize) -> c_int {
                unsafe { ffi::get::<M, f64>(c, vr, nvr, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(c: Fmi3Instance, vr: Vr, nvr: usize, v: *mut i32, nv: usize) -> c_int {
                unsafe { ffi::get::<M, i32>(c, vr, nvr, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(c: Fmi3Instance, vr: Vr, nvr: usize, v: *mut bool, nv: usize) -> c_int {
                unsafe { ffi::get::<M, Fmi3Bool>(c, vr, nvr, v as *mut Fmi3Bool, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(c: Fmi3Instance, vr: Vr, nvr: usize, v: *mut *const c_char, nv: usize) -> c_int {
                unsafe { ffi::get_string::<M>(c, vr, nvr, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(c: Fmi3Instance, vr: Vr, nvr: usize, v: *const f64, nv: usize) -> c_int {
                unsafe { ffi::set::<M, f64>(c, vr, nvr, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(c: Fmi3Instance, vr: Vr, nvr: usize, v: *const i32, nv: usize) -> c_int {
                unsafe { ffi::set::<M, i32>(c, vr, nvr, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(c: Fmi3Instance, vr: Vr, nvr: usize, v: *const bool, nv: usize) -> c_int {
                unsafe { ffi::set::<M, Fmi3Bool>(c, vr, nvr, v as *const Fmi3Bool, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(c: Fmi3Instance, vr: Vr, nvr: usize, v: *const *const c_char, nv: usize) -> c_int {
                unsafe { ffi::set_string::<M>(c, vr, nvr, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut f32, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetFloat32", Function::GetReal, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const f32, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetFloat32", Function::SetReal, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut i8, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetInt8", Function::GetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const i8, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetInt8", Function::SetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut u8, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetUInt8", Function::GetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const u8, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetUInt8", Function::SetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut i16, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetInt16", Function::GetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const i16, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetInt16", Function::SetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut u16, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetUInt16", Function::GetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const u16, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetUInt16", Function::SetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut u32, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetUInt32", Function::GetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const u32, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetUInt32", Function::SetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut i64, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetInt64", Function::GetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const i64, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetInt64", Function::SetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *mut u64, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetUInt64", Function::GetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(c: Fmi3Instance, _vr: Vr, nvr: usize, _v: *const u64, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetUInt64", Function::SetInteger, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(c: Fmi3Instance, _vr: Vr, nvr: usize, _sizes: *mut usize, _v: *mut *const u8, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3GetBinary", Function::GetString, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(c: Fmi3Instance, _vr: Vr, nvr: usize, _sizes: *const usize, _v: *const *const u8, _nv: usize) -> c_int {
                unsafe { ffi::no_such_type::<M>(c, "fmi3SetBinary", Function::SetString, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, s: *mut *mut c_void) -> c_int {
                unsafe { fmu_state::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, s: *mut c_void) -> c_int {
                unsafe { fmu_state::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, s: *mut *mut c_void) -> c_int {
                unsafe { fmu_state::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: Fmi3Instance, s: *mut c_void, size: *mut usize) -> c_int {
                unsafe { fmu_state::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(c: Fmi3Instance, s: *mut c_void, out: *mut u8, size: usize) -> c_int {
                unsafe { fmu_state::serialize_fmu_state::<M>(c, s, out as *mut c_char, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(c: Fmi3Instance, data: *const u8, size: usize, s: *mut *mut c_void) -> c_int {
                unsafe { fmu_state::deserialize_fmu_state::<M>(c, data as *const c_char, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: Fmi3Instance,
                t: f64,
                h: f64,
                no_set_prior: bool,
                event_handling_needed: *mut bool,
                terminate: *mut bool,
                early_return: *mut bool,
                last_successful_time: *mut f64,
            ) -> c_int {
                unsafe {
                    ffi::do_step::<M>(c, t, h, no_set_prior, event_handling_needed, terminate, early_return, last_successful_time)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: Fmi3Instance) -> c_int {
                unsafe { me::enter_event_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(c: Fmi3Instance, _vr: Vr, _n: usize, _v: *mut bool) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3GetClock", se::ClockCall::GetClock) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(c: Fmi3Instance, _vr: Vr, _n: usize, _v: *const bool) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3SetClock", se::ClockCall::SetClock) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(c: Fmi3Instance, _vr: Fmi3ValueReference, _n: *mut usize) -> c_int {
                unsafe { ffi::unsupported::<M>(c, "fmi3GetNumberOfVariableDependencies", "not provided (providesPerElementDependencies = false): the ModelStructure of modelDescription.xml lists every dependency") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(c: Fmi3Instance, _dep: Fmi3ValueReference, _ei: *mut usize, _ind: *mut Fmi3ValueReference, _eii: *mut usize, _kinds: *mut c_int, _n: usize) -> c_int {
                unsafe { ffi::unsupported::<M>(c, "fmi3GetVariableDependencies", "not provided (providesPerElementDependencies = false): the ModelStructure of modelDescription.xml lists every dependency") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(c: Fmi3Instance, _u: Vr, _nu: usize, _k: Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize) -> c_int {
                unsafe { ffi::unsupported::<M>(c, "fmi3GetDirectionalDerivative", "not provided (providesDirectionalDerivatives = false)") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(c: Fmi3Instance, _u: Vr, _nu: usize, _k: Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize) -> c_int {
                unsafe { ffi::unsupported::<M>(c, "fmi3GetAdjointDerivative", "not provided (providesAdjointDerivatives = false)") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: Fmi3Instance) -> c_int {
                unsafe { ffi::unsupported::<M>(c, "fmi3EnterConfigurationMode", "this FMU has no structural parameters") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: Fmi3Instance) -> c_int {
                unsafe { ffi::unsupported::<M>(c, "fmi3ExitConfigurationMode", "this FMU has no structural parameters") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(c: Fmi3Instance, _vr: Vr, _n: usize, _i: *mut f64, _q: *mut c_int) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3GetIntervalDecimal", se::ClockCall::GetInterval) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(c: Fmi3Instance, _vr: Vr, _n: usize, _counters: *mut u64, _r: *mut u64, _q: *mut c_int) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3GetIntervalFraction", se::ClockCall::GetInterval) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(c: Fmi3Instance, _vr: Vr, _n: usize, _s: *mut f64) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3GetShiftDecimal", se::ClockCall::GetShift) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(c: Fmi3Instance, _vr: Vr, _n: usize, _counters: *mut u64, _r: *mut u64) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3GetShiftFraction", se::ClockCall::GetShift) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(c: Fmi3Instance, vr: Vr, n: usize, intervals: *const f64) -> c_int {
                unsafe { se::set_interval_decimal::<M>(c, vr, n, intervals) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(c: Fmi3Instance, _vr: Vr, _n: usize, _counters: *const u64, _r: *const u64) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3SetIntervalFraction", se::ClockCall::SetIntervalFraction) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(c: Fmi3Instance, _vr: Vr, _n: usize, _s: *const f64) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3SetShiftDecimal", se::ClockCall::SetShift) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(c: Fmi3Instance, _vr: Vr, _n: usize, _counters: *const u64, _r: *const u64) -> c_int {
                unsafe { se::clock_refusal::<M>(c, "fmi3SetShiftFraction", se::ClockCall::SetShift) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: Fmi3Instance) -> c_int {
                unsafe { ffi::unsupported::<M>(c, "fmi3EvaluateDiscreteStates", "not provided (providesEvaluateDiscreteStates = false)") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(c: Fmi3Instance, update: *mut bool, terminate: *mut bool, nominals: *mut bool, values: *mut bool, next_defined: *mut bool, next: *mut f64) -> c_int {
                unsafe { me::update_discrete_states::<M>(c, update, terminate, nominals, values, next_defined, next) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: Fmi3Instance) -> c_int {
                unsafe { me::enter_continuous_time_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(c: Fmi3Instance, no_prior: bool, enter: *mut bool, term: *mut bool) -> c_int {
                unsafe { me::completed_integrator_step::<M>(c, no_prior, enter, term) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: Fmi3Instance, t: f64) -> c_int {
                unsafe { me::set_time::<M>(c, t) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(c: Fmi3Instance, x: *const f64, n: usize) -> c_int {
                unsafe { me::set_continuous_states::<M>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: Fmi3Instance, dx: *mut f64, n: usize) -> c_int {
                unsafe { me::get_derivatives::<M>(c, dx, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(c: Fmi3Instance, z: *mut f64, n: usize) -> c_int {
                unsafe { me::get_event_indicators::<M>(c, z, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(c: Fmi3Instance, x: *mut f64, n: usize) -> c_int {
                unsafe { me::get_continuous_states::<M>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: Fmi3Instance, x: *mut f64, n: usize) -> c_int {
                unsafe { me::get_nominals::<M>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: Fmi3Instance, n: *mut usize) -> c_int {
                unsafe { me::get_number_of::<M>(c, Function::GetNumberOfEventIndicators, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: Fmi3Instance, n: *mut usize) -> c_int {
                unsafe { me::get_number_of::<M>(c, Function::GetNumberOfContinuousStates, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> c_int {
                unsafe { me::co_simulation_only::<M>(c, "fmi3EnterStepMode", "not needed: without event mode the instance is in Step Mode from fmi3ExitInitializationMode on") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(c: Fmi3Instance, _vr: Vr, _n: usize, _o: *const i32, _v: *mut f64, _nv: usize) -> c_int {
                unsafe { me::co_simulation_only::<M>(c, "fmi3GetOutputDerivatives", "not provided (maxOutputDerivativeOrder = 0)") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(c: Fmi3Instance, clock: Fmi3ValueReference, t: f64) -> c_int {
                unsafe { se::activate_model_partition::<M>(c, clock, t) }
            }
        }
    };
}
