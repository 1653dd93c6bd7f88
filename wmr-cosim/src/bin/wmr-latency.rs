//! `wmr-latency`: the controller's fmi2DoStep at h = 1 ms, 100,000 times in the closed loop with
//! the plant FMU (through the C ABI, via the `fmi` crate), each call timed on its own; prints
//! p50, p99, p99.9 and max in microseconds, and the same for the plant's fmi2DoStep and the
//! exchange of the system description (pose to the controller, voltages to the plant).
//!
//!     cargo run --release --bin wmr-latency -- [--steps 100000] [--fmu-dir target/fmu] [--windows]
//!
//! `--windows` adds the controller's figures per 10,000 steps, to tell a slow phase of the run
//! from machine noise.
use std::path::PathBuf;
use std::time::Instant;

use wmr_cosim::{Fmu, Read, Session};
use wmr_system::{Slave, System};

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
    let system = System::closed_loop();
    let fmus = Fmu::open_all(system, &dir).unwrap_or_else(|e| panic!("{e}"));
    let bindings = system.bindings("proposed", &[]).unwrap();
    // Only the connected outputs are read: the exchange is SetReal(pose) + GetReal(voltages)
    // for the controller and GetReal(pose) + SetReal(voltages) for the plant.
    let mut s = Session::start(system, &fmus, &bindings, None, Read::Connected)
        .unwrap_or_else(|e| panic!("{e}"));
    let (plant, ctrl) = (
        system.component_index("plant").unwrap(),
        system.component_index("controller").unwrap(),
    );
    let h = 1e-3;
    let (mut t_ctrl, mut t_plant, mut t_xchg) = (
        Vec::with_capacity(steps),
        Vec::with_capacity(steps),
        Vec::with_capacity(steps),
    );
    for k in 0..steps {
        let t = k as f64 * h;
        let a = Instant::now();
        s.members[ctrl].do_step(t, h).unwrap();
        let b = Instant::now();
        s.members[plant].do_step(t, h).unwrap();
        let d = Instant::now();
        s.exchange().unwrap();
        let e = Instant::now();
        t_ctrl.push((b - a).as_nanos() as u64);
        t_plant.push((d - b).as_nanos() as u64);
        t_xchg.push((e - d).as_nanos() as u64);
    }
    println!(
        "{steps} communication steps of 1 ms ({} s simulated), closed loop, proposed configuration",
        steps as f64 * h
    );
    report("controller fmi2DoStep", t_ctrl.clone());
    report("exchange (pose and voltages, both directions)", t_xchg);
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
