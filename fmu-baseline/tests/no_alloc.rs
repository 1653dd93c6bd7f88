//! fmi2SetReal, fmi2GetReal and fmi2DoStep allocate nothing after initialisation (HIL benches
//! need bounded latency), with the reference of the inputs and a voltage limit that clips.
#[global_allocator]
static ALLOC: fmi2_export::testing::CountingAllocator = fmi2_export::testing::CountingAllocator;

use fmi2_export::testing::vr;
use wmr_baseline::WmrBaseline;

#[test]
fn hot_path_allocates_nothing() {
    let v = vr::<WmrBaseline>;
    let inputs = [
        (v("x"), 0.1),
        (v("y"), 0.2),
        (v("phi"), 0.0),
        (v("x_ref"), 0.3),
    ];
    let n = fmi2_export::testing::hot_path_allocations::<WmrBaseline>(
        &[(v("u_max"), 0.5)],
        &inputs,
        1e-3,
        10,
        5_000,
    );
    assert_eq!(
        n, 0,
        "{n} allocations in 5,000 rounds of SetReal + GetReal + DoStep"
    );
}
