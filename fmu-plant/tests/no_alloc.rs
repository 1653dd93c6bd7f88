//! fmi2SetReal, fmi2GetReal and fmi2DoStep allocate nothing after initialisation (HIL benches
//! need bounded latency).
#[global_allocator]
static ALLOC: fmi2_cs::testing::CountingAllocator = fmi2_cs::testing::CountingAllocator;

use fmi2_cs::testing::vr;
use wmr_plant::WmrPlant;

#[test]
fn hot_path_allocates_nothing() {
    // The counter itself works: a Vec allocates.
    assert!(fmi2_cs::testing::count_allocations(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1);
    let n = fmi2_cs::testing::hot_path_allocations::<WmrPlant>(
        &[],
        &[(vr::<WmrPlant>("u1"), 1.0), (vr::<WmrPlant>("u2"), 0.5)],
        1e-3,
        10,
        5_000,
    );
    assert_eq!(
        n, 0,
        "{n} allocations in 5,000 rounds of SetReal + GetReal + DoStep"
    );
}

/// Model Exchange: fmi2SetTime, fmi2SetContinuousStates and fmi2GetDerivatives, the calls a
/// solver makes per evaluation, allocate nothing either.
#[test]
fn model_exchange_evaluations_allocate_nothing() {
    use fmi2_cs::{exchange as me, ffi, testing};
    type M = WmrPlant;
    let cb = testing::silent_callbacks();
    let (_, guid) = fmi2_cs::description::model_description_xml::<M>().unwrap();
    let guid = std::ffi::CString::new(guid).unwrap();
    unsafe {
        let c = ffi::instantiate::<M>(
            c"me".as_ptr(),
            0,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(ffi::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(ffi::enter_initialization_mode::<M>(c), 0);
        assert_eq!(ffi::exit_initialization_mode::<M>(c), 0);
        assert_eq!(me::enter_continuous_time_mode::<M>(c), 0);
        let u = [vr::<M>("u1"), vr::<M>("u2")];
        assert_eq!(ffi::set::<M, f64>(c, u.as_ptr(), 2, [1.0, 0.5].as_ptr()), 0);
        let mut x = [0.1, 0.2, 0.0, 0.0, 0.0];
        let mut dx = [0.0; 5];
        let round = |k: usize, x: &mut [f64; 5], dx: &mut [f64; 5]| {
            assert_eq!(me::set_time::<M>(c, k as f64 * 1e-3), 0);
            assert_eq!(me::set_continuous_states::<M>(c, x.as_ptr(), 5), 0);
            assert_eq!(me::get_derivatives::<M>(c, dx.as_mut_ptr(), 5), 0);
            for (xi, di) in x.iter_mut().zip(dx.iter()) {
                *xi += di * 1e-3;
            }
        };
        round(0, &mut x, &mut dx);
        let n = testing::count_allocations(|| {
            for k in 1..5_000 {
                round(k, &mut x, &mut dx);
            }
        });
        assert_eq!(n, 0, "{n} allocations in 5,000 evaluations");
        assert!(x[3] > 0.0, "the robot moved: {x:?}");
        ffi::free_instance::<M>(c);
    }
}
