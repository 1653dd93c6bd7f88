//! Scenario files in the format of the Open Simulation Platform's libcosim (JSON or YAML): a
//! `description`, `defaults` for the events' `model`, `variable` and `action`, the `events`
//! (each a `time`, a `model`, a `variable`, an `action` of `override`, `bias` or `reset`, and a
//! `value` for the first two) and the `end` time.
//!
//! What a run does with one, as libcosim's scenario manager does (docs/bench.md):
//! - An event acts at the first communication point t_k at or after its time (counted from the
//!   experiment's start, to the nanosecond), after the exchange there and before the step from
//!   t_k: the step from t_k is the first that sees it.
//! - `override` replaces the variable's value with `value`; `bias` adds `value` to it; `reset`
//!   gives it back. The value an action modifies (its original) is, for an input a connection
//!   feeds, the connected value at every point; for any other input or parameter, the value
//!   the run set before initialisation (the parameter set's, `--set`'s) or else the start
//!   value.
//! - From the first point at or after `end` on, once every event has acted, every variable a
//!   scenario modified has its original back.
//!
//! Only inputs and tunable parameters can be modified. A scenario is checked whole before the
//! run starts ([`Scenario::load`], [`Scenario::check`]): one error names the file, the event and
//! what was wrong, with the FMU's own reason for a value its rules refuse.

mod file;
mod player;

use std::path::Path;

use wmr_system::{Binding, System};

use crate::{Fmu, Session, UsageError, Value};
pub use player::{Player, original, report};

/// One scenario file, checked against a system and its FMUs.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file as the user named it (for messages).
    pub file: String,
    pub description: Option<String>,
    /// Every event, in the order of their times (events of one time in the file's order).
    pub events: Vec<Event>,
    /// After it, every modified variable has its original value back.
    pub end: f64,
}

/// One event of a scenario, resolved to a component's variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Its position in the file's `events`, from 1.
    pub n: usize,
    /// Seconds after the experiment's start.
    pub time: f64,
    pub component: usize,
    /// `component.variable`, as messages name it.
    pub name: String,
    pub vr: u32,
    pub kind: Kind,
    pub action: Action,
}

/// A modifiable variable's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// A value of a [`Kind`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Num {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    Override(Num),
    Bias(Num),
    Reset,
}

impl Num {
    fn value(self) -> Value {
        match self {
            Num::Real(x) => Value::Real(x),
            Num::Integer(i) => Value::Integer(i),
            Num::Boolean(b) => Value::Boolean(b),
        }
    }

    fn text(self) -> String {
        match self {
            Num::Real(x) => format!("{x}"),
            Num::Integer(i) => i.to_string(),
            Num::Boolean(b) => b.to_string(),
        }
    }
}

impl Action {
    /// The value the action gives a variable whose original value is `original` (a reset:
    /// the original itself).
    pub fn apply(self, original: Num) -> Num {
        match (self, original) {
            (Action::Override(v), _) => v,
            (Action::Bias(Num::Real(b)), Num::Real(x)) => Num::Real(x + b),
            (Action::Bias(Num::Integer(b)), Num::Integer(x)) => Num::Integer(x.saturating_add(b)),
            _ => original,
        }
    }

    fn text(self) -> String {
        match self {
            Action::Override(v) => format!("override {}", v.text()),
            Action::Bias(v) => format!("bias {}", v.text()),
            Action::Reset => "reset".into(),
        }
    }
}

impl Scenario {
    /// The scenario file at `path` (`.json`, or `.yml`/`.yaml`), read and resolved against
    /// `system` and its `fmus`: every event's model, variable, action and value of the right
    /// type and declared range, every time within [0, end]. The first thing wrong is the error.
    pub fn load(path: &Path, system: &System, fmus: &[Fmu]) -> Result<Scenario, UsageError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| UsageError(format!("--scenario {file}: {e}")))?;
        let yaml = matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("yml" | "yaml")
        );
        Scenario::parse(&file, &text, yaml, system, fmus)
    }

    /// [`Scenario::load`] of the text of a file named `file` (YAML if `yaml`, else JSON).
    pub fn parse(
        file: &str,
        text: &str,
        yaml: bool,
        system: &System,
        fmus: &[Fmu],
    ) -> Result<Scenario, UsageError> {
        let bad = |m: String| UsageError(format!("{file}: {m}"));
        let raw: file::RawScenario = if yaml {
            serde_yaml_ng::from_str(text).map_err(|e| bad(e.to_string()))?
        } else {
            serde_json::from_str(text).map_err(|e| bad(e.to_string()))?
        };
        let end = match raw.end {
            Some(end) if end.is_finite() && end > 0.0 => end,
            Some(end) => return Err(bad(format!("end = {end}: a positive number of seconds"))),
            // libcosim undoes a scenario without an end one step after its last event.
            None => {
                return Err(bad(
                    "no `end`: give the time (s) after which the variables get their original values back".into(),
                ));
            }
        };
        let mut events = raw
            .events
            .iter()
            .enumerate()
            .map(|(i, e)| {
                file::resolve(e, i + 1, &raw.defaults, end, system, fmus)
                    .map_err(|m| bad(format!("event {} (time {}): {m}", i + 1, e.time)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        events.sort_by(|a, b| a.time.total_cmp(&b.time));
        Ok(Scenario {
            file: file.to_string(),
            description: raw.description,
            events,
            end,
        })
    }

    /// Replays the scenario's changes of parameters and unconnected inputs, in time order, on
    /// instances of `system` initialised with `bindings`: a value the FMU's own rules refuse
    /// (I > m d^2 of a payload, say) is the error, naming the event, before the run starts.
    pub fn check(
        &self,
        system: &System,
        fmus: &[Fmu],
        bindings: &[Binding],
    ) -> Result<(), UsageError> {
        let mut s = Session::start(system, fmus, bindings, None, crate::Read::Connected)?;
        let mut player = Player::new(self, system, fmus, bindings, &s.wiring)?;
        for e in &self.events {
            // A connected input's value is known only during the run.
            if s.wiring.source(e.component, e.vr).is_some() {
                continue;
            }
            player.act(e, &mut s.members, &s.wiring).map_err(|m| {
                UsageError(format!(
                    "{}: event {} (time {}): {} {}: {}",
                    self.file,
                    e.n,
                    e.time,
                    e.name,
                    e.action.text(),
                    m.0
                ))
            })?;
        }
        s.terminate();
        Ok(())
    }

    /// One action given outside a file (the console's page): `action` is an event's object
    /// without its time (`model`, `variable`, `action`, `value`), checked as a file's event is
    /// (the FMU's own rules by [`Scenario::check`]).
    pub fn action(
        action: &serde_json::Value,
        system: &System,
        fmus: &[Fmu],
    ) -> Result<Event, UsageError> {
        let mut object = action.clone();
        if let Some(map) = object.as_object_mut() {
            map.insert("time".into(), 0.0.into());
        }
        let raw: file::RawEvent =
            serde_json::from_value(object).map_err(|e| UsageError(format!("the action: {e}")))?;
        let defaults = file::RawDefaults::default();
        file::resolve(&raw, 1, &defaults, f64::INFINITY, system, fmus)
            .map_err(|m| UsageError(format!("the action: {m}")))
    }

    /// The scenario as a file of the format (JSON), which plays it again.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "description": self.description,
            "events": self.events.iter().map(Event::to_json).collect::<Vec<_>>(),
            "end": self.end,
        })
    }
}

impl Event {
    /// The event as an entry of a file's `events`.
    pub fn to_json(&self) -> serde_json::Value {
        let (model, variable) = self.name.split_once('.').unwrap_or((&self.name, ""));
        let mut e = serde_json::json!({ "time": self.time, "model": model, "variable": variable });
        let value = |v: Num| match v {
            Num::Real(x) => serde_json::json!(x),
            Num::Integer(i) => serde_json::json!(i),
            Num::Boolean(b) => serde_json::json!(b),
        };
        let (action, v) = match self.action {
            Action::Override(v) => ("override", Some(v)),
            Action::Bias(v) => ("bias", Some(v)),
            Action::Reset => ("reset", None),
        };
        e["action"] = action.into();
        if let Some(v) = v {
            e["value"] = value(v);
        }
        e
    }

    /// "plant.m override 40", as messages say it.
    pub fn text(&self) -> String {
        format!("{} {}", self.name, self.action.text())
    }
}
