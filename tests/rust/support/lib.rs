//! Helpers for the tests over the built `.fmu` files (`scripts/build-fmus` makes them; set
//! WMR_FMU_DIR to test another folder).

use std::io::Read;
use std::path::PathBuf;

use model_description::ModelDescription;

/// A table of one library's C functions: `c_api! { Name, id_field; field: "symbol" => fn(..) -> ..; }`
/// defines `Name` with every function pointer resolved once at `Name::load(path, id)` (so it
/// can be shared by threads) and `id_field`, the GUID or instantiation token the instances are
/// created with.
macro_rules! c_api {
    ($api:ident, $id:ident; $($field:ident : $name:literal => fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        pub struct $api {
            _lib: libloading::Library,
            pub $id: std::ffi::CString,
            $(pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
        }
        impl $api {
            pub fn load(path: &std::path::Path, id: &str) -> Self {
                let lib = unsafe { libloading::Library::new(path) }.unwrap();
                $(let $field = *unsafe { lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>($name.as_bytes()) }.unwrap_or_else(|e| panic!("{}: {e}", $name));)*
                Self { _lib: lib, $id: std::ffi::CString::new(id).unwrap(), $($field,)* }
            }
        }
    };
}

pub mod abi;
pub mod me;
pub mod raw3;

/// The model identifiers of the built FMUs.
pub const IDS: [&str; 5] = [
    "wmr_plant",
    "wmr_controller",
    "wmr_sensor",
    "wmr_reference",
    "wmr_baseline",
];

pub fn fmu_path(id: &str) -> PathBuf {
    let dir = std::env::var_os("WMR_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu"));
    let p = dir.join(format!("{id}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run scripts/build-fmus first",
        p.display()
    );
    p
}

/// The FMUs of `system`'s components, opened for the project's Rust master.
pub fn fmus_of(system: &wmr_system::System) -> Vec<wmr_cosim::Fmu> {
    system
        .components
        .iter()
        .map(|c| wmr_cosim::Fmu::open(&fmu_path(&c.fmu)).unwrap())
        .collect()
}

/// The model description inside a `.fmu`, read with this project's own reader (once per
/// process and FMU: the controller's has 2079 variables, and the tests ask for it often).
pub fn description(id: &str) -> ModelDescription {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static READ: OnceLock<Mutex<HashMap<PathBuf, ModelDescription>>> = OnceLock::new();
    let read = READ.get_or_init(Default::default);
    let path = fmu_path(id);
    if let Some(md) = read.lock().unwrap().get(&path) {
        return md.clone();
    }
    let md = ModelDescription::from_xml(&model_description::xml_in_fmu(&path).unwrap()).unwrap();
    read.lock().unwrap().insert(path, md.clone());
    md
}

/// Value reference of the variable `name`.
pub fn vr(md: &ModelDescription, name: &str) -> u32 {
    md.variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .1
        .value_reference
}

/// The value references of every Real output of `id`, in model-variable order.
pub fn real_outputs(id: &str) -> Vec<u32> {
    description(id)
        .model_variables
        .variables
        .iter()
        .filter(|v| {
            v.causality == "output" && matches!(v.kind, model_description::VariableKind::Real(_))
        })
        .map(|v| v.value_reference)
        .collect()
}

/// A Real variable of FMU `id` that a test sets: its first Real input, or for an FMU without
/// inputs (the reference robot) its first Real parameter; and whether it is an input (settable
/// in every state that sets inputs).
pub fn settable_real(id: &str) -> (u32, bool) {
    let md = description(id);
    let reals = || {
        md.model_variables
            .variables
            .iter()
            .filter(|v| matches!(v.kind, model_description::VariableKind::Real(_)))
    };
    let input = reals().find(|v| v.causality == "input");
    let v = input
        .or_else(|| reals().find(|v| v.causality == "parameter"))
        .unwrap_or_else(|| panic!("{id} has no Real input or parameter"));
    (v.value_reference, input.is_some())
}

/// Extracts the shared library of a `.fmu` into a fresh folder and returns the folder and the
/// library's path.
pub fn extract_library(id: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!(
        "wmr-fmu-test-{id}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu_path(id)).unwrap()).unwrap();
    let mut so = Vec::new();
    zip.by_name(&format!("binaries/linux64/{id}.so"))
        .unwrap()
        .read_to_end(&mut so)
        .unwrap();
    let lib = dir.join(format!("{id}.so"));
    std::fs::write(&lib, so).unwrap();
    (dir, lib)
}

/// The raw FMI 2.0 C ABI of one shared library: every function pointer resolved once, so an
/// `Api` can be shared by threads.
///
/// The helpers hand component pointers to the FMU unchecked on purpose: checking whatever
/// pointer it gets is the FMU's job, and these tests exist to prove it does.
#[allow(clippy::not_unsafe_ptr_arg_deref)]
pub mod raw {
    use std::ffi::{CStr, c_char, c_int, c_uint, c_void};
    use std::sync::Mutex;

    pub type Comp = *mut c_void;
    pub type State = *mut c_void;
    pub type Vr = c_uint;
    pub type Logger =
        unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

    pub const OK: c_int = 0;
    pub const WARNING: c_int = 1;
    pub const DISCARD: c_int = 2;
    pub const ERROR: c_int = 3;
    pub const FATAL: c_int = 4;

    #[repr(C)]
    pub struct Callbacks {
        pub logger: Option<Logger>,
        pub alloc: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
        pub free: Option<unsafe extern "C" fn(*mut c_void)>,
        pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
        pub env: *mut c_void,
    }

    /// Log lines "<status>: <message>" recorded by [`Log::callbacks`]'s logger.
    #[derive(Default)]
    pub struct Log(pub Mutex<Vec<String>>);

    impl Log {
        /// Callbacks whose logger appends to this log (keep the `Log` alive and pinned while an
        /// instance made with them lives).
        pub fn callbacks(&self) -> Callbacks {
            Callbacks {
                logger: Some(logger()),
                alloc: None,
                free: None,
                step_finished: None,
                env: self as *const Log as *mut c_void,
            }
        }
        pub fn take(&self) -> Vec<String> {
            std::mem::take(&mut *self.0.lock().unwrap())
        }
    }

    /// The FMU always calls `logger(env, name, status, category, "%s", message)`. Stable Rust
    /// cannot define a C-variadic function, so this one takes the single variadic argument as a
    /// sixth fixed argument, which the x86-64 System V ABI passes in the same register (the
    /// FMUs are linux64-only).
    unsafe extern "C" fn logger_fixed(
        env: *mut c_void,
        _name: *const c_char,
        status: c_int,
        _cat: *const c_char,
        fmt: *const c_char,
        msg: *const c_char,
    ) {
        let fmt = unsafe { CStr::from_ptr(fmt) }
            .to_string_lossy()
            .into_owned();
        assert_eq!(fmt, "%s", "the FMU must never pass a message as the format");
        let msg = unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned();
        if !env.is_null() {
            let log = unsafe { &*(env as *const Log) };
            log.0.lock().unwrap().push(format!("{status}: {msg}"));
        }
    }

    pub fn logger() -> Logger {
        type Fixed = unsafe extern "C" fn(
            *mut c_void,
            *const c_char,
            c_int,
            *const c_char,
            *const c_char,
            *const c_char,
        );
        unsafe { std::mem::transmute::<Fixed, Logger>(logger_fixed) }
    }

    c_api! { Api, guid;
        get_types_platform: "fmi2GetTypesPlatform" => fn() -> *const c_char;
        get_version: "fmi2GetVersion" => fn() -> *const c_char;
        set_debug_logging: "fmi2SetDebugLogging" => fn(Comp, c_int, usize, *const *const c_char) -> c_int;
        instantiate: "fmi2Instantiate" => fn(*const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int) -> Comp;
        free_instance: "fmi2FreeInstance" => fn(Comp);
        setup_experiment: "fmi2SetupExperiment" => fn(Comp, c_int, f64, f64, c_int, f64) -> c_int;
        enter_initialization_mode: "fmi2EnterInitializationMode" => fn(Comp) -> c_int;
        exit_initialization_mode: "fmi2ExitInitializationMode" => fn(Comp) -> c_int;
        terminate: "fmi2Terminate" => fn(Comp) -> c_int;
        reset: "fmi2Reset" => fn(Comp) -> c_int;
        get_real: "fmi2GetReal" => fn(Comp, *const Vr, usize, *mut f64) -> c_int;
        get_integer: "fmi2GetInteger" => fn(Comp, *const Vr, usize, *mut c_int) -> c_int;
        get_boolean: "fmi2GetBoolean" => fn(Comp, *const Vr, usize, *mut c_int) -> c_int;
        get_string: "fmi2GetString" => fn(Comp, *const Vr, usize, *mut *const c_char) -> c_int;
        set_real: "fmi2SetReal" => fn(Comp, *const Vr, usize, *const f64) -> c_int;
        set_integer: "fmi2SetInteger" => fn(Comp, *const Vr, usize, *const c_int) -> c_int;
        set_boolean: "fmi2SetBoolean" => fn(Comp, *const Vr, usize, *const c_int) -> c_int;
        set_string: "fmi2SetString" => fn(Comp, *const Vr, usize, *const *const c_char) -> c_int;
        get_fmu_state: "fmi2GetFMUstate" => fn(Comp, *mut State) -> c_int;
        set_fmu_state: "fmi2SetFMUstate" => fn(Comp, State) -> c_int;
        free_fmu_state: "fmi2FreeFMUstate" => fn(Comp, *mut State) -> c_int;
        serialized_fmu_state_size: "fmi2SerializedFMUstateSize" => fn(Comp, State, *mut usize) -> c_int;
        serialize_fmu_state: "fmi2SerializeFMUstate" => fn(Comp, State, *mut c_char, usize) -> c_int;
        deserialize_fmu_state: "fmi2DeSerializeFMUstate" => fn(Comp, *const c_char, usize, *mut State) -> c_int;
        get_directional_derivative: "fmi2GetDirectionalDerivative" => fn(Comp, *const Vr, usize, *const Vr, usize, *const f64, *mut f64) -> c_int;
        set_real_input_derivatives: "fmi2SetRealInputDerivatives" => fn(Comp, *const Vr, usize, *const c_int, *const f64) -> c_int;
        get_real_output_derivatives: "fmi2GetRealOutputDerivatives" => fn(Comp, *const Vr, usize, *const c_int, *mut f64) -> c_int;
        do_step: "fmi2DoStep" => fn(Comp, f64, f64, c_int) -> c_int;
        cancel_step: "fmi2CancelStep" => fn(Comp) -> c_int;
        get_status: "fmi2GetStatus" => fn(Comp, c_int, *mut c_int) -> c_int;
        get_real_status: "fmi2GetRealStatus" => fn(Comp, c_int, *mut f64) -> c_int;
        get_integer_status: "fmi2GetIntegerStatus" => fn(Comp, c_int, *mut c_int) -> c_int;
        get_boolean_status: "fmi2GetBooleanStatus" => fn(Comp, c_int, *mut c_int) -> c_int;
        get_string_status: "fmi2GetStringStatus" => fn(Comp, c_int, *mut *const c_char) -> c_int;
        enter_event_mode: "fmi2EnterEventMode" => fn(Comp) -> c_int;
        new_discrete_states: "fmi2NewDiscreteStates" => fn(Comp, *mut EventInfo) -> c_int;
        enter_continuous_time_mode: "fmi2EnterContinuousTimeMode" => fn(Comp) -> c_int;
        completed_integrator_step: "fmi2CompletedIntegratorStep" => fn(Comp, c_int, *mut c_int, *mut c_int) -> c_int;
        set_time: "fmi2SetTime" => fn(Comp, f64) -> c_int;
        set_continuous_states: "fmi2SetContinuousStates" => fn(Comp, *const f64, usize) -> c_int;
        get_event_indicators: "fmi2GetEventIndicators" => fn(Comp, *mut f64, usize) -> c_int;
        get_continuous_states: "fmi2GetContinuousStates" => fn(Comp, *mut f64, usize) -> c_int;
        get_derivatives: "fmi2GetDerivatives" => fn(Comp, *mut f64, usize) -> c_int;
        get_nominals_of_continuous_states: "fmi2GetNominalsOfContinuousStates" => fn(Comp, *mut f64, usize) -> c_int;
    }

    /// fmi2EventInfo.
    #[repr(C)]
    #[derive(Debug, Default, Clone, Copy, PartialEq)]
    pub struct EventInfo {
        pub new_discrete_states_needed: c_int,
        pub terminate_simulation: c_int,
        pub nominals_of_continuous_states_changed: c_int,
        pub values_of_continuous_states_changed: c_int,
        pub next_event_time_defined: c_int,
        pub next_event_time: f64,
    }

    // Raw function pointers and a loaded library are safe to share between threads.
    unsafe impl Sync for Api {}
    unsafe impl Send for Api {}

    impl Api {
        /// The library inside a built `.fmu`.
        pub fn of(id: &str) -> Self {
            let (_, lib) = super::extract_library(id);
            Self::load(&lib, &super::description(id).guid)
        }

        pub fn new_instance(&self, name: &CStr, cb: &Callbacks, logging_on: bool) -> Comp {
            self.new_instance_of(1, name, cb, logging_on)
        }

        /// An instance of fmuType `kind` (0 Model Exchange, 1 Co-Simulation).
        pub fn new_instance_of(
            &self,
            kind: c_int,
            name: &CStr,
            cb: &Callbacks,
            logging_on: bool,
        ) -> Comp {
            unsafe {
                (self.instantiate)(
                    name.as_ptr(),
                    kind,
                    self.guid.as_ptr(),
                    c"file:///tmp/".as_ptr(),
                    cb,
                    0,
                    logging_on as c_int,
                )
            }
        }

        pub fn get(&self, c: Comp, vrs: &[Vr]) -> (c_int, Vec<f64>) {
            let mut v = vec![0.0; vrs.len()];
            let s = unsafe { (self.get_real)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
            (s, v)
        }

        pub fn set(&self, c: Comp, vrs: &[Vr], v: &[f64]) -> c_int {
            assert_eq!(vrs.len(), v.len());
            unsafe { (self.set_real)(c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
        }

        pub fn set_int(&self, c: Comp, vrs: &[Vr], v: &[c_int]) -> c_int {
            unsafe { (self.set_integer)(c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
        }

        pub fn step(&self, c: Comp, t: f64, h: f64) -> c_int {
            unsafe { (self.do_step)(c, t, h, 1) }
        }

        /// setupExperiment(0, no stop) and enter initialisation mode.
        pub fn enter_init(&self, c: Comp) {
            assert_eq!(
                unsafe { (self.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0) },
                OK
            );
            assert_eq!(unsafe { (self.enter_initialization_mode)(c) }, OK);
        }
    }

    /// The states of the FMI 2.0 Co-Simulation state machine a test drives an instance into.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
    pub enum St {
        Instantiated,
        InitializationMode,
        StepComplete,
        Terminated,
    }

    /// A fresh instance driven legally into `st`.
    pub fn instance_in(api: &Api, log: &Log, st: St) -> Comp {
        let cb = log.callbacks();
        let c = api.new_instance(c"inst", &cb, false);
        assert!(!c.is_null());
        if st >= St::InitializationMode {
            api.enter_init(c);
        }
        if st >= St::StepComplete {
            assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
        }
        if st >= St::Terminated {
            assert_eq!(api.step(c, 0.0, 1e-3), OK);
            assert_eq!(unsafe { (api.terminate)(c) }, OK);
        }
        log.take();
        c
    }

    /// One instance behind the raw ABI, for the exchange of the system description.
    pub struct RawSlave<'a> {
        pub api: &'a Api,
        pub c: Comp,
    }

    impl wmr_system::Slave for RawSlave<'_> {
        type Error = c_int;
        fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), c_int> {
            match unsafe { (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
            {
                OK => Ok(()),
                s => Err(s),
            }
        }
        fn set_real(&mut self, vrs: &[u32], v: &[f64]) -> Result<(), c_int> {
            match self.api.set(self.c, vrs, v) {
                OK => Ok(()),
                s => Err(s),
            }
        }
        fn do_step(&mut self, t: f64, h: f64) -> Result<(), c_int> {
            match self.api.step(self.c, t, h) {
                OK => Ok(()),
                s => Err(s),
            }
        }
    }

    /// The closed loop of `systems/wmr_closed_loop.toml` (its wiring, default parameters) over
    /// the raw ABI, for `secs` seconds at 1 ms; returns every output of every component at the
    /// end, in the system's component order.
    pub fn closed_loop(plant: &Api, ctrl: &Api, secs: f64, log: &Log) -> Vec<f64> {
        let system = wmr_system::System::closed_loop();
        let apis = [plant, ctrl];
        let mds: Vec<_> = system
            .components
            .iter()
            .map(|c| super::description(&c.fmu))
            .collect();
        let outputs = mds
            .iter()
            .map(|md| {
                md.model_variables
                    .variables
                    .iter()
                    .filter(|v| {
                        v.causality == "output"
                            && matches!(v.kind, model_description::VariableKind::Real(_))
                    })
                    .map(|v| (v.name.clone(), v.value_reference))
                    .collect()
            })
            .collect();
        let mut wiring = wmr_system::Wiring::new(system, outputs, |i, n| {
            mds[i]
                .variable(n)
                .map(|v| v.1.value_reference)
                .ok_or(n.to_string())
        })
        .unwrap();
        let cb = log.callbacks();
        let mut slaves: Vec<RawSlave> = system
            .components
            .iter()
            .zip(apis)
            .map(|(c, api)| {
                let name = std::ffi::CString::new(c.name.as_str()).unwrap();
                let c = api.new_instance(&name, &cb, false);
                assert!(!c.is_null());
                RawSlave { api, c }
            })
            .collect();
        for s in &slaves {
            s.api.enter_init(s.c);
        }
        wiring.exchange(&mut slaves).unwrap();
        for s in &slaves {
            assert_eq!(unsafe { (s.api.exit_initialization_mode)(s.c) }, OK);
        }
        let n = (secs / 1e-3).round() as usize;
        for k in 0..n {
            wmr_system::Wiring::step(&mut slaves, k as f64 * 1e-3, 1e-3).unwrap();
            wiring.exchange(&mut slaves).unwrap();
        }
        let out = (0..slaves.len())
            .flat_map(|i| wiring.outputs(i).to_vec())
            .collect();
        for s in &slaves {
            unsafe { (s.api.free_instance)(s.c) };
        }
        out
    }
}
