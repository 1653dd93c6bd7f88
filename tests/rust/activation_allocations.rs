//! fmi3ActivateModelPartition allocates nothing: the built FMI 3.0 controllers' partitions run
//! 2000 times with their inputs set and outputs read, counting every call of the C allocator.
//! This binary interposes `malloc`, `calloc`, `realloc`, `posix_memalign` and `aligned_alloc`
//! (forwarding to glibc's own), which the loaded FMU's calls resolve to as well; it has its own
//! `main` (no test harness), so nothing else allocates while it counts. As a check of the
//! counter itself, one logged refusal (which formats its message) must count.
//!
//! The same count holds the tunable parameters' promise: after a change between steps (a
//! sensor's delay switched on, a payload, a new gain), 2000 Co-Simulation steps with their
//! inputs set and outputs read allocate nothing.
// The interposed allocator functions have the C library's contracts.
#![allow(clippy::missing_safety_doc)]

use std::ffi::c_void;
use std::sync::atomic::{AtomicUsize, Ordering};

use wmr_fmu_tests::raw3::{Api3, ERROR, Log3, OK};
use wmr_fmu_tests::{description, vr};

static CALLS: AtomicUsize = AtomicUsize::new(0);

unsafe extern "C" {
    fn __libc_malloc(n: usize) -> *mut c_void;
    fn __libc_calloc(n: usize, size: usize) -> *mut c_void;
    fn __libc_realloc(p: *mut c_void, n: usize) -> *mut c_void;
    fn __libc_memalign(align: usize, n: usize) -> *mut c_void;
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn malloc(n: usize) -> *mut c_void {
    CALLS.fetch_add(1, Ordering::Relaxed);
    unsafe { __libc_malloc(n) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn calloc(n: usize, size: usize) -> *mut c_void {
    CALLS.fetch_add(1, Ordering::Relaxed);
    unsafe { __libc_calloc(n, size) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn realloc(p: *mut c_void, n: usize) -> *mut c_void {
    CALLS.fetch_add(1, Ordering::Relaxed);
    unsafe { __libc_realloc(p, n) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn posix_memalign(out: *mut *mut c_void, align: usize, n: usize) -> i32 {
    CALLS.fetch_add(1, Ordering::Relaxed);
    let p = unsafe { __libc_memalign(align, n) };
    if p.is_null() {
        return 12; // ENOMEM
    }
    unsafe { *out = p };
    0
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn aligned_alloc(align: usize, n: usize) -> *mut c_void {
    CALLS.fetch_add(1, Ordering::Relaxed);
    unsafe { __libc_memalign(align, n) }
}

/// 2000 fmi3DoStep of FMU `id` from the 100th step on, `changes` set just before it, each step with the
/// inputs `inputs` set and every Real output read: the allocations counted.
fn steps_after_a_change(id: &str, inputs: &[&str], changes: &[(&str, f64)]) -> usize {
    let api = Api3::of(id);
    let log = Log3::default();
    let md = description(id);
    let ins: Vec<u32> = inputs.iter().map(|n| vr(&md, n)).collect();
    let outs = wmr_fmu_tests::real_outputs(id);
    let c = api.new_instance(c"alloc", &log);
    assert!(!c.is_null());
    assert_eq!(api.enter_init(c), OK);
    assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
    let (mut x, mut y) = (vec![0.0f64; ins.len()], vec![0.0f64; outs.len()]);
    let mut step = |k: usize| {
        let t = k as f64 * 1e-3;
        for (i, v) in x.iter_mut().enumerate() {
            *v = 0.1 * (i + 1) as f64 + 0.5 * (t + i as f64).sin();
        }
        let s = unsafe {
            (api.set_float64)(c, ins.as_ptr(), ins.len(), x.as_ptr(), x.len())
                | (api.get_float64)(c, outs.as_ptr(), outs.len(), y.as_mut_ptr(), y.len())
        };
        assert_eq!(s, OK);
        assert_eq!(api.step(c, t, 1e-3).0, OK, "{id} at step {k}");
    };
    for k in 0..100 {
        step(k);
    }
    for (name, value) in changes {
        assert_eq!(api.set(c, &[vr(&md, name)], &[*value]), OK, "{id}.{name}");
    }
    let before = CALLS.load(Ordering::Relaxed);
    for k in 100..2100 {
        step(k);
    }
    let counted = CALLS.load(Ordering::Relaxed) - before;
    unsafe { (api.free_instance)(c) };
    counted
}

/// An FMU, the inputs its steps set, and the tunable values set between two steps.
type Change = (
    &'static str,
    &'static [&'static str],
    &'static [(&'static str, f64)],
);

fn main() {
    let changes: [Change; 3] = [
        (
            "wmr_sensor",
            &["x", "y", "phi"],
            &[("delay", 5e-3), ("sigma_xy", 1e-3), ("dropout", 0.2)],
        ),
        (
            "wmr_plant",
            &["u1", "u2"],
            &[("m", 40.0), ("I", 24.31875), ("push_v", 1.0)],
        ),
        (
            "wmr_controller",
            &["x", "y", "phi"],
            &[("k1", 2.0), ("k11", 6.0), ("s0", 0.05)],
        ),
    ];
    for (id, inputs, set) in changes {
        let counted = steps_after_a_change(id, inputs, set);
        assert_eq!(
            counted, 0,
            "{id}: {counted} allocations in 2000 steps after a tunable change"
        );
        println!("{id}: 0 allocations in 2000 steps after {set:?} were set between steps");
    }
    for id in ["wmr_controller", "wmr_baseline"] {
        let api = Api3::of(id);
        let log = Log3::default();
        let md = description(id);
        let pose = [vr(&md, "x"), vr(&md, "y"), vr(&md, "phi")];
        let volts = [vr(&md, "u1"), vr(&md, "u2")];
        let clock = md.model_variables.variables.len() as u32 + 1;
        let c = api.new_se_instance(c"alloc", &log);
        assert!(!c.is_null());
        assert_eq!(api.enter_init(c), OK);
        assert_eq!(unsafe { (api.exit_initialization_mode)(c) }, OK);
        let (mut x, mut u) = ([0.0f64; 3], [0.0f64; 2]);
        let mut tick = |k: usize| {
            let t = k as f64 * 1e-3;
            x = [0.1 + 0.5 * t.sin(), 0.2 + 0.5 * (1.0 - t.cos()), 0.9 * t];
            let s = unsafe {
                (api.set_float64)(c, pose.as_ptr(), 3, x.as_ptr(), 3)
                    | (api.activate_model_partition)(c, clock, t)
                    | (api.get_float64)(c, volts.as_ptr(), 2, u.as_mut_ptr(), 2)
            };
            assert_eq!(s, OK);
        };
        // Warm up (first evaluations may size nothing, but the loader and the logger have).
        for k in 0..100 {
            tick(k);
        }
        let before = CALLS.load(Ordering::Relaxed);
        for k in 100..2100 {
            tick(k);
        }
        let counted = CALLS.load(Ordering::Relaxed) - before;
        assert_eq!(
            counted, 0,
            "{id}: {counted} allocations in 2000 activations"
        );
        // The counter sees the FMU's allocations: a refused activation formats its message.
        let before = CALLS.load(Ordering::Relaxed);
        assert_eq!(
            unsafe { (api.activate_model_partition)(c, clock + 1, 0.0) },
            ERROR
        );
        assert!(
            CALLS.load(Ordering::Relaxed) > before,
            "{id}: the counter saw nothing"
        );
        unsafe { (api.free_instance)(c) };
        println!("{id}: 0 allocations in 2000 activations (set pose, activate, get voltages)");
    }
}
