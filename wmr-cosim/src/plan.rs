//! `wmr-cosim --plan`: one run of a system resolved for a master that makes the FMI calls
//! itself (the fmpy master, `src/wmrharness/master.py`), as JSON, so that the system file is
//! read, checked and wired in one place. The plan holds the experiment and the communication
//! points, per component its FMU and the outputs recorded at every point (names and value
//! references), the bindings with value reference, type and value, the calls of the exchange in
//! initialisation mode (Gauss-Seidel, as [`crate::Session::initialize`] makes them) and at every
//! point (the scheme's), and the signal names of a recorded row.

use serde_json::{Value as Json, json};
use wmr_system::{Binding, Call, Scheme, System};

use crate::{Fmu, Read, UsageError, Value, prepare, resolve, signal_names};

fn call_json(call: &Call) -> Json {
    match call {
        Call::Get { component, vrs } => json!({"get": component, "vrs": vrs}),
        Call::Set {
            component,
            vrs,
            sources,
        } => json!({"set": component, "vrs": vrs, "from": sources}),
    }
}

fn binding_json(system: &System, fmus: &[Fmu], b: &Binding) -> Result<Json, UsageError> {
    let (component, vr, value) = resolve(system, fmus, b)?;
    let (ty, value) = match value {
        Value::Real(x) => ("Real", json!(x)),
        Value::Integer(i) => ("Integer", json!(i)),
        Value::Boolean(v) => ("Boolean", json!(v)),
        Value::String(v) => ("String", json!(v.to_string_lossy())),
    };
    Ok(json!({"component": component, "name": b.name, "vr": vr, "type": ty, "value": value}))
}

/// The plan of a run of `system` from its start to `stop` with step `step` under `scheme`, with
/// parameter set `set` and the `COMPONENT.NAME=VALUE` items `sets`; every check of [`crate::run`]
/// is made, with its messages.
pub fn plan(
    system: &System,
    fmus: &[Fmu],
    stop: f64,
    step: f64,
    scheme: Scheme,
    set: &str,
    sets: &[String],
) -> Result<Json, UsageError> {
    let (bindings, times) = prepare(system, stop, step, set, sets)?;
    let bindings = bindings
        .iter()
        .map(|b| binding_json(system, fmus, b))
        .collect::<Result<Vec<_>, _>>()?;
    let (wiring, outputs) = crate::wiring(system, fmus, Read::All)?;
    let components: Vec<Json> = system
        .components
        .iter()
        .zip(&outputs)
        .map(|(c, outs)| json!({"name": c.name, "fmu": c.fmu, "outputs": outs}))
        .collect();
    let signals = signal_names(system, &outputs);
    let calls = |s: Scheme| wiring.calls(s).iter().map(call_json).collect::<Vec<_>>();
    Ok(json!({
        "system": system.name,
        "start": system.experiment.start,
        "stop": times.last().copied(),
        "step": step,
        "times": times,
        "components": components,
        "signals": signals,
        "bindings": bindings,
        "initialization": calls(Scheme::GaussSeidel),
        "exchange": calls(scheme),
    }))
}
