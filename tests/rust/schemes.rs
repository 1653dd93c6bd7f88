//! The controller in every master order, through wmr-cosim over the built FMUs: Gauss-Seidel
//! (sets the pose, then reads the voltages), Jacobi (reads every output, then sets every input,
//! as libcosim's fixed-step algorithm) and Jacobi that reads every output again after setting
//! the inputs. With the defaults (`output_timing` = 2) the three are one loop, to the last bit,
//! and meet section V's position result. With direct feedthrough (`output_timing` = 1) the
//! re-read changes nothing either; Jacobi then feeds the plant voltages one exchange old.
use wmr_cosim::{Trace, metrics, run};
use wmr_fmu_tests::fmus_of;
use wmr_system::{Scheme, System};

fn loop_of(scheme: Scheme, sets: &[String]) -> Trace {
    let system = System::closed_loop();
    let fmus = fmus_of(system);
    run(system, &fmus, 20.0, 1e-3, scheme, "proposed", sets).unwrap()
}

fn max_e_last_5s(t: &Trace) -> f64 {
    metrics(t).unwrap()["max_e_last_5s"].as_f64().unwrap()
}

/// The bits of every column whose name satisfies `keep`.
fn columns(t: &Trace, keep: impl Fn(&str) -> bool) -> Vec<u64> {
    let w = t.names.len();
    let cols: Vec<usize> = (0..w).filter(|&j| keep(&t.names[j])).collect();
    t.rows
        .chunks(w)
        .flat_map(|row| cols.iter().map(move |&j| row[j].to_bits()))
        .collect()
}

#[test]
fn the_defaults_give_one_loop_in_every_master_order() {
    let [gs, jacobi, reread] =
        [Scheme::GaussSeidel, Scheme::Jacobi, Scheme::JacobiReread].map(|s| loop_of(s, &[]));
    let all = |_: &str| true;
    assert!(
        columns(&gs, all) == columns(&jacobi, all),
        "the default loop depends on the master's order"
    );
    assert!(
        columns(&gs, all) == columns(&reread, all),
        "reading the outputs again changes the default loop"
    );
    // Section V: 0.0194 (measured 0.019356 in all three).
    let e = max_e_last_5s(&gs);
    assert!(e < 2.402e-2 && (e / 0.0194 - 1.0).abs() < 0.1, "{e}");
}

#[test]
fn with_direct_feedthrough_a_re_read_changes_nothing_and_gauss_seidel_is_exact() {
    let ft = ["controller.output_timing=1".to_string()];
    let gs = max_e_last_5s(&loop_of(Scheme::GaussSeidel, &ft));
    assert!(gs < 2.402e-2 && (gs / 0.0194 - 1.0).abs() < 0.1, "{gs}");
    let (jacobi, reread) = (
        loop_of(Scheme::Jacobi, &ft),
        loop_of(Scheme::JacobiReread, &ft),
    );
    // The plant's signals are the simulation; the controller's outputs recorded after the
    // re-read show the newer pose, as they should.
    let plant = |n: &str| !n.starts_with("controller.");
    assert!(columns(&jacobi, plant) == columns(&reread, plant));
    // Measured 0.0420: outside the paper's bound, the documented cost of feeding a feedthrough
    // output one exchange late (docs/design.md, "One result in every master").
    assert_eq!(max_e_last_5s(&jacobi), max_e_last_5s(&reread));
    assert!(max_e_last_5s(&jacobi) > gs);
}
