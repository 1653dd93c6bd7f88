//! The closed loop of section V in pure Rust (no FMI): the three configurations, 20 s at
//! h = 1 ms, and the metrics table. `cargo run --release -p wmr-model --example closed_loop [h]`
use wmr_model::closed_loop::{parameter_set, run};
use wmr_model::metrics::Metrics;
use wmr_system::System;

fn fmt(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("{t:.3} s"))
}

fn main() {
    let h: f64 = std::env::args()
        .nth(1)
        .map_or(1e-3, |a| a.parse().expect("h must be a number"));
    println!(
        "| configuration | |e_i|<2.402e-2 from | |e_i|<1e-2 from | |e_theta|<5.909e-4 from | max|e_theta| t>=4.96 | max|e_i| last 5 s | u1 range [V] | u2 range [V] | max u jump t>=1 s | bias v_hat-v | bias w_hat-w |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for set in &System::closed_loop().parameter_sets {
        let (plant, controller) = parameter_set(&set.name).expect("the system file is valid");
        let trace = run(plant, controller, h, 20.0).expect("default parameters are valid");
        let m = Metrics::of(&trace);
        assert!(m.all_finite, "{} produced a non-finite signal", set.name);
        println!(
            "| {} | {} | {} | {} | {:.3e} | {:.3e} | {:.3}..{:.3} | {:.3}..{:.3} | {:.2e} | {:+.4} | {:+.4} |",
            set.name,
            fmt(m.settle_e_paper),
            fmt(m.settle_e_1e2),
            fmt(m.settle_e_theta_paper),
            m.max_e_theta_after_4_96.unwrap(),
            m.max_e_last5.unwrap(),
            m.u1_range[0],
            m.u1_range[1],
            m.u2_range[0],
            m.u2_range[1],
            m.max_u_jump_after_1s,
            m.bias_v,
            m.bias_omega
        );
    }
}
