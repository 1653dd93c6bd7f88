//! fmi3ActivateModelPartition allocates nothing: the built FMI 3.0 controllers' partitions run
//! 2000 times with their inputs set and outputs read, counting every call of the C allocator.
//! This binary interposes `malloc`, `calloc`, `realloc`, `posix_memalign` and `aligned_alloc`
//! (forwarding to glibc's own), which the loaded FMU's calls resolve to as well; it has its own
//! `main` (no test harness), so nothing else allocates while it counts. As a check of the
//! counter itself, one logged refusal (which formats its message) must count.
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

fn main() {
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
