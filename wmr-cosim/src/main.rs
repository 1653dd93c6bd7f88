//! `wmr-cosim`: the closed loop of section V on the two real `.fmu` files through the `fmi`
//! crate, with the options of the fmpy master.
//!
//!     cargo run --release --bin wmr-cosim -- [--stop 20] [--step 1e-3] [--config proposed|ism|hgo]
//!                                            [--set plant.NAME=VALUE ...] [--out DIR] [--fmu-dir target/fmu]
//!
//! Writes DIR/signals.csv (the same text as the fmpy master's) and DIR/metrics.json, and prints
//! the metrics and the wall time. Bad input: a one-line error, exit code 2, nothing written.
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use wmr_cosim::{Fmu, UsageError, configuration, run, write_run};

struct Args {
    stop: f64,
    step: f64,
    config: String,
    sets: Vec<String>,
    out: PathBuf,
    fmu_dir: PathBuf,
}

fn parse() -> Result<Args, UsageError> {
    let mut a = Args {
        stop: 20.0,
        step: 1e-3,
        config: "proposed".into(),
        sets: vec![],
        out: PathBuf::from("results/rust-run"),
        fmu_dir: PathBuf::from("target/fmu"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "-h" || flag == "--help" {
            println!(
                "usage: wmr-cosim [--stop S] [--step H] [--config proposed|ism|hgo] [--set FMU.NAME=VALUE]... [--out DIR] [--fmu-dir DIR]"
            );
            std::process::exit(0);
        }
        let mut value = || {
            it.next()
                .ok_or_else(|| UsageError(format!("{flag} needs a value")))
        };
        let number = |s: String, f: &str| {
            s.parse::<f64>()
                .map_err(|_| UsageError(format!("{f} {s:?}: not a number")))
        };
        match flag.as_str() {
            "--stop" => a.stop = number(value()?, "--stop")?,
            "--step" => a.step = number(value()?, "--step")?,
            "--config" => a.config = value()?,
            "--set" => a.sets.push(value()?),
            "--out" => a.out = value()?.into(),
            "--fmu-dir" => a.fmu_dir = value()?.into(),
            _ => return Err(UsageError(format!("unknown option {flag:?} (see --help)"))),
        }
    }
    Ok(a)
}

fn main_() -> Result<(), UsageError> {
    let a = parse()?;
    let mut sets = configuration(&a.config)?;
    sets.extend(a.sets.iter().cloned());
    let plant = Fmu::open(&a.fmu_dir.join("wmr_plant.fmu"))?;
    let ctrl = Fmu::open(&a.fmu_dir.join("wmr_controller.fmu"))?;
    let started = Instant::now();
    let trace = run(&plant, &ctrl, a.stop, a.step, &sets)?;
    let wall = started.elapsed().as_secs_f64();
    let m = write_run(&trace, &a.out)?;
    println!("{}", serde_json::to_string_pretty(&m).unwrap());
    let simulated = trace.t.last().copied().unwrap_or(0.0);
    eprintln!(
        "simulated {simulated} s in {wall:.4} s of wall time: {:.0} x real time",
        simulated / wall
    );
    Ok(())
}

fn main() -> ExitCode {
    match main_() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
