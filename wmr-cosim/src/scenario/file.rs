//! A scenario file's text read and each event resolved against the system: the format's keys
//! (`deny_unknown_fields`: a misspelt key is an error), defaults, and the checks of a variable
//! and a value a scenario may set.

use model_description::{ScalarVariable, VariableKind};
use serde::Deserialize;
use wmr_system::System;

use super::{Action, Event, Kind, Num};
use crate::Fmu;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) description: Option<String>,
    #[serde(default)]
    pub(super) defaults: RawDefaults,
    pub(super) events: Vec<RawEvent>,
    pub(super) end: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDefaults {
    pub(super) model: Option<String>,
    pub(super) variable: Option<String>,
    pub(super) action: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEvent {
    pub(super) time: f64,
    pub(super) model: Option<String>,
    pub(super) variable: Option<String>,
    pub(super) action: Option<String>,
    pub(super) value: Option<serde_json::Value>,
}

/// The event `e` (number `n`) with the `defaults`, resolved against `system` and `fmus`.
pub(super) fn resolve(
    e: &RawEvent,
    n: usize,
    defaults: &RawDefaults,
    end: f64,
    system: &System,
    fmus: &[Fmu],
) -> Result<Event, String> {
    if !(e.time.is_finite() && e.time >= 0.0) {
        return Err("the time must be a number of seconds after the start, >= 0".into());
    }
    if e.time > end {
        return Err(format!("it is after the scenario's end, {end} s"));
    }
    let pick = |own: &Option<String>, default: &Option<String>, what: &str| {
        own.clone()
            .or_else(|| default.clone())
            .ok_or_else(|| format!("no `{what}`, in the event or in `defaults`"))
    };
    let model = pick(&e.model, &defaults.model, "model")?;
    let variable = pick(&e.variable, &defaults.variable, "variable")?;
    let action = pick(&e.action, &defaults.action, "action")?;
    let component = system.component_index(&model).ok_or_else(|| {
        let names: Vec<&str> = system.components.iter().map(|c| c.name.as_str()).collect();
        format!(
            "unknown model {model:?} (the system {:?} has {})",
            system.name,
            names.join(", ")
        )
    })?;
    let name = format!("{model}.{variable}");
    let (_, var) = fmus[component]
        .md
        .variable(&variable)
        .ok_or_else(|| format!("{model} has no variable {variable:?}"))?;
    modifiable(var).map_err(|why| format!("{name} {why}"))?;
    let kind = match var.kind {
        VariableKind::Real(_) => Kind::Real,
        VariableKind::Integer(_) => Kind::Integer,
        VariableKind::Boolean(_) => Kind::Boolean,
        VariableKind::String(_) => return Err(format!("{name} is a String: no action for it")),
    };
    let value = || {
        let v = e
            .value
            .as_ref()
            .ok_or_else(|| format!("`{action}` needs a `value`"))?;
        let num = match (kind, v) {
            (Kind::Real, serde_json::Value::Number(x)) => x.as_f64().map(Num::Real),
            (Kind::Integer, serde_json::Value::Number(x)) => x
                .as_i64()
                .and_then(|i| i32::try_from(i).ok())
                .map(Num::Integer),
            (Kind::Boolean, serde_json::Value::Bool(b)) => Some(Num::Boolean(*b)),
            _ => None,
        };
        num.ok_or_else(|| {
            let want = match kind {
                Kind::Real => "a number",
                Kind::Integer => "an integer (32 bits)",
                Kind::Boolean => "true or false",
            };
            format!("{name} takes {want}, not {v}")
        })
    };
    let action = match action.as_str() {
        "override" => {
            let v = value()?;
            in_range(var, v).map_err(|why| format!("{name} = {}: {why}", v.text()))?;
            Action::Override(v)
        }
        "bias" if kind == Kind::Boolean => {
            return Err(format!("{name} is a Boolean: `bias` adds to numbers"));
        }
        "bias" => Action::Bias(value()?),
        "reset" => Action::Reset,
        other => {
            return Err(format!(
                "unknown action {other:?} (override, bias or reset)"
            ));
        }
    };
    Ok(Event {
        n,
        time: e.time,
        component,
        name,
        vr: var.value_reference,
        kind,
        action,
    })
}

/// Why a scenario may not modify `var`, if it may not: only inputs and tunable parameters
/// change during a run (a fixed parameter is set before initialisation, an output is
/// computed).
fn modifiable(var: &ScalarVariable) -> Result<(), String> {
    match (var.causality.as_str(), var.variability.as_str()) {
        ("input", _) | ("parameter", "tunable") => Ok(()),
        ("parameter", _) => Err(
            "is a fixed parameter: set it before the run (--set or a parameter set); a scenario changes inputs and tunable parameters".into(),
        ),
        (c, _) => Err(format!(
            "is {} {c}: a scenario changes inputs and tunable parameters",
            if c == "output" { "an" } else { "a" }
        )),
    }
}

/// Whether `v` lies in `var`'s declared range.
fn in_range(var: &ScalarVariable, v: Num) -> Result<(), String> {
    let (min, max) = match &var.kind {
        VariableKind::Real(r) => (r.min, r.max),
        VariableKind::Integer(i) => (i.min.map(f64::from), i.max.map(f64::from)),
        _ => (None, None),
    };
    let x = match v {
        Num::Real(x) => x,
        Num::Integer(i) => i as f64,
        Num::Boolean(_) => return Ok(()),
    };
    match (min, max) {
        (Some(lo), _) if x < lo => Err(format!("below its minimum {lo}")),
        (_, Some(hi)) if x > hi => Err(format!("above its maximum {hi}")),
        _ => Ok(()),
    }
}
