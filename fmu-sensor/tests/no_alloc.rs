//! fmi2SetReal, fmi2GetReal and fmi2DoStep allocate nothing after initialisation, with noise,
//! delay and losses on.
#[global_allocator]
static ALLOC: fmi2_export::testing::CountingAllocator = fmi2_export::testing::CountingAllocator;

use fmi2_export::testing::vr;
use wmr_sensor::WmrSensor;

#[test]
fn hot_path_allocates_nothing() {
    let v = vr::<WmrSensor>;
    let params = [
        (v("sigma_xy"), 1e-3),
        (v("delay"), 5e-3),
        (v("dropout"), 0.1),
    ];
    let pose = [(v("x"), 0.1), (v("y"), 0.2), (v("phi"), 0.0)];
    let n =
        fmi2_export::testing::hot_path_allocations::<WmrSensor>(&params, &pose, 1e-3, 10, 5_000);
    assert_eq!(
        n, 0,
        "{n} allocations in 5,000 rounds of SetReal + GetReal + DoStep"
    );
}

/// A delay longer than the delay line at this step warns once, then steps allocate nothing.
#[test]
fn the_short_delay_line_warning_comes_once_and_allocates_nothing_after() {
    let v = vr::<WmrSensor>;
    // 1 s of delay at 0.1 ms steps needs 10,000 samples: more than the line keeps.
    let params = [(v("delay"), 1.0)];
    let pose = [(v("x"), 0.1)];
    let n =
        fmi2_export::testing::hot_path_allocations::<WmrSensor>(&params, &pose, 1e-4, 10, 5_000);
    assert_eq!(n, 0, "{n} allocations after the warning");
}
