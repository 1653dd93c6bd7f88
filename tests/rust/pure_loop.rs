//! The built FMUs in the project's Rust master (wmr-cosim's `Session`, wired by
//! `systems/wmr_closed_loop.toml`) against the pure-Rust loop of `wmr_model::closed_loop` on the
//! same communication points: the same numbers to the last bit, for each parameter set and for
//! step patterns that an FMU assuming a fixed step would get wrong.
use wmr_cosim::{Read, Session};
use wmr_fmu_tests::fmus_of;
use wmr_model::closed_loop::{parameter_set, run_points};
use wmr_system::System;

/// Communication points from 0 and the steps between them.
fn points(hs: &[f64]) -> Vec<f64> {
    let mut t = vec![0.0];
    for h in hs {
        t.push(t.last().unwrap() + h);
    }
    t
}

fn compare(set: &str, hs: &[f64]) {
    let system = System::closed_loop();
    let fmus = fmus_of(system);
    let times = points(hs);
    let bindings = system.bindings(set, &[]).unwrap();
    let mut s = Session::start(system, &fmus, &bindings, None, Read::All).unwrap();
    let (plant, controller) = parameter_set(set).unwrap();
    let reference = run_points(plant, controller, &times, hs).unwrap();
    let (pi, ci) = (
        system.component_index("plant").unwrap(),
        system.component_index("controller").unwrap(),
    );
    let col = |i: usize, name: &str| s.read[i].iter().position(|n| n == name).unwrap();
    let plant_cols: Vec<usize> = ["x", "y", "phi", "v", "omega"]
        .iter()
        .map(|n| col(pi, n))
        .collect();
    let ctrl_names = [
        "u1",
        "u2",
        "e1",
        "e2",
        "e3",
        "v_hat",
        "omega_hat",
        "s1",
        "s2",
    ];
    let ctrl_cols: Vec<usize> = ctrl_names.iter().map(|n| col(ci, n)).collect();
    for (k, r) in reference.iter().enumerate() {
        s.exchange().unwrap();
        let ev = &r.controller;
        let want = [
            ev.u[0],
            ev.u[1],
            ev.e[0],
            ev.e[1],
            ev.e[2],
            ev.estimate[3],
            ev.estimate[4],
            ev.s[0],
            ev.s[1],
        ];
        let (p, c) = (s.wiring.outputs(pi), s.wiring.outputs(ci));
        for (j, &i) in plant_cols.iter().enumerate() {
            assert_eq!(
                p[i].to_bits(),
                r.plant[j].to_bits(),
                "{set}: plant {j} at t = {}",
                r.t
            );
        }
        for (j, &i) in ctrl_cols.iter().enumerate() {
            assert_eq!(
                c[i].to_bits(),
                want[j].to_bits(),
                "{set}: {} at t = {}",
                ctrl_names[j],
                r.t
            );
        }
        if let Some(&h) = hs.get(k) {
            s.step(times[k], h).unwrap();
        }
    }
}

#[test]
fn each_parameter_set_equals_the_pure_rust_loop_bit_for_bit() {
    for set in &System::closed_loop().parameter_sets {
        compare(&set.name, &vec![1e-3; 2000]);
    }
}

#[test]
fn variable_steps_equal_the_pure_rust_loop_on_the_same_points() {
    // Steps that average 1 ms but are never 1 ms, then a sequence with one long step: an FMU
    // that assumed a fixed step (of 1 ms, or of its first step) fails both.
    let alternating: Vec<f64> = [0.25e-3, 1.75e-3].repeat(500);
    compare("proposed", &alternating);
    let mut long = vec![1e-3; 500];
    long.push(4e-3);
    long.extend(vec![0.5e-3; 400]);
    compare("proposed", &long);
}
