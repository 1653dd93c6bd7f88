//! The continuous-time loop the paper analyses (plant (4) and the continuous-time controller
//! integrated together by RK4, no sample held): section V's numbers, asserted.
use wmr_model::closed_loop::{parameter_set, run, run_continuous};
use wmr_model::metrics::Metrics;

/// An independent simulation of the continuous-time loop gave max |e_i| over the last 5 s
/// 0.01948, max |e_theta| after 4.96 s 1.8925e-3 and the position bound reached at 3.123 s;
/// RK4 at 1 ms meets them (measured: 0.0194802, 1.89253e-3, 3.123 s, the same to 6 digits at
/// 0.1 ms). Tolerances: 2 % on the maxima, one step on the time.
#[test]
fn the_continuous_time_loop_meets_the_independent_simulation() {
    let (plant, controller) = parameter_set("proposed").unwrap();
    let trace = run_continuous(plant, controller, 1e-3, 20.0).unwrap();
    assert_eq!(trace.len(), 20_001);
    let m = Metrics::of(&trace);
    assert!(m.all_finite);
    let e = m.max_e_last5.unwrap();
    let eth = m.max_e_theta_after_4_96.unwrap();
    assert!((e / 0.01948 - 1.0).abs() < 0.02, "max |e_i| last 5 s = {e}");
    assert!(
        (eth / 1.8925e-3 - 1.0).abs() < 0.02,
        "max |e_theta| = {eth}"
    );
    let settle = m.settle_e_paper.expect("the position bound is reached");
    assert!(
        (settle - 3.123).abs() <= 1e-3 + 1e-9,
        "bound from {settle} s"
    );
    // The sampled loop at the same step (one sample of delay by default) is near it.
    let sampled = Metrics::of(&run(plant, controller, 1e-3, 20.0).unwrap());
    let es = sampled.max_e_last5.unwrap();
    assert!(
        (es / e - 1.0).abs() < 0.05,
        "sampled {es} vs continuous {e}"
    );
}

/// Remark 4's boundary layer has no continuous form here: refused with its name.
#[test]
fn the_continuous_loop_refuses_the_boundary_layer() {
    let (plant, mut controller) = parameter_set("proposed").unwrap();
    controller.robust_term = wmr_model::controller::RobustTerm::BoundaryLayer;
    let e = run_continuous(plant, controller, 1e-3, 1.0).unwrap_err();
    assert!(e.contains("robust_term"), "{e}");
}
