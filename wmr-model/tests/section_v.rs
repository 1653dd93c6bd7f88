//! The simulation study of section V through the pure-Rust loop (zero-order hold both ways, as an
//! FMI master wires the FMUs): what the experiment shows, asserted.
use wmr_model::closed_loop::{parameter_set, run};
use wmr_model::metrics::Metrics;

fn metrics(set: &str, h: f64) -> Metrics {
    let (plant, controller) = parameter_set(set).unwrap();
    let trace = run(plant, controller, h, 20.0).unwrap();
    assert_eq!(trace.len(), (20.0 / h).round() as usize + 1);
    Metrics::of(&trace)
}

/// The measured reproduction (docs/paper-notes.md, "Measured against the paper"): |e_i| into
/// 2.402e-2 from 3.117 s and max |e_theta| after 4.96 s of 1.894e-3. Tolerances: ten samples on
/// the time, 2 % on the maximum.
#[test]
fn proposed_scheme_reproduces_the_measured_section_v_result() {
    let m = metrics("proposed", 1e-3);
    assert!(m.all_finite);
    let settle = m.settle_e_paper.expect("|e_i| never stays below 2.402e-2");
    assert!(
        (settle - 3.117).abs() <= 0.01,
        "|e_i| < 2.402e-2 from {settle} s"
    );
    let eth = m.max_e_theta_after_4_96.unwrap();
    assert!(
        (eth / 1.894e-3 - 1.0).abs() < 0.02,
        "max |e_theta| after 4.96 s = {eth}"
    );
    // Voltages stay in the range a real 24 V drive has.
    assert!(m.u1_range[1] < 5.0 && m.u2_range[0] > -5.0, "{m:?}");
}

/// Where the paper is not met, on record: its bound 5.909e-4 on |e_theta| after 4.96 s, missed
/// by a factor of about 3 because law (19) leaves an observer bias (docs/paper-notes.md,
/// item 5). A failure here means the reproduction table of docs/results.md is stale.
#[test]
fn the_papers_velocity_error_bound_is_not_met_as_documented() {
    let m = metrics("proposed", 1e-3);
    assert!(m.max_e_theta_after_4_96.unwrap() > 2.0 * 5.909e-4, "{m:?}");
    assert!(m.bias_v > 5e-3 && m.bias_omega > 0.03, "{m:?}");
}

#[test]
fn itsm_converges_faster_than_conventional_ism() {
    let itsm = metrics("proposed", 1e-3);
    let ism = metrics("ism", 1e-3);
    assert!(ism.all_finite);
    let (a, b) = (itsm.settle_e_paper.unwrap(), ism.settle_e_paper.unwrap());
    assert!(a < b, "ITSM settles at {a} s, ISM at {b} s");
    assert!(itsm.max_e_theta_after_4_96.unwrap() < ism.max_e_theta_after_4_96.unwrap());
}

#[test]
fn high_gain_observer_comparison_runs_finite_and_converges() {
    let m = metrics("hgo", 1e-3);
    assert!(m.all_finite);
    assert!(m.settle_e_paper.is_some_and(|t| t < 10.0), "{m:?}");
    // The high-gain observer peaks: voltages well beyond the proposed scheme's.
    assert!(m.u1_range[0] < -5.0, "{m:?}");
}

#[test]
fn results_do_not_depend_on_the_communication_step() {
    let reference = metrics("proposed", 1e-3).max_e_last5.unwrap();
    for h in [5e-4, 2e-3] {
        let m = metrics("proposed", h);
        assert!(m.all_finite);
        let rel = (m.max_e_last5.unwrap() - reference).abs() / reference;
        assert!(
            rel < 0.2,
            "h = {h}: tail bound {} vs {reference} at 1 ms",
            m.max_e_last5.unwrap()
        );
    }
}
