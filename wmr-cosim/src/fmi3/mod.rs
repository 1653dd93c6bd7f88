//! FMI 3.0 FMUs in this master: the archive unpacked, its library loaded with `libloading`, the
//! functions a Co-Simulation session calls (FMI 3.0 section 4) and those a scheduler calls of a
//! Scheduled Execution one (chapter 5), and its description read into the form the master reads
//! every description in ([`description`]). Statuses map to the `fmi` crate's FMI 2.0 results
//! (OK and Warning succeed; Discard, Error and Fatal fail), and the FMU's messages go where
//! FMI 2.0 FMUs' go ([`crate::fmu_log`]).

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;

use fmi::fmi2::{Fmi2Error, Fmi2Res};
use model_description::ModelDescription;

mod callbacks;
mod description;
use callbacks::{Env, clock_update, log_message};
pub use description::{Interfaces, PeriodicClock, interfaces, read_description};

type Instance3 = *mut c_void;
type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
type ClockUpdate = unsafe extern "C" fn(*mut c_void);
type Instantiate = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    bool,
    bool,
    bool,
    bool,
    *const u32,
    usize,
    *mut c_void,
    Option<LogMessage>,
    *const c_void,
) -> Instance3;
type Free = unsafe extern "C" fn(Instance3);
type EnterInit = unsafe extern "C" fn(Instance3, bool, f64, f64, bool, f64) -> c_int;
type Plain = unsafe extern "C" fn(Instance3) -> c_int;
type GetF64 = unsafe extern "C" fn(Instance3, *const u32, usize, *mut f64, usize) -> c_int;
type GetBool = unsafe extern "C" fn(Instance3, *const u32, usize, *mut bool, usize) -> c_int;
type Set<T> = unsafe extern "C" fn(Instance3, *const u32, usize, *const T, usize) -> c_int;
type InstantiateScheduled = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    bool,
    bool,
    *mut c_void,
    Option<LogMessage>,
    Option<ClockUpdate>,
    *const c_void,
    *const c_void,
) -> Instance3;
type Activate = unsafe extern "C" fn(Instance3, u32, f64) -> c_int;
type SetInterval = unsafe extern "C" fn(Instance3, *const u32, usize, *const f64) -> c_int;
type DoStep = unsafe extern "C" fn(
    Instance3,
    f64,
    f64,
    bool,
    *mut bool,
    *mut bool,
    *mut bool,
    *mut f64,
) -> c_int;

/// The functions of one loaded library.
struct Api {
    /// Co-Simulation's instantiation, where the FMU has that interface (an FMU of Scheduled
    /// Execution alone need not export it).
    instantiate: Option<Instantiate>,
    free: Free,
    enter_init: EnterInit,
    exit_init: Plain,
    terminate: Plain,
    reset: Plain,
    get_f64: GetF64,
    get_bool: GetBool,
    set_f64: Set<f64>,
    set_i32: Set<i32>,
    set_bool: Set<bool>,
    set_string: Set<*const c_char>,
    do_step: Option<DoStep>,
    /// Scheduled Execution's, where the library has them.
    scheduled: Option<ScheduledApi>,
    /// Keeps the functions above loaded.
    _lib: libloading::Library,
}

/// The functions of Scheduled Execution this master calls (FMI 3.0 section 5.2).
struct ScheduledApi {
    instantiate: InstantiateScheduled,
    activate: Activate,
    set_interval: SetInterval,
}

/// An FMI 3.0 FMU ready to instantiate: the unpacked archive (removed when the import is
/// dropped), its library, its instantiation token.
pub struct Import {
    dir: PathBuf,
    api: Arc<Api>,
    token: CString,
    /// Scheduled Execution: the value reference of the periodic input clock whose partition a
    /// scheduler activates, if the FMU has that interface.
    clock: Option<PeriodicClock>,
    /// The description has `<CoSimulation>`.
    co_simulation: bool,
    resources: CString,
}

impl Drop for Import {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Import {
    /// The archive at `path` (with the description `md` read from it) unpacked into a folder of
    /// its own, its library for this platform loaded.
    pub fn open(
        path: &Path,
        md: &ModelDescription,
        interfaces: Interfaces,
    ) -> Result<Import, String> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static N: AtomicU64 = AtomicU64::new(0);
        let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let dir = std::env::temp_dir().join(format!(
            "wmr-fmi3-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let file = std::fs::File::open(path).map_err(|e| fail(&e))?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| fail(&e))?;
        zip.extract(&dir).map_err(|e| fail(&e))?;
        let id = &md.co_simulation.model_identifier;
        let lib_path = dir
            .join("binaries")
            .join("x86_64-linux")
            .join(format!("{id}.so"));
        // FMI 3.0 section 2.3.1: the resources folder's native path, with a trailing separator.
        let resources = format!("{}/", dir.join("resources").display());
        let api = unsafe { Api::load(&lib_path) };
        let made = api.map_err(|e| fail(&e)).and_then(|api| {
            Ok(Import {
                api: Arc::new(api),
                token: CString::new(md.guid.as_str()).map_err(|e| fail(&e))?,
                resources: CString::new(resources).map_err(|e| fail(&e))?,
                dir: dir.clone(),
                clock: interfaces.clock,
                co_simulation: interfaces.co_simulation,
            })
        });
        if made.is_err() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        made
    }

    /// A Co-Simulation instance named `name`, logging on, no event mode, no early return.
    pub fn instantiate(&self, name: &str) -> Result<Instance, String> {
        let (true, Some(instantiate)) = (self.co_simulation, self.api.instantiate) else {
            return Err("the FMU has no Co-Simulation interface (its description or library lacks it; run it with --interface se if it has Scheduled Execution)".into());
        };
        let env = Env::new(name)?;
        let raw = unsafe {
            instantiate(
                env.name.as_ptr(),
                self.token.as_ptr(),
                self.resources.as_ptr(),
                false,
                true,
                false,
                false,
                std::ptr::null(),
                0,
                env.pointer(),
                Some(log_message),
                std::ptr::null(),
            )
        };
        self.instance(raw, env, None)
    }

    /// The instance `raw` whose callbacks receive `env`, or the error of an instantiation that
    /// returned NULL.
    fn instance(
        &self,
        raw: Instance3,
        env: Box<Env>,
        task: Option<Task>,
    ) -> Result<Instance, String> {
        if raw.is_null() {
            return Err("NULL".into());
        }
        Ok(Instance {
            api: self.api.clone(),
            raw,
            env,
            start: 0.0,
            stop: None,
            task,
        })
    }

    /// Whether the FMU can run as a scheduled task (Scheduled Execution with a periodic clock).
    pub fn is_scheduled(&self) -> bool {
        self.clock.is_some() && self.api.scheduled.is_some()
    }

    /// A Scheduled Execution instance named `name` (logging on) whose clock ticks every
    /// `interval`: the master activates its partition at every communication point
    /// ([`Instance::get_real`], [`Instance::do_step`]).
    pub fn instantiate_scheduled(&self, name: &str, interval: f64) -> Result<Instance, String> {
        let (Some(clock), Some(se)) = (self.clock, self.api.scheduled.as_ref()) else {
            return Err("the FMU has no Scheduled Execution with a periodic input clock".into());
        };
        if let Some(c) = clock.constant.filter(|c| *c != interval) {
            return Err(format!(
                "its input clock {} ticks every {c} s (intervalVariability=\"constant\"), not every {interval} s: run it with --step {c}",
                clock.value_reference
            ));
        }
        let env = Env::new(name)?;
        let raw = unsafe {
            (se.instantiate)(
                env.name.as_ptr(),
                self.token.as_ptr(),
                self.resources.as_ptr(),
                false,
                true,
                env.pointer(),
                Some(log_message),
                Some(clock_update),
                // No preemption locks: this master runs one task at a time.
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        let task = Task {
            clock: clock.value_reference,
            set_interval: clock.constant.is_none(),
            interval,
            next: 0.0,
            running: false,
            activated: false,
        };
        self.instance(raw, env, Some(task))
    }
}

/// A Scheduled Execution instance's clock as this master ticks it: one activation per
/// communication point, before the point's outputs are read (the inputs of the components
/// before it in Gauss-Seidel order are set by then) or, if nothing reads them, before the
/// step.
struct Task {
    clock: u32,
    /// The interval is the importer's to set (a `fixed` or `tunable` clock, not `constant`).
    set_interval: bool,
    interval: f64,
    /// The next tick.
    next: f64,
    /// Initialised (ticks are activated from fmi3ExitInitializationMode on).
    running: bool,
    /// The partition of `next` has been activated.
    activated: bool,
}

impl Api {
    unsafe fn load(path: &Path) -> Result<Api, libloading::Error> {
        unsafe {
            let lib = libloading::Library::new(path)?;
            macro_rules! f {
                ($name:literal) => {
                    *lib.get(concat!($name, "\0").as_bytes())?
                };
            }
            Ok(Api {
                instantiate: lib.get(b"fmi3InstantiateCoSimulation\0").ok().map(|f| *f),
                free: f!("fmi3FreeInstance"),
                enter_init: f!("fmi3EnterInitializationMode"),
                exit_init: f!("fmi3ExitInitializationMode"),
                terminate: f!("fmi3Terminate"),
                reset: f!("fmi3Reset"),
                get_f64: f!("fmi3GetFloat64"),
                get_bool: f!("fmi3GetBoolean"),
                set_f64: f!("fmi3SetFloat64"),
                set_i32: f!("fmi3SetInt32"),
                set_bool: f!("fmi3SetBoolean"),
                set_string: f!("fmi3SetString"),
                do_step: lib.get(b"fmi3DoStep\0").ok().map(|f| *f),
                scheduled: (|| {
                    Some(ScheduledApi {
                        instantiate: *lib.get(b"fmi3InstantiateScheduledExecution\0").ok()?,
                        activate: *lib.get(b"fmi3ActivateModelPartition\0").ok()?,
                        set_interval: *lib.get(b"fmi3SetIntervalDecimal\0").ok()?,
                    })
                })(),
                _lib: lib,
            })
        }
    }
}

/// An FMI 3.0 status as the `fmi` crate's FMI 2.0 result.
fn result(status: c_int) -> Result<Fmi2Res, Fmi2Error> {
    match status {
        0 => Ok(Fmi2Res::OK),
        1 => Ok(Fmi2Res::Warning),
        2 => Err(Fmi2Error::Discard),
        3 => Err(Fmi2Error::Error),
        _ => Err(Fmi2Error::Fatal),
    }
}

/// One FMI 3.0 Co-Simulation instance (freed when dropped).
pub struct Instance {
    api: Arc<Api>,
    raw: Instance3,
    /// The callbacks' environment (freed after the instance, as fields drop after `drop`).
    env: Box<Env>,
    /// FMI 3.0 has no fmi2SetupExperiment: the times go to fmi3EnterInitializationMode.
    start: f64,
    stop: Option<f64>,
    /// A Scheduled Execution instance's clock.
    task: Option<Task>,
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe { (self.api.free)(self.raw) };
    }
}

impl Instance {
    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<Fmi2Res, Fmi2Error> {
        self.start = start;
        self.stop = stop;
        Ok(Fmi2Res::OK)
    }
    /// fmi3EnterInitializationMode, and for a scheduled task the clock's interval
    /// (fmi3SetIntervalDecimal, allowed in Initialization Mode for a fixed periodic clock).
    pub fn enter_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        let (defined, stop) = (self.stop.is_some(), self.stop.unwrap_or(0.0));
        let r = result(unsafe {
            (self.api.enter_init)(self.raw, false, 0.0, self.start, defined, stop)
        })?;
        if let (Some(task), Some(se)) = (&self.task, &self.api.scheduled)
            && task.set_interval
        {
            return result(unsafe { (se.set_interval)(self.raw, &task.clock, 1, &task.interval) });
        }
        Ok(r)
    }
    pub fn exit_initialization(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        let r = result(unsafe { (self.api.exit_init)(self.raw) })?;
        if let Some(task) = &mut self.task {
            (task.running, task.activated, task.next) = (true, false, self.start);
        }
        Ok(r)
    }

    /// A scheduled task's next tick is the communication point `t` (the master's own time, so
    /// the activation times are the Co-Simulation run's communication points to the bit).
    pub fn tick(&mut self, t: f64) {
        if let Some(task) = &mut self.task {
            (task.next, task.activated) = (t, false);
        }
    }

    /// A scheduled task's activation of the tick `next` if it is due (initialised and not yet
    /// activated); nothing for a Co-Simulation instance.
    fn activate_due(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        let (Some(task), Some(se)) = (&mut self.task, &self.api.scheduled) else {
            return Ok(Fmi2Res::OK);
        };
        if !task.running || task.activated {
            return Ok(Fmi2Res::OK);
        }
        task.activated = true;
        let r = result(unsafe { (se.activate)(self.raw, task.clock, task.next) })?;
        if self.env.clock_update.swap(false, Ordering::Relaxed) {
            // The FMU asks its scheduler for a partition (a countdown clock) or reports an
            // output clock; this master schedules neither, and a run that missed a partition
            // would be wrong without saying so.
            crate::fmu_log::keep(
                &self.env.name.to_string_lossy(),
                3,
                &format!(
                    "fmi3ActivateModelPartition at t = {}: the FMU called fmi3ClockUpdateCallback (an output clock ticked or a countdown clock's interval was set); this master activates the periodic input clock {} only and schedules no other clock",
                    task.next, task.clock
                ),
            );
            return Err(Fmi2Error::Error);
        }
        Ok(r)
    }
    pub fn terminate(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        result(unsafe { (self.api.terminate)(self.raw) })
    }
    pub fn reset(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        if let Some(task) = &mut self.task {
            task.running = false;
        }
        result(unsafe { (self.api.reset)(self.raw) })
    }
    /// fmi3GetFloat64; a scheduled task's partition is activated first if its tick is due.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<Fmi2Res, Fmi2Error> {
        self.activate_due()?;
        let n = vrs.len().min(out.len());
        result(unsafe { (self.api.get_f64)(self.raw, vrs.as_ptr(), n, out.as_mut_ptr(), n) })
    }
    /// fmi3GetBoolean of one variable; a scheduled task's partition is activated first if its
    /// tick is due.
    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, Fmi2Error> {
        self.activate_due()?;
        let mut v = false;
        result(unsafe { (self.api.get_bool)(self.raw, &vr, 1, &mut v, 1) }).map(|_| v)
    }
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Fmi2Res, Fmi2Error> {
        let n = vrs.len().min(values.len());
        result(unsafe { (self.api.set_f64)(self.raw, vrs.as_ptr(), n, values.as_ptr(), n) })
    }
    pub fn set_integer(&mut self, vr: u32, v: i32) -> Result<Fmi2Res, Fmi2Error> {
        result(unsafe { (self.api.set_i32)(self.raw, &vr, 1, &v, 1) })
    }
    pub fn set_boolean(&mut self, vr: u32, v: bool) -> Result<Fmi2Res, Fmi2Error> {
        result(unsafe { (self.api.set_bool)(self.raw, &vr, 1, &v, 1) })
    }
    pub fn set_string(&mut self, vr: u32, v: &CStr) -> Result<Fmi2Res, Fmi2Error> {
        let p = v.as_ptr();
        result(unsafe { (self.api.set_string)(self.raw, &vr, 1, &p, 1) })
    }
    /// fmi3DoStep from `t` by `h`; an FMU that asks to terminate fails the step (Discard), with
    /// that said in its log.
    ///
    /// A scheduled task has no step: its tick at `t` is activated here if nothing read it (the
    /// clock's interval is the master's step).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Fmi2Res, Fmi2Error> {
        if self.task.is_some() {
            return self.activate_due();
        }
        let Some(do_step) = self.api.do_step else {
            return Err(Fmi2Error::Error);
        };
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
        let s = unsafe {
            do_step(
                self.raw,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        let r = result(s)?;
        if terminate {
            crate::fmu_log::keep(
                &self.env.name.to_string_lossy(),
                2,
                &format!("fmi3DoStep from t = {t}: the FMU asked to terminate the simulation"),
            );
            return Err(Fmi2Error::Discard);
        }
        Ok(r)
    }
}
