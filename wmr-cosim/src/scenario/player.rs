//! Playing a scenario during a run ([`Player`]) and measuring what it did ([`report`]).

use std::collections::BTreeMap;

use model_description::{ScalarVariable, VariableKind};
use wmr_system::{Binding, System, Wiring};

use super::{Action, Event, Kind, Num, Scenario};
use crate::members::{Calls, Member};
use crate::{Fmu, UsageError, Value};

/// A modifier on: the event that put it there and, for an input a connection feeds, where the
/// connection comes from ([`Wiring::source`]).
type Modifier = (Event, Option<(usize, usize)>);

/// A scenario as a run plays it: which events have acted, what each modified variable's
/// original value is, which modifiers are on.
#[derive(Debug)]
pub struct Player {
    events: Vec<Event>,
    end: f64,
    start: f64,
    next: usize,
    /// The modifiers on, by (component, value reference).
    active: BTreeMap<(usize, u32), Modifier>,
    /// The original value of each parameter and unconnected input an event names.
    originals: BTreeMap<(usize, u32), Num>,
    /// The variables are back to their originals (the scenario is over).
    done: bool,
}

impl Player {
    /// The player of `scenario` for a run of `system` with `bindings`, over `wiring`.
    pub fn new(
        scenario: &Scenario,
        system: &System,
        fmus: &[Fmu],
        bindings: &[Binding],
        wiring: &Wiring,
    ) -> Result<Player, UsageError> {
        let mut originals = BTreeMap::new();
        for e in &scenario.events {
            if wiring.source(e.component, e.vr).is_none() {
                originals.insert((e.component, e.vr), original(e, system, fmus, bindings)?);
            }
        }
        Ok(Player {
            events: scenario.events.clone(),
            end: scenario.end,
            start: system.experiment.start,
            next: 0,
            active: BTreeMap::new(),
            originals,
            done: false,
        })
    }

    /// At the communication point `t`, after the exchange and before the step: the events due
    /// act, the connected inputs under a modifier get their modified values, and at the end
    /// every modified variable gets its original back.
    pub fn at<I: Calls>(
        &mut self,
        t: f64,
        members: &mut [Member<I>],
        wiring: &Wiring,
    ) -> Result<(), UsageError> {
        if self.done {
            return Ok(());
        }
        let now = nanoseconds(t - self.start);
        if self.next == self.events.len() && now >= nanoseconds(self.end) {
            let on: Vec<_> = std::mem::take(&mut self.active).into_values().collect();
            for (e, source) in on {
                let original = self.original(&e, source, wiring);
                set(members, &e, original)?;
            }
            self.done = true;
            return Ok(());
        }
        while let Some(e) = self.events.get(self.next).cloned() {
            if nanoseconds(e.time) > now {
                break;
            }
            self.next += 1;
            self.act(&e, members, wiring)?;
        }
        for (e, source) in self.active.values() {
            if let Some(src) = source {
                let value = e.action.apply(connected_value(e.kind, wiring, *src));
                set(members, e, value)?;
            }
        }
        Ok(())
    }

    /// An event from outside the scenario (the console's page) acts at the point `t`, after
    /// the scenario's own events there ([`Player::at`] first), as if the scenario had it at
    /// `t`: it joins the events with that time (which the returned copy carries). `original`
    /// is its variable's value before any modification ([`original`]).
    pub fn act_live<I: Calls>(
        &mut self,
        t: f64,
        mut e: Event,
        original: Num,
        members: &mut [Member<I>],
        wiring: &Wiring,
    ) -> Result<Event, UsageError> {
        if self.done {
            return Err(UsageError(format!(
                "{}: the scenario ended at {} s; nothing acts after its end",
                e.name, self.end
            )));
        }
        e.time = t - self.start;
        if wiring.source(e.component, e.vr).is_none() {
            self.originals
                .entry((e.component, e.vr))
                .or_insert(original);
        }
        self.events.insert(self.next, e.clone());
        self.next += 1;
        self.act(&e, members, wiring)?;
        Ok(e)
    }

    /// The event `e` acts now: its modifier on (or, for a reset, off) and the variable set.
    pub(super) fn act<I: Calls>(
        &mut self,
        e: &Event,
        members: &mut [Member<I>],
        wiring: &Wiring,
    ) -> Result<(), UsageError> {
        let key = (e.component, e.vr);
        let source = wiring.source(e.component, e.vr);
        let original = self.original(e, source, wiring);
        match e.action {
            Action::Reset => {
                self.active.remove(&key);
                set(members, e, original)
            }
            action => {
                self.active.insert(key, (e.clone(), source));
                set(members, e, action.apply(original))
            }
        }
    }

    fn original(&self, e: &Event, source: Option<(usize, usize)>, wiring: &Wiring) -> Num {
        match source {
            Some(src) => connected_value(e.kind, wiring, src),
            None => self.originals[&(e.component, e.vr)],
        }
    }
}

/// The value a connection carries into an input of type `kind` (connections carry Reals).
fn connected_value(kind: Kind, wiring: &Wiring, (c, k): (usize, usize)) -> Num {
    let x = wiring.outputs(c)[k];
    match kind {
        Kind::Real => Num::Real(x),
        Kind::Integer => Num::Integer(x as i32),
        Kind::Boolean => Num::Boolean(x != 0.0),
    }
}

fn set<I: Calls>(members: &mut [Member<I>], e: &Event, v: Num) -> Result<(), UsageError> {
    let m = &mut members[e.component];
    let r = m.inst.set_value(e.vr, &v.value());
    let call = m.inst.named("fmi2Set", "fmi3Set");
    m.check(call, r)
}

/// The value of the variable of `e` before any scenario modifies it: the one the run's
/// `bindings` set before initialisation, else its start value.
pub fn original(
    e: &Event,
    system: &System,
    fmus: &[Fmu],
    bindings: &[Binding],
) -> Result<Num, UsageError> {
    let (_, var) = fmus[e.component]
        .md
        .variable(e.name.split_once('.').map_or("", |(_, v)| v))
        .expect("a resolved event names a variable of its component");
    let mut value = start_value(var);
    for b in bindings.iter().filter(|b| b.component == e.component) {
        let (_, vr, bound) = crate::resolve(system, fmus, b)?;
        if vr == e.vr {
            value = match bound {
                Value::Real(x) => Num::Real(x),
                Value::Integer(i) => Num::Integer(i),
                Value::Boolean(b) => Num::Boolean(b),
                Value::String(_) => value,
            };
        }
    }
    Ok(value)
}

fn start_value(var: &ScalarVariable) -> Num {
    match &var.kind {
        VariableKind::Real(r) => Num::Real(r.start.unwrap_or(0.0)),
        VariableKind::Integer(i) => Num::Integer(i.start.unwrap_or(0)),
        VariableKind::Boolean(b) => Num::Boolean(b.start.unwrap_or(false)),
        VariableKind::String(_) => Num::Real(0.0),
    }
}

/// A time as libcosim's clock counts it, in whole nanoseconds.
fn nanoseconds(t: f64) -> i64 {
    (t * 1e9).round() as i64
}

/// What a run of `scenario` showed: per event time, the loop until the next one
/// ([`wmr_model::recovery`]) against the paper's bound on max_i |e_i|, as JSON (written as
/// `scenario.json` beside the run's signals).
pub fn report(
    scenario: &Scenario,
    trace: &crate::Trace,
    measured: &crate::Measured,
) -> Result<serde_json::Value, UsageError> {
    let bound = wmr_model::metrics::PAPER.e_bound;
    let u = [
        trace.column("controller.u1")?,
        trace.column("controller.u2")?,
    ];
    let times: Vec<f64> = scenario.events.iter().map(|e| e.time).collect();
    let rows = wmr_model::recovery::recoveries(
        &trace.t,
        &measured.errors.e_max,
        [&u[0], &u[1]],
        &times,
        bound,
    );
    let events: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let names: Vec<String> = scenario
                .events
                .iter()
                .filter(|e| (e.time - r.time).abs() < 1e-9)
                .map(|e| format!("{} {}", e.name, e.action.text()))
                .collect();
            serde_json::json!({
                "time": r.time, "until": r.until, "actions": names,
                "peak_e": r.peak_e, "peak_u": r.peak_u, "back_in_bound_after": r.back_in_bound,
            })
        })
        .collect();
    Ok(serde_json::json!({
        "scenario": scenario.file,
        "description": scenario.description,
        "e_bound": bound,
        "events": events,
    }))
}
