//! `wmr-cosim --describe`: a system file read and checked (`wmr_system::System::from_toml`), as
//! JSON, for the harness's studies that list a system's components and parameter sets or apply
//! one system's set to another, so that no second reader of the system files exists.

use serde_json::{Value as Json, json};
use wmr_system::{Literal, System};

fn literal_json(v: &Literal) -> Json {
    match v {
        Literal::Boolean(b) => json!(b),
        Literal::Integer(i) => json!(i),
        Literal::Real(x) => json!(x),
        Literal::String(s) => json!(s),
    }
}

/// The system as JSON: name, description, experiment, components, connections, and per
/// parameter set its values and the same as `--set` items (texts that read back as the values).
pub fn describe(system: &System) -> Json {
    let e = system.experiment;
    let sets: Vec<Json> = system
        .parameter_sets
        .iter()
        .map(|p| {
            let values: serde_json::Map<String, Json> = p
                .values
                .iter()
                .map(|(k, v)| (k.clone(), literal_json(v)))
                .collect();
            let items: Vec<String> = p
                .values
                .iter()
                .map(|(k, v)| format!("{k}={}", v.item_text()))
                .collect();
            json!({"name": p.name, "description": p.description, "values": values, "items": items})
        })
        .collect();
    json!({
        "name": system.name,
        "description": system.description,
        "experiment": {"start": e.start, "stop": e.stop, "step": e.step},
        "components": system.components.iter().map(|c| json!({
            "name": c.name, "fmu": c.fmu, "signal_prefix": c.signal_prefix,
        })).collect::<Vec<_>>(),
        "connections": system.connections.iter().map(|c| json!({"from": c.from, "to": c.to}))
            .collect::<Vec<_>>(),
        "parameter_sets": sets,
    })
}
