//! The commands of a page: start a run, pause, resume, stop it, act on it. Every name is one
//! the console listed; every action is checked as a scenario's event is.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use super::bench::{self, Command, Config};
use super::{App, Running};
use crate::UsageError;
use crate::scenario::Scenario;

/// One command of a page: start, pause, resume, stop, act. An answer for the page alone, if
/// any (what every page should see comes as a frame of the run).
pub(super) async fn command(
    app: &Arc<App>,
    text: &str,
) -> Result<Option<serde_json::Value>, UsageError> {
    let msg: serde_json::Value =
        serde_json::from_str(text).map_err(|e| UsageError(format!("a command: {e}")))?;
    let cmd = msg["cmd"].as_str().unwrap_or("");
    match cmd {
        "start" => {
            start(app, &msg).map(|id| Some(serde_json::json!({ "type": "accepted", "run": id })))
        }
        "pause" | "resume" | "stop" => {
            let c = match cmd {
                "pause" => Command::Pause,
                "resume" => Command::Resume,
                _ => Command::Stop,
            };
            send(app, c).map(|()| None)
        }
        "act" => {
            let app = app.clone();
            let action = msg["action"].clone();
            let checked = tokio::task::spawn_blocking(move || check_action(&app, &action))
                .await
                .map_err(|e| UsageError(format!("the action: {e}")))??;
            Ok(Some(
                serde_json::json!({ "type": "accepted", "action": checked }),
            ))
        }
        other => Err(UsageError(format!(
            "unknown command {other:?} (start, pause, resume, stop, act)"
        ))),
    }
}

/// The console's shared state, or an error if a thread panicked while holding it.
fn lock<T>(m: &Mutex<T>) -> Result<MutexGuard<'_, T>, UsageError> {
    m.lock()
        .map_err(|_| UsageError("the console is broken".into()))
}

fn send(app: &App, c: Command) -> Result<(), UsageError> {
    let running = lock(&app.running)?;
    match running.as_ref() {
        Some(r) => r
            .commands
            .send(c)
            .map_err(|_| UsageError("the run has ended".into())),
        None => Err(UsageError("no run is going on: start one".into())),
    }
}

/// A page's start: every choice by a name this server listed, the pacing a positive speed or
/// free, the stop a time after the start.
fn start(app: &Arc<App>, msg: &serde_json::Value) -> Result<String, UsageError> {
    let name = msg["system"].as_str().unwrap_or("");
    let choice = app.systems.get(name).ok_or_else(|| {
        UsageError(format!(
            "unknown system {name:?} (one of {})",
            app.systems.keys().cloned().collect::<Vec<_>>().join(", ")
        ))
    })?;
    let system = &choice.system;
    let set = msg["parameter_set"].as_str().unwrap_or("");
    system.parameter_set(set).map_err(UsageError)?;
    let scenario = match msg["scenario"].as_str() {
        None | Some("") => None,
        Some(s) => Some(app.scenarios.get(s).cloned().ok_or_else(|| {
            UsageError(format!(
                "unknown scenario {s:?} (one of {})",
                app.scenarios.keys().cloned().collect::<Vec<_>>().join(", ")
            ))
        })?),
    };
    let speed = match &msg["speed"] {
        serde_json::Value::Null => None,
        v => match v.as_f64() {
            Some(x) if x.is_finite() && x > 0.0 && x <= 1000.0 => Some(x),
            _ => {
                return Err(UsageError(format!(
                    "speed {v}: a positive factor up to 1000, or null to run free"
                )));
            }
        },
    };
    let stop = msg["stop"].as_f64().unwrap_or(system.experiment.stop);
    crate::check_times(system, stop, system.experiment.step)?;
    if stop - system.experiment.start > 3600.0 {
        return Err(UsageError(format!(
            "stop {stop}: the console runs at most an hour"
        )));
    }
    let mut running = lock(&app.running)?;
    if let Some(r) = running.as_ref()
        && !r.ended.load(Ordering::Acquire)
    {
        return Err(UsageError(format!(
            "run {} is going on: stop it first",
            r.id
        )));
    }
    let n = app.next.fetch_add(1, Ordering::Relaxed);
    let id = format!("run{n}");
    let out = app.roots.out.join(&id);
    let cfg = Config {
        id: id.clone(),
        system: system.clone(),
        fmu_dir: app.roots.fmu_dir.clone(),
        parameter_set: set.to_string(),
        scenario,
        speed,
        stop,
        step: system.experiment.step,
        out: out.clone(),
    };
    let (tx, rx) = std::sync::mpsc::channel();
    if let Ok(mut h) = app.frames.history.lock() {
        h.clear();
    }
    let frames = app.frames.clone();
    let ended = Arc::new(AtomicBool::new(false));
    let flag = ended.clone();
    std::thread::Builder::new()
        .name(format!("bench-{id}"))
        .spawn(move || {
            // Set however the thread ends, a panic included: the next start is not refused.
            struct Ended(Arc<AtomicBool>);
            impl Drop for Ended {
                fn drop(&mut self) {
                    self.0.store(true, Ordering::Release);
                }
            }
            let _ended = Ended(flag);
            bench::run(cfg, rx, frames);
        })
        .map_err(|e| UsageError(format!("the run: {e}")))?;
    if let Ok(mut runs) = app.runs.lock() {
        runs.insert(id.clone(), out);
    }
    *running = Some(Running {
        id: id.clone(),
        system: name.to_string(),
        parameter_set: set.to_string(),
        commands: tx,
        actions: vec![],
        ended,
    });
    Ok(id)
}

/// A page's action, checked as a scenario's event (the declared range and type) and, replayed
/// after the page's earlier actions on a throwaway instance of the run's system, by the FMU's
/// own rules; then sent to the run.
fn check_action(app: &Arc<App>, action: &serde_json::Value) -> Result<String, UsageError> {
    let (system_name, set, earlier) = {
        let running = lock(&app.running)?;
        let r = running
            .as_ref()
            .ok_or_else(|| UsageError("no run is going on: start one".into()))?;
        (r.system.clone(), r.parameter_set.clone(), r.actions.clone())
    };
    let choice = &app.systems[&system_name];
    let system = &choice.system;
    let fmus = lock(&choice.fmus)?;
    let event = Scenario::action(action, system, &fmus)?;
    let mut events = earlier;
    events.push(event.clone());
    let trial = Scenario {
        file: "the page's actions".into(),
        description: None,
        events,
        end: f64::INFINITY,
    };
    let bindings = system.bindings(&set, &[]).map_err(UsageError)?;
    trial.check(system, &fmus, &bindings)?;
    drop(fmus);
    let mut running = lock(&app.running)?;
    let r = running
        .as_mut()
        .ok_or_else(|| UsageError("the run has ended".into()))?;
    r.commands
        .send(Command::Act(event.clone()))
        .map_err(|_| UsageError("the run has ended".into()))?;
    r.actions.push(event.clone());
    Ok(event.text())
}
