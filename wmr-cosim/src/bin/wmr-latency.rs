//! `wmr-latency`: the controller's fmi2DoStep at h = 1 ms, 100,000 times in the closed loop with
//! the plant FMU (through the C ABI, via the `fmi` crate), each call timed on its own; prints
//! p50, p99, p99.9 and max in microseconds, and the same for the plant's fmi2DoStep and the
//! controller's exchange (fmi2SetReal of the pose + fmi2GetReal of the voltages).
//!
//!     cargo run --release --bin wmr-latency -- [--steps 100000] [--fmu-dir target/fmu] [--windows]
//!
//! `--windows` adds the controller's figures per 10,000 steps, to tell a slow phase of the run
//! from machine noise.
use std::path::PathBuf;
use std::time::Instant;

use fmi::fmi2::instance::{CoSimulation, Common};
use wmr_cosim::Fmu;

fn report(name: &str, mut ns: Vec<u64>) {
    ns.sort_unstable();
    let q =
        |p: f64| ns[((ns.len() as f64 * p).ceil() as usize).clamp(1, ns.len()) - 1] as f64 / 1e3;
    println!(
        "{name:<52} p50 {:>7.2} us  p99 {:>7.2} us  p99.9 {:>7.2} us  max {:>8.2} us  (n = {})",
        q(0.5),
        q(0.99),
        q(0.999),
        *ns.last().unwrap() as f64 / 1e3,
        ns.len()
    );
}

fn main() {
    let mut steps = 100_000usize;
    let mut dir = PathBuf::from("target/fmu");
    let mut windows = false;
    let mut it = std::env::args().skip(1);
    while let Some(f) = it.next() {
        if f == "--windows" {
            windows = true;
            continue;
        }
        match (f.as_str(), it.next()) {
            ("--steps", Some(v)) => steps = v.parse().expect("--steps must be an integer"),
            ("--fmu-dir", Some(v)) => dir = v.into(),
            _ => {
                eprintln!("usage: wmr-latency [--steps N] [--fmu-dir DIR] [--windows]");
                std::process::exit(2);
            }
        }
    }
    let plant = Fmu::open(&dir.join("wmr_plant.fmu")).unwrap_or_else(|e| panic!("{e}"));
    let ctrl = Fmu::open(&dir.join("wmr_controller.fmu")).unwrap_or_else(|e| panic!("{e}"));
    let mut p = plant.import.instantiate_cs("plant", false, true).unwrap();
    let mut c = ctrl
        .import
        .instantiate_cs("controller", false, true)
        .unwrap();
    let (pose_p, u_p) = (
        [plant.vr("x"), plant.vr("y"), plant.vr("phi")],
        [plant.vr("u1"), plant.vr("u2")],
    );
    let (pose_c, u_c) = (
        [ctrl.vr("x"), ctrl.vr("y"), ctrl.vr("phi")],
        [ctrl.vr("u1"), ctrl.vr("u2")],
    );
    let (mut pose, mut u) = ([0.0; 3], [0.0; 2]);
    for f in [&mut p, &mut c] {
        f.setup_experiment(None, 0.0, None).unwrap();
        f.enter_initialization_mode().unwrap();
    }
    p.get_real(&pose_p, &mut pose).unwrap();
    c.set_real(&pose_c, &pose).unwrap();
    c.get_real(&u_c, &mut u).unwrap();
    p.set_real(&u_p, &u).unwrap();
    p.exit_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap();
    let h = 1e-3;
    let (mut t_ctrl, mut t_plant, mut t_xchg) = (
        Vec::with_capacity(steps),
        Vec::with_capacity(steps),
        Vec::with_capacity(steps),
    );
    for k in 0..steps {
        let t = k as f64 * h;
        let a = Instant::now();
        c.do_step(t, h, true).unwrap();
        let b = Instant::now();
        p.do_step(t, h, true).unwrap();
        let d = Instant::now();
        p.get_real(&pose_p, &mut pose).unwrap();
        let e = Instant::now();
        c.set_real(&pose_c, &pose).unwrap();
        c.get_real(&u_c, &mut u).unwrap();
        let f = Instant::now();
        p.set_real(&u_p, &u).unwrap();
        t_ctrl.push((b - a).as_nanos() as u64);
        t_plant.push((d - b).as_nanos() as u64);
        t_xchg.push((f - e).as_nanos() as u64);
    }
    println!(
        "{steps} communication steps of 1 ms ({} s simulated), closed loop, proposed configuration",
        steps as f64 * h
    );
    report("controller fmi2DoStep", t_ctrl.clone());
    report("controller fmi2SetReal(pose) + fmi2GetReal(u1, u2)", t_xchg);
    report("plant fmi2DoStep", t_plant);
    if windows {
        for (w, chunk) in t_ctrl.chunks(10_000).enumerate() {
            report(
                &format!(
                    "controller fmi2DoStep, steps {}..{}",
                    w * 10_000,
                    w * 10_000 + chunk.len()
                ),
                chunk.to_vec(),
            );
        }
    }
}
