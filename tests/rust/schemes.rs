//! The controller in masters that exchange before stepping (Gauss-Seidel) and after (Jacobi, as
//! libcosim's fixed-step algorithm), through wmr-cosim over the built FMUs: with
//! `output_timing` = 2 the loop is the same in both, to the last bit; with the default
//! (direct feedthrough) the observer integrates the voltages actually handed out, so a Jacobi
//! master still meets the paper's position bound.
use wmr_cosim::{Trace, metrics, run};
use wmr_fmu_tests::fmus_of;
use wmr_system::{Scheme, System};

fn loop_of(scheme: Scheme, timing: i32) -> Trace {
    let system = System::closed_loop();
    let fmus = fmus_of(system);
    let sets = [format!("controller.output_timing={timing}")];
    run(system, &fmus, 20.0, 1e-3, scheme, "proposed", &sets).unwrap()
}

fn max_e_last_5s(t: &Trace) -> f64 {
    metrics(t)["max_e_last_5s"].as_f64().unwrap()
}

#[test]
fn delayed_outputs_give_the_same_loop_in_either_scheme() {
    let (gs, jacobi) = (loop_of(Scheme::GaussSeidel, 2), loop_of(Scheme::Jacobi, 2));
    assert_eq!(gs.names, jacobi.names);
    let same = gs
        .rows
        .iter()
        .zip(&jacobi.rows)
        .all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same, "output_timing = 2 depends on the master's scheme");
    assert!(max_e_last_5s(&gs) < 2.402e-2);
}

#[test]
fn feedthrough_outputs_meet_the_position_bound_in_a_jacobi_master() {
    let gs = max_e_last_5s(&loop_of(Scheme::GaussSeidel, 1));
    let jacobi = max_e_last_5s(&loop_of(Scheme::Jacobi, 1));
    // Measured: 0.0194 and 0.0203 (0.041 before the observer integrated the voltages handed
    // out rather than the ones it recomputed from the newer pose).
    assert!(gs < 2.402e-2 && jacobi < 2.402e-2, "{gs} {jacobi}");
}
