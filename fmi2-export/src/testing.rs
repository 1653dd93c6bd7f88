//! Test support for FMU crates: a counting global allocator and a check that the hot path of an
//! instance (fmi2SetReal of the inputs, fmi2GetReal of every Real, fmi2DoStep) allocates nothing
//! after initialisation. It drives the same generic entry points the exported `fmi2*` symbols
//! forward to, linked into the test binary so that the binary's global allocator sees every
//! allocation.
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: fmi2_export::testing::CountingAllocator = fmi2_export::testing::CountingAllocator;
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{c_char, c_int, c_void};

use fmu_decl::{Declared, Kind};

use crate::ffi;
use crate::types::{CallbackFunctions, CallbackLogger};
use fmu_core::Model;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

/// Counts allocations (alloc, alloc_zeroed, realloc) made on the current thread while
/// [`count_allocations`] runs; otherwise the system allocator.
pub struct CountingAllocator;

fn note() {
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// The number of allocations `f` makes on this thread (needs [`CountingAllocator`] installed as
/// the global allocator).
pub fn count_allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    COUNT.with(|c| c.get())
}

unsafe extern "C" fn silent(
    _: *mut c_void,
    _: *const c_char,
    _: c_int,
    _: *const c_char,
    _: *const c_char,
    _: *const c_char,
) {
}

/// Callbacks whose logger discards every message. The layer calls the logger with one variadic
/// argument, which the x86-64 System V ABI passes like a sixth fixed argument, so a fixed-argument
/// function stands in for the C-variadic one stable Rust cannot define.
pub fn silent_callbacks() -> CallbackFunctions {
    type Fixed = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    let logger = unsafe { std::mem::transmute::<Fixed, CallbackLogger>(silent) };
    CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

/// The value reference of `M`'s variable `name` (panics if there is none).
pub fn vr<M: Model>(name: &str) -> u32 {
    M::Vars::index_of(name).unwrap_or_else(|| panic!("no variable `{name}`")) as u32
}

/// An instance of `M` for `fmu_type` (0 Model Exchange, 1 Co-Simulation) with `parameters`
/// (value reference, value) set before the experiment and `inputs` in initialisation mode,
/// initialised. Panics if a call fails.
fn initialised<M: Model>(
    fmu_type: c_int,
    cb: &CallbackFunctions,
    parameters: &[(u32, f64)],
    inputs: &[(u32, f64)],
) -> crate::types::Fmi2Component {
    let (_, guid) = crate::description::model_description_xml::<M>().unwrap();
    let guid = std::ffi::CString::new(guid).unwrap();
    let ok = |s: c_int, what: &str| assert_eq!(s, 0, "{what} failed");
    unsafe {
        let c = ffi::instantiate::<M>(
            c"alloc-test".as_ptr(),
            fmu_type,
            guid.as_ptr(),
            std::ptr::null(),
            cb,
            0,
            0,
        );
        assert!(!c.is_null());
        for (vr, v) in parameters {
            ok(ffi::set::<M, f64>(c, vr, 1, v), "setting a parameter");
        }
        ok(
            ffi::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2SetupExperiment",
        );
        ok(
            ffi::enter_initialization_mode::<M>(c),
            "fmi2EnterInitializationMode",
        );
        for (vr, v) in inputs {
            ok(ffi::set::<M, f64>(c, vr, 1, v), "fmi2SetReal");
        }
        ok(
            ffi::exit_initialization_mode::<M>(c),
            "fmi2ExitInitializationMode",
        );
        c
    }
}

/// Instantiates `M`, applies `parameters` (value reference, value), initialises with `inputs`,
/// steps `warmup` times, then returns the allocations made by `steps` rounds of
/// fmi2SetReal(inputs) + fmi2GetReal(every Real) + fmi2DoStep(h). Panics if a call fails
/// (fmi2DoStep may warn).
pub fn hot_path_allocations<M: Model>(
    parameters: &[(u32, f64)],
    inputs: &[(u32, f64)],
    h: f64,
    warmup: usize,
    steps: usize,
) -> usize {
    let cb = silent_callbacks();
    let table = M::Vars::table();
    let all: Vec<u32> = (0..table.len() as u32)
        .filter(|&i| table[i as usize].kind == Kind::Real)
        .collect();
    assert!(
        table
            .iter()
            .any(|v| v.causality == fmu_decl::Causality::Output)
    );
    let (in_vr, in_val): (Vec<u32>, Vec<f64>) = inputs.iter().copied().unzip();
    let mut out = vec![0.0; all.len()];
    let c = initialised::<M>(1, &cb, parameters, inputs);
    let ok = |s: c_int, what: &str| assert_eq!(s, 0, "{what} failed");
    unsafe {
        let mut t = 0.0;
        let mut round = |t: &mut f64| {
            ok(
                ffi::set::<M, f64>(c, in_vr.as_ptr(), in_vr.len(), in_val.as_ptr()),
                "fmi2SetReal",
            );
            ok(
                ffi::get::<M, f64>(c, all.as_ptr(), all.len(), out.as_mut_ptr()),
                "fmi2GetReal",
            );
            // A warning (logged once, e.g. a long step) is allowed; an allocation for it during
            // the counted rounds would still be counted.
            let s = ffi::do_step::<M>(c, *t, h, 1);
            assert!(s == 0 || s == 1, "fmi2DoStep failed with {s}");
            *t += h;
        };
        for _ in 0..warmup {
            round(&mut t);
        }
        let n = count_allocations(|| {
            for _ in 0..steps {
                round(&mut t);
            }
        });
        ffi::free_instance::<M>(c);
        n
    }
}

/// Instantiates `M` for Model Exchange, initialises it with `inputs` (value reference, value)
/// and enters Continuous-Time Mode; then `rounds` evaluations as a solver makes them
/// (fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives, the states moved on by an Euler
/// step of `h`), all but the first counted. Returns the allocations counted and the final
/// states. Panics if a call fails.
pub fn model_exchange_allocations<M: Model>(
    inputs: &[(u32, f64)],
    h: f64,
    rounds: usize,
) -> (usize, Vec<f64>) {
    use fmu_core::exchange_boundary as me;
    let cb = silent_callbacks();
    let nx = fmu_decl::continuous_states(M::Vars::table()).unwrap().len();
    let (mut x, mut dx) = (vec![0.0; nx], vec![0.0; nx]);
    let c = initialised::<M>(0, &cb, &[], inputs);
    let ok = |s: c_int, what: &str| assert_eq!(s, 0, "{what} failed");
    unsafe {
        ok(
            me::enter_continuous_time_mode::<M>(c),
            "fmi2EnterContinuousTimeMode",
        );
        ok(
            me::get_continuous_states::<M>(c, x.as_mut_ptr(), nx),
            "fmi2GetContinuousStates",
        );
        let round = |k: usize, x: &mut [f64], dx: &mut [f64]| {
            ok(me::set_time::<M>(c, k as f64 * h), "fmi2SetTime");
            ok(
                me::set_continuous_states::<M>(c, x.as_ptr(), nx),
                "fmi2SetContinuousStates",
            );
            ok(
                me::get_derivatives::<M>(c, dx.as_mut_ptr(), nx),
                "fmi2GetDerivatives",
            );
            for (xi, di) in x.iter_mut().zip(dx.iter()) {
                *xi += di * h;
            }
        };
        round(0, &mut x, &mut dx);
        let n = count_allocations(|| {
            for k in 1..rounds {
                round(k, &mut x, &mut dx);
            }
        });
        ffi::free_instance::<M>(c);
        (n, x)
    }
}

/// Checks that the modelDescription.xml inside the release-built `.fmu` at `packed` is the one
/// this (test) build generates for `M`, byte for byte, with the same GUID: the description is a
/// function of the declaration alone, whatever the build.
pub fn assert_packed_description_is_generated<M: Model>(packed: &std::path::Path) {
    let xml = model_description::xml_in_fmu(packed)
        .unwrap_or_else(|e| panic!("{e} (run scripts/build-fmus first)"));
    let (here, guid) = crate::description::model_description_xml::<M>().unwrap();
    assert_eq!(here, xml, "{}", packed.display());
    assert!(xml.contains(&format!("guid=\"{guid}\"")));
}
