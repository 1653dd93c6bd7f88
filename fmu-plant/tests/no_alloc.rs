//! fmi2SetReal, fmi2GetReal and fmi2DoStep allocate nothing after initialisation (HIL benches
//! need bounded latency).
#[global_allocator]
static ALLOC: fmi2_export::testing::CountingAllocator = fmi2_export::testing::CountingAllocator;

use fmi2_export::testing::vr;
use wmr_plant::WmrPlant;

#[test]
fn hot_path_allocates_nothing() {
    // The counter itself works: a Vec allocates.
    assert!(
        fmi2_export::testing::count_allocations(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1
    );
    let n = fmi2_export::testing::hot_path_allocations::<WmrPlant>(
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
    let u = [(vr::<WmrPlant>("u1"), 1.0), (vr::<WmrPlant>("u2"), 0.5)];
    let (n, x) = fmi2_export::testing::model_exchange_allocations::<WmrPlant>(&u, 1e-3, 5_000);
    assert_eq!(n, 0, "{n} allocations in 5,000 evaluations");
    assert!(x[3] > 0.0, "the robot moved: {x:?}");
}
