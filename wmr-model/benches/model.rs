//! The mathematics alone (no FMI): one plant step of 1 ms, one controller sample, and the fuzzy
//! part of a sample (basis (8), g_hat (12), adaptation (19)) on each path the host has.
//! `cargo bench -p wmr-model`
use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use wmr_model::controller::{Controller, ControllerParams};
use wmr_model::fuzzy::{FuzzySets, Law, Path, RuleBase};
use wmr_model::plant::{Plant, PlantParams};

fn benches(c: &mut Criterion) {
    let mut plant = Plant::new(PlantParams::default(), 0.0).unwrap();
    c.bench_function("rust/plant step 1 ms (4 RK4 sub-steps)", |b| {
        b.iter(|| plant.step(black_box([1.0, 0.5]), 1e-3))
    });

    let mut plant = Plant::new(PlantParams::default(), 0.0).unwrap();
    let mut ctrl = Controller::new(ControllerParams::default(), 0.0, plant.pose()).unwrap();
    // Warm into the steady part of the run so the numbers are typical.
    for _ in 0..5000 {
        let ev = ctrl.step(plant.pose(), 1e-3);
        plant.step(ev.u, 1e-3);
    }
    let pose = plant.pose();
    c.bench_function(
        "rust/controller sample 1 ms (evaluate + Euler update)",
        |b| {
            b.iter(|| {
                // Same measurement every time: the state keeps moving, the cost is that of a sample.
                black_box(ctrl.step(black_box(pose), 1e-3))
            })
        },
    );

    let sets = FuzzySets::default();
    let inputs = [0.3, -0.7, 5.1, 0.5, 1.0, 0.01];
    for path in [Path::Baseline, Path::Avx2] {
        if !path.available() {
            continue;
        }
        let mut rules = RuleBase::new(0.01);
        c.bench_function(
            &format!("rust/fuzzy basis + g_hat + adaptation (729 + 243 rules), {path:?} path"),
            |b| {
                b.iter(|| {
                    let g = rules.evaluate_on(path, &sets, black_box(&inputs));
                    rules.schedule(Law::Eq19, 1e-3, [0.5; 2], [0.1; 2], [0.5, 1.0]);
                    black_box(g)
                })
            },
        );
    }
}

criterion_group! {
    name = model;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(model);
