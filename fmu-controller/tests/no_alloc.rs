//! fmi2SetReal, fmi2GetReal and fmi2DoStep allocate nothing after initialisation (HIL benches
//! need bounded latency), with and without the |s|^rho smoothing.
#[global_allocator]
static ALLOC: fmi2_export::testing::CountingAllocator = fmi2_export::testing::CountingAllocator;

use fmi2_export::testing::vr;
use wmr_controller::WmrController;

#[test]
fn hot_path_allocates_nothing() {
    assert!(
        fmi2_export::testing::count_allocations(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1
    );
    let v = vr::<WmrController>;
    let pose = [(v("x"), 0.1), (v("y"), 0.2), (v("phi"), 0.0)];
    for smoothing in [0.0, 1e-3] {
        let n = fmi2_export::testing::hot_path_allocations::<WmrController>(
            &[(v("s0"), smoothing)],
            &pose,
            1e-3,
            10,
            5_000,
        );
        assert_eq!(
            n, 0,
            "s0 = {smoothing}: {n} allocations in 5,000 rounds of SetReal + GetReal + DoStep"
        );
    }
}

/// Model Exchange: fmi2SetTime, fmi2SetContinuousStates and fmi2GetDerivatives over the 995
/// continuous states, the calls a solver makes per evaluation, allocate nothing either.
#[test]
fn model_exchange_evaluations_allocate_nothing() {
    let v = vr::<WmrController>;
    let pose = [(v("x"), 0.1), (v("y"), 0.2), (v("phi"), 0.0)];
    let (n, x) =
        fmi2_export::testing::model_exchange_allocations::<WmrController>(&pose, 1e-3, 2_000);
    assert_eq!(n, 0, "{n} allocations in 2,000 evaluations");
    assert!(
        x.iter().all(|v| v.is_finite()) && x[7] > 0.0,
        "d2hat_1 grew: {}",
        x[7]
    );
}
