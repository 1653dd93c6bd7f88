//! `wmr-cosim`: a system of `systems/` (by default the closed loop of section V) on the real
//! `.fmu` files through the `fmi` crate, with the options of the fmpy master.
//!
//!     cargo run --release --bin wmr-cosim -- [--stop 20] [--step 1e-3] [--config proposed|ism|hgo]
//!                                            [--set plant.NAME=VALUE ...] [--out DIR] [--fmu-dir target/fmu]
//!                                            [--system systems/wmr_closed_loop.toml]
//!                                            [--ssp target/fmu/wmr_closed_loop.ssp [--parameter-set ism]]
//!                                            [--scheme gauss-seidel|jacobi|jacobi-reread]
//!                                            [--realtime [--speed X] [--progress]]
//!                                            [--interface cs|me|se] [--scenario FILE]
//!     wmr-cosim --serve [ADDR] [--fmu-dir DIR] [--out DIR]
//!     wmr-cosim --batch [--system FILE | --ssp FILE] [--fmu-dir DIR]
//!     wmr-cosim --plan [the options of a run]
//!     wmr-cosim --describe [--system FILE | --ssp FILE]
//!     wmr-cosim --metrics [--errors] [--against CONFIG] [--out DIR] < signals
//!     wmr-cosim --claims
//!
//! `--config` (or `--parameter-set`) names a parameter set of the system; with `--ssp` the
//! system, its FMUs and its parameter sets (the SSV files) come from the SSP archive.
//! `--scheme jacobi` reads every output before it sets any input (as masters that step all FMUs
//! at once do); `jacobi-reread` then reads every output again. `--realtime` paces the
//! communication points to wall-clock deadlines (`--speed` times real time) and reports the
//! deadline misses and the lateness at the end (and every second with `--progress`).
//! `--scenario FILE` plays a scenario file in the OSP/libcosim format at the communication
//! points (see `scenario/`), checked whole before the run, and writes DIR/scenario.json.
//!
//! `--interface me` runs the system as one continuous-time model through every FMU's Model
//! Exchange interface, integrated by RK4 at the fixed step `--step` (see `model_exchange.rs`);
//! `cs` (Co-Simulation, the default) steps the FMUs. `--interface se` runs every FMU with FMI 3.0
//! Scheduled Execution (the controllers) as a task: its periodic clock's interval set to
//! `--step` (a `constant` clock's must equal it), a clock update from the FMU an error, its
//! partition activated at each communication point after its inputs are set, Gauss-Seidel; the
//! other FMUs step as in Co-Simulation. Its FMUs come from `<fmu-dir>/fmi3` (the FMI 3.0
//! builds) unless `--fmu-dir` is given.
//!
//! `--serve [ADDR]` serves the bench console on ADDR (127.0.0.1:8337 by default; see
//! `console/`): the systems of systems/, the scenarios of scenarios/, the page of web/, each
//! run written to `--out` (results/console by default)/<run id>.
//!
//! `--batch` answers run requests (JSON lines on standard input) over one set of instances,
//! reset between runs: the engine of `python -m wmrharness sweep` (see `batch.rs`). `--plan`
//! prints the run the other options describe, resolved (see `plan.rs`): what the fmpy master
//! makes its calls from. `--describe` prints the system file as JSON (see `describe.rs`).
//! `--metrics` measures the signals of a run made elsewhere (the fmpy master's), given on
//! standard input in the form of `trace.rs`, and prints its metrics (with `--errors` also the
//! error signals e1, e2, e3, max |e_i|, max |e_theta_i|); with `--out DIR` it writes DIR as a run
//! does. `--against CONFIG` adds the run against what section V reports for configuration
//! CONFIG, whose claims `--claims` prints.
//!
//! Writes DIR/signals.csv and DIR/metrics.json (the fmpy master's are written here too, by
//! `--metrics --out`), and prints the metrics and the wall time. Bad input: a one-line error, exit code 2, nothing written.
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use wmr_cosim::{Fmu, UsageError, write_run};
use wmr_system::{Scheme, System};

struct Args {
    stop: f64,
    step: f64,
    config: String,
    sets: Vec<String>,
    out: PathBuf,
    fmu_dir: PathBuf,
    system: Option<PathBuf>,
    ssp: Option<PathBuf>,
    scenario: Option<PathBuf>,
    /// `--serve [ADDR]`: the console's address.
    serve: Option<String>,
    scheme: Scheme,
    realtime: bool,
    speed: f64,
    progress: bool,
    batch: bool,
    plan: bool,
    describe: bool,
    metrics: bool,
    errors: bool,
    claims: bool,
    against: Option<String>,
    out_given: bool,
    model_exchange: bool,
    scheduled: bool,
    fmu_dir_given: bool,
    scheme_given: bool,
}

fn parse() -> Result<Args, UsageError> {
    let mut a = Args {
        stop: 20.0,
        step: 1e-3,
        config: "proposed".into(),
        sets: vec![],
        out: PathBuf::from("results/rust-run"),
        fmu_dir: PathBuf::from("target/fmu"),
        system: None,
        ssp: None,
        scenario: None,
        serve: None,
        scheme: Scheme::GaussSeidel,
        realtime: false,
        speed: 1.0,
        progress: false,
        batch: false,
        plan: false,
        describe: false,
        metrics: false,
        errors: false,
        claims: false,
        against: None,
        out_given: false,
        model_exchange: false,
        scheduled: false,
        fmu_dir_given: false,
        scheme_given: false,
    };
    let mut it = std::env::args().skip(1).peekable();
    while let Some(flag) = it.next() {
        if flag == "--serve" {
            // The address is optional: loopback by default.
            a.serve = Some(match it.peek() {
                Some(v) if !v.starts_with("--") => it.next().unwrap_or_default(),
                _ => "127.0.0.1:8337".into(),
            });
            continue;
        }
        let switch = match flag.as_str() {
            "--realtime" => Some(&mut a.realtime),
            "--progress" => Some(&mut a.progress),
            "--batch" => Some(&mut a.batch),
            "--plan" => Some(&mut a.plan),
            "--describe" => Some(&mut a.describe),
            "--metrics" => Some(&mut a.metrics),
            "--errors" => Some(&mut a.errors),
            "--claims" => Some(&mut a.claims),
            _ => None,
        };
        if let Some(on) = switch {
            *on = true;
            continue;
        }
        if flag == "-h" || flag == "--help" {
            println!(
                "usage: wmr-cosim [--stop S] [--step H] [--config PARAMETER_SET] [--set COMPONENT.NAME=VALUE]... [--out DIR] [--fmu-dir DIR] [--system FILE.toml | --ssp FILE.ssp [--parameter-set NAME]] [--scheme gauss-seidel|jacobi|jacobi-reread] [--realtime [--speed X] [--progress]] [--interface cs|me|se] [--scenario FILE.json|FILE.yml]\n       wmr-cosim --serve [ADDR] [--fmu-dir DIR] [--out DIR]   (the bench console, loopback 127.0.0.1:8337 by default)\n       wmr-cosim --batch [--system FILE.toml | --ssp FILE.ssp] [--fmu-dir DIR]   (run requests as JSON lines on stdin)\n       wmr-cosim --plan [the options of a run]   (the run resolved as JSON, for the fmpy master)\n       wmr-cosim --describe [--system FILE.toml | --ssp FILE.ssp]   (the system as JSON)\n       wmr-cosim --metrics [--errors] [--against CONFIG] [--out DIR] < SIGNALS   (a run made elsewhere measured)\n       wmr-cosim --claims   (what section V reports, per configuration)"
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
            "--config" | "--parameter-set" => a.config = value()?,
            "--ssp" => a.ssp = Some(value()?.into()),
            "--set" => a.sets.push(value()?),
            "--out" => {
                a.out = value()?.into();
                a.out_given = true;
            }
            "--against" => a.against = Some(value()?),
            "--fmu-dir" => {
                a.fmu_dir = value()?.into();
                a.fmu_dir_given = true;
            }
            "--system" => a.system = Some(value()?.into()),
            "--scenario" => a.scenario = Some(value()?.into()),
            "--scheme" => {
                a.scheme = value()?.parse().map_err(UsageError)?;
                a.scheme_given = true;
            }
            "--interface" => {
                (a.model_exchange, a.scheduled) = match value()?.as_str() {
                    "cs" => (false, false),
                    "me" => (true, false),
                    "se" => (false, true),
                    other => {
                        return Err(UsageError(format!(
                            "--interface {other:?}: cs (Co-Simulation), me (Model Exchange) or se (Scheduled Execution)"
                        )));
                    }
                }
            }
            "--speed" => {
                a.speed = number(value()?, "--speed")?;
                if !(a.speed.is_finite() && a.speed > 0.0) {
                    return Err(UsageError(format!(
                        "--speed {}: must be a positive number",
                        a.speed
                    )));
                }
            }
            _ => return Err(UsageError(format!("unknown option {flag:?} (see --help)"))),
        }
    }
    Ok(a)
}

/// `--metrics`: the signals on standard input measured, and with `--out` written as a run.
fn measure_stdin(a: &Args) -> Result<(), UsageError> {
    let trace = wmr_cosim::Trace::read_from(std::io::stdin().lock())?;
    let against = a.against.as_deref();
    let measured = if a.out_given {
        write_run(&trace, &a.out, against)?
    } else {
        wmr_cosim::measure(&trace, against)?
    };
    let mut answer = serde_json::json!({ "metrics": measured.metrics });
    if a.errors {
        let e = measured.errors;
        answer["errors"] = serde_json::json!({
            "e1": e.e[0], "e2": e.e[1], "e3": e.e[2],
            "e_max": e.e_max, "e_theta_max": e.e_theta_max,
        });
    }
    println!("{answer}");
    Ok(())
}

fn main_() -> Result<(), UsageError> {
    let a = parse()?;
    if a.claims {
        println!("{}", wmr_cosim::claims());
        return Ok(());
    }
    if a.metrics {
        return measure_stdin(&a);
    }
    if let Some(addr) = &a.serve {
        let addr: std::net::SocketAddr = addr.parse().map_err(|_| {
            UsageError(format!(
                "--serve {addr:?}: an address and port such as 127.0.0.1:8337"
            ))
        })?;
        let roots = wmr_cosim::console::Roots {
            systems: PathBuf::from("systems"),
            scenarios: PathBuf::from("scenarios"),
            fmu_dir: a.fmu_dir.clone(),
            web: PathBuf::from("web"),
            out: if a.out_given {
                a.out.clone()
            } else {
                PathBuf::from("results/console")
            },
        };
        return wmr_cosim::console::serve(addr, roots);
    }
    let loaded;
    let from_ssp;
    let mut fmu_dir = a.fmu_dir.clone();
    let system = match (&a.system, &a.ssp) {
        (Some(_), Some(_)) => {
            return Err(UsageError("give --system or --ssp, not both".into()));
        }
        (None, Some(path)) => {
            from_ssp = wmr_cosim::ssp::read_ssp(path).map_err(UsageError)?;
            fmu_dir = from_ssp.fmu_dir.clone();
            &from_ssp.system
        }
        (None, None) => System::closed_loop(),
        (Some(path), None) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
            loaded = System::from_toml(&text)
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
            &loaded
        }
    };
    if a.describe {
        println!("{}", wmr_cosim::describe::describe(system));
        return Ok(());
    }
    if a.scheduled && !a.fmu_dir_given && a.ssp.is_none() {
        // Scheduled Execution is FMI 3.0's: the FMI 3.0 builds.
        fmu_dir = fmu_dir.join("fmi3");
    }
    let fmus = Fmu::open_all(system, &fmu_dir)?;
    if a.scheduled {
        let other = [(a.plan, "--plan"), (a.batch, "--batch")];
        if let Some((_, flag)) = other.iter().find(|(on, _)| *on) {
            return Err(UsageError(format!(
                "{flag} is for Co-Simulation runs; --interface se runs one system with its tasks scheduled"
            )));
        }
    }
    let scenario = match &a.scenario {
        Some(path) => {
            let other = [
                (a.plan, "--plan"),
                (a.batch, "--batch"),
                (a.model_exchange, "--interface me"),
            ];
            if let Some((_, flag)) = other.iter().find(|(on, _)| *on) {
                return Err(UsageError(format!(
                    "--scenario plays at the communication points of one co-simulation run; not with {flag}"
                )));
            }
            Some(wmr_cosim::scenario::Scenario::load(path, system, &fmus)?)
        }
        None => None,
    };
    if a.model_exchange {
        let other = [
            (a.plan, "--plan"),
            (a.batch, "--batch"),
            (a.realtime, "--realtime"),
            (a.scheme_given, "--scheme"),
        ];
        if let Some((_, flag)) = other.iter().find(|(on, _)| *on) {
            return Err(UsageError(format!(
                "{flag} is for Co-Simulation runs; --interface me integrates every FMU's states together (no scheme, no pacing)"
            )));
        }
        let started = Instant::now();
        let trace =
            wmr_cosim::model_exchange::run(system, &fmus, a.stop, a.step, &a.config, &a.sets)?;
        let wall = started.elapsed().as_secs_f64();
        return report(&trace, &a, None, wall).map(|_| ());
    }
    if a.plan {
        let p = wmr_cosim::plan::plan(system, &fmus, a.stop, a.step, a.scheme, &a.config, &a.sets)?;
        println!("{p}");
        return Ok(());
    }
    if a.batch {
        let stdin = std::io::stdin().lock();
        let stdout = std::io::stdout().lock();
        return wmr_cosim::batch::serve(system, &fmus, stdin, stdout)
            .map_err(|e| UsageError(format!("--batch: {e}")));
    }
    let started = Instant::now();
    let pacer = a.realtime.then(|| {
        let points = (a.stop / a.step).round() as usize + 1;
        wmr_cosim::pacing::Pacer::new(a.speed, a.step, points, a.progress)
    });
    let run = wmr_cosim::Tasks {
        scheduled: a.scheduled,
        scheme: a.scheme,
    };
    let (trace, pacer) = wmr_cosim::run_as(
        system,
        &fmus,
        (a.stop, a.step),
        run,
        (&a.config, &a.sets, scenario.as_ref()),
        pacer,
    )?;
    let wall = started.elapsed().as_secs_f64();
    let measured = report(&trace, &a, pacer.as_ref(), wall)?;
    if let Some(sc) = &scenario {
        let r = wmr_cosim::scenario::report(sc, &trace, &measured)?;
        let path = a.out.join("scenario.json");
        std::fs::write(&path, serde_json::to_string_pretty(&r).unwrap() + "\n")
            .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
        for e in r["events"].as_array().into_iter().flatten() {
            eprintln!(
                "scenario: from t = {} s ({}): max |e_i| {:.3e}, {}, peak |u| {:.2} V",
                e["time"],
                e["actions"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|x| x.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                e["peak_e"].as_f64().unwrap_or(f64::NAN),
                match e["back_in_bound_after"].as_f64() {
                    Some(s) => format!("back within {} after {s:.3} s", r["e_bound"]),
                    None => format!("still outside {} at t = {} s", r["e_bound"], e["until"]),
                },
                e["peak_u"].as_f64().unwrap_or(f64::NAN),
            );
        }
    }
    Ok(())
}

/// Writes the run to `--out` and prints its metrics and the wall time (and the pacer's summary).
fn report(
    trace: &wmr_cosim::Trace,
    a: &Args,
    pacer: Option<&wmr_cosim::pacing::Pacer>,
    wall: f64,
) -> Result<wmr_cosim::Measured, UsageError> {
    let measured = write_run(trace, &a.out, a.against.as_deref())?;
    println!(
        "{}",
        serde_json::to_string_pretty(&measured.metrics).unwrap()
    );
    let simulated = trace.t.last().copied().unwrap_or(0.0);
    if let Some(p) = pacer {
        eprintln!("{}", p.summary(simulated - trace.t[0]));
    }
    eprintln!(
        "simulated {simulated} s in {wall:.4} s of wall time: {:.0} x real time",
        simulated / wall
    );
    Ok(measured)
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
