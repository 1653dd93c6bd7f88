//! One run of the console, on a thread of its own: the system's instances, the chosen
//! parameter set and scenario, the points paced in real time (or at a speed factor, or free),
//! the page's commands taken between points without waiting for them, and the signals
//! streamed decimated into a channel that never blocks the run.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use wmr_system::System;

use crate::members::{Calls, Recording};
use crate::pacing::Pacer;
use crate::scenario::{Event, Player, Scenario};
use crate::{Fmu, Read, Session, UsageError};

/// What a run is: the system (a file of the systems folder), its parameter set, a scenario (a
/// file of the scenarios folder) or none, how it is paced, and where its files go.
#[derive(Debug, Clone)]
pub struct Config {
    pub id: String,
    pub system: System,
    pub fmu_dir: PathBuf,
    pub parameter_set: String,
    /// A file of the scenarios folder (the server resolved its name there).
    pub scenario: Option<PathBuf>,
    /// Simulated seconds per wall-clock second; `None`: as fast as it goes.
    pub speed: Option<f64>,
    pub stop: f64,
    pub step: f64,
    pub out: PathBuf,
}

/// What the page asks of a running bench.
#[derive(Debug)]
pub enum Command {
    Pause,
    Resume,
    Stop,
    /// An action checked as a scenario's event; it acts at the next point.
    Act(Event),
}

/// Where the run's frames go: sent to every page connected (a page that falls behind misses
/// frames, the run never waits) and kept, the samples so far, for a page that connects later.
#[derive(Clone)]
pub struct Frames {
    pub live: tokio::sync::broadcast::Sender<Arc<str>>,
    pub history: Arc<Mutex<Vec<Arc<str>>>>,
}

impl Frames {
    pub fn send(&self, frame: serde_json::Value, keep: bool) {
        let text: Arc<str> = frame.to_string().into();
        if keep && let Ok(mut h) = self.history.lock() {
            h.push(text.clone());
        }
        // No page connected is no error.
        let _ = self.live.send(text);
    }
}

/// The signals the page plots, by their recorded names; a system without one shows none.
const SHOWN: [(&str, &str); 11] = [
    ("x", "x"),
    ("y", "y"),
    ("x_r", "controller.x_r"),
    ("y_r", "controller.y_r"),
    ("e1", "controller.e1"),
    ("e2", "controller.e2"),
    ("e3", "controller.e3"),
    ("u1", "controller.u1"),
    ("u2", "controller.u2"),
    ("v", "v"),
    ("omega", "omega"),
];

/// A batch of samples goes to the pages at least this often (wall clock).
const FLUSH: Duration = Duration::from_millis(50);
/// One sample per this much simulated time goes to the pages.
const SAMPLE: f64 = 0.01;

/// Runs `cfg` to its stop (or the page's stop), taking `commands`, sending `frames`: a
/// `started` frame, `samples` batches, an `applied` frame per action, and a final `done` (or
/// `failed`) frame. Writes signals.csv, metrics.json and actions.json (the scenario file that
/// plays the run again: the chosen scenario's events and the page's, at the points they acted)
/// into `cfg.out`.
pub fn run(cfg: Config, commands: Receiver<Command>, frames: Frames) {
    let id = cfg.id.clone();
    // Kept too: a page that connects after the run sees how it ended and its files.
    match run_(&cfg, &commands, &frames) {
        Ok(done) => frames.send(done, true),
        Err(e) => frames.send(
            serde_json::json!({ "type": "failed", "run": id, "message": e.0 }),
            true,
        ),
    }
}

fn run_(
    cfg: &Config,
    commands: &Receiver<Command>,
    frames: &Frames,
) -> Result<serde_json::Value, UsageError> {
    let system = &cfg.system;
    let fmus = Fmu::open_all(system, &cfg.fmu_dir)?;
    let (bindings, times) = crate::prepare(system, cfg.stop, cfg.step, &cfg.parameter_set, &[])?;
    // The page's actions act until the stop: the scenario's end moves there if it is earlier.
    let chosen = match &cfg.scenario {
        Some(path) => Some(Scenario::load(path, system, &fmus)?),
        None => None,
    };
    let mut scenario = chosen.clone().unwrap_or_else(|| Scenario {
        file: "(none)".into(),
        description: None,
        events: vec![],
        end: cfg.stop,
    });
    scenario.end = scenario.end.max(cfg.stop);
    scenario.check(system, &fmus, &bindings)?;
    let mut s = Session::new(system, &fmus, Read::All)?;
    s.initialize(system, &fmus, &bindings, Some(cfg.stop))?;
    let mut player = Player::new(&scenario, system, &fmus, &bindings, &s.wiring)?;
    let names = crate::signal_names(system, &s.read);
    let column = |name: &str| names.iter().position(|n| n == name);
    let shown: Vec<(&str, Option<usize>)> = SHOWN.iter().map(|(k, n)| (*k, column(n))).collect();
    // Where a recorded column sits: (component, index among its outputs).
    let mut at = Vec::new();
    for (i, outs) in s.read.iter().enumerate() {
        for k in 0..outs.len() {
            at.push((i, k));
        }
    }
    let saturated = system
        .components
        .iter()
        .position(|c| c.fmu == "wmr_plant")
        .and_then(|i| fmus[i].try_vr("saturated").ok().map(|vr| (i, vr)));
    frames.send(
        serde_json::json!({
            "type": "started", "run": cfg.id, "system": system.name,
            "parameter_set": cfg.parameter_set, "scenario": chosen.as_ref().map(|s| &s.file),
            "speed": cfg.speed, "stop": cfg.stop, "step": cfg.step,
        }),
        true,
    );
    let t0 = system.experiment.start;
    let mut pacer = cfg
        .speed
        .map(|x| Pacer::new(x, cfg.step, times.len(), false));
    let mut rec = Recording::new(&s.read, times.len());
    let every = ((SAMPLE / cfg.step).round() as usize).max(1);
    let mut batch = Batch::new(&shown);
    let mut flushed = Instant::now();
    let mut live: Vec<Event> = Vec::new();
    let mut applied: Vec<Event> = Vec::new();
    let mut stopped_at = None;
    for (k, &t) in times.iter().enumerate() {
        loop {
            match commands.try_recv() {
                Ok(Command::Pause) => {
                    frames.send(serde_json::json!({ "type": "paused", "t": t }), true);
                    let paused = Instant::now();
                    if wait_for_resume(commands, &mut live)? {
                        stopped_at = Some(t);
                    }
                    if let Some(p) = pacer.as_mut() {
                        p.paused_for(paused.elapsed());
                    }
                    frames.send(serde_json::json!({ "type": "resumed", "t": t }), true);
                }
                Ok(Command::Resume) => {}
                Ok(Command::Stop) => stopped_at = Some(t),
                Ok(Command::Act(e)) => live.push(e),
                Err(_) => break,
            }
            if stopped_at.is_some() {
                break;
            }
        }
        if let Some(p) = pacer.as_mut() {
            p.wait(t, t0);
        }
        for m in &mut s.members {
            m.inst.tick(t);
        }
        s.exchange()?;
        s.time = t;
        rec.sample(&s.wiring);
        if k % every == 0 || k + 1 == times.len() || stopped_at.is_some() {
            let flag = match saturated {
                Some((i, vr)) => s.members[i].inst.get_boolean(vr).unwrap_or(false),
                None => false,
            };
            batch.push(t, &shown, &at, &s.wiring, flag);
        }
        if flushed.elapsed() >= FLUSH || k + 1 == times.len() || stopped_at.is_some() {
            frames.send(batch.take(), true);
            flushed = Instant::now();
        }
        if k + 1 == times.len() || stopped_at.is_some() {
            break;
        }
        player.at(t, &mut s.members, &s.wiring)?;
        for e in live.drain(..) {
            let original = crate::scenario::original(&e, system, &fmus, &bindings)?;
            let acted = player.act_live(t, e, original, &mut s.members, &s.wiring)?;
            frames.send(
                serde_json::json!({ "type": "applied", "t": t, "action": acted.text() }),
                true,
            );
            applied.push(acted);
        }
        s.step(t, cfg.step)?;
    }
    s.terminate();
    let reached = s.time;
    let n = times.iter().take_while(|&&t| t <= reached).count();
    let trace = rec.trace(system, &s.read, times[..n].to_vec());
    let measured = crate::write_run(&trace, &cfg.out, None)?;
    // The file that plays this run again: the scenario's events and the page's, in time order
    // (a page's action after the scenario's of the same point, as it acted).
    let mut replay = scenario.clone();
    replay.events.extend(applied.iter().cloned());
    replay.events.sort_by(|a, b| a.time.total_cmp(&b.time));
    replay.description = Some(format!(
        "The console's run {} of {} (parameter set {}, stop {} s): {}",
        cfg.id,
        system.name,
        cfg.parameter_set,
        cfg.stop,
        match &chosen {
            Some(sc) => format!("the scenario {} and the page's actions", sc.file),
            None => "the page's actions".into(),
        }
    ));
    let actions = cfg.out.join("actions.json");
    std::fs::write(
        &actions,
        serde_json::to_string_pretty(&replay.to_json()).unwrap() + "\n",
    )
    .map_err(|e| UsageError(format!("{}: {e}", actions.display())))?;
    let misses = pacer.as_ref().map(Pacer::misses);
    let summary = pacer.as_ref().map(|p| p.summary(reached - t0));
    Ok(serde_json::json!({
        "type": "done", "run": cfg.id, "stopped": stopped_at.is_some(), "t": reached,
        "points": n, "deadline_misses": misses, "pacing": summary,
        "metrics": measured.metrics,
        "files": ["signals.csv", "metrics.json", "actions.json"],
    }))
}

/// Paused: takes the page's commands until it resumes (false) or stops (true); actions sent
/// meanwhile act at the next point.
fn wait_for_resume(
    commands: &Receiver<Command>,
    live: &mut Vec<Event>,
) -> Result<bool, UsageError> {
    loop {
        match commands.recv_timeout(Duration::from_millis(200)) {
            Ok(Command::Resume) => return Ok(false),
            Ok(Command::Stop) => return Ok(true),
            Ok(Command::Act(e)) => live.push(e),
            Ok(Command::Pause) | Err(RecvTimeoutError::Timeout) => {}
            // The server is gone: end the run as a stop would.
            Err(RecvTimeoutError::Disconnected) => return Ok(true),
        }
    }
}

/// The samples gathered since the last frame, one array per shown signal.
struct Batch {
    t: Vec<f64>,
    values: Vec<Vec<f64>>,
    saturated: Vec<bool>,
    keys: Vec<&'static str>,
}

impl Batch {
    fn new(shown: &[(&'static str, Option<usize>)]) -> Self {
        Batch {
            t: vec![],
            values: vec![vec![]; shown.len()],
            saturated: vec![],
            keys: shown.iter().map(|(k, _)| *k).collect(),
        }
    }

    fn push(
        &mut self,
        t: f64,
        shown: &[(&str, Option<usize>)],
        at: &[(usize, usize)],
        wiring: &wmr_system::Wiring,
        saturated: bool,
    ) {
        self.t.push(t);
        for (values, (_, column)) in self.values.iter_mut().zip(shown) {
            let v = column.map_or(f64::NAN, |j| {
                let (i, k) = at[j];
                wiring.outputs(i)[k]
            });
            values.push(v);
        }
        self.saturated.push(saturated);
    }

    fn take(&mut self) -> serde_json::Value {
        let mut frame = serde_json::json!({ "type": "samples", "t": std::mem::take(&mut self.t) });
        for (key, values) in self.keys.iter().zip(&mut self.values) {
            // NaN (a signal this system lacks) is no JSON number: null.
            frame[*key] = std::mem::take(values)
                .into_iter()
                .map(|v| {
                    if v.is_finite() {
                        serde_json::json!(v)
                    } else {
                        serde_json::Value::Null
                    }
                })
                .collect();
        }
        frame["saturated"] = std::mem::take(&mut self.saturated).into();
        frame
    }
}
