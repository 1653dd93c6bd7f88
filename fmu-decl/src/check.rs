//! A table's invariants, and the continuous states its derivatives declare.

use crate::{Causality, Kind, Variability, Variable};

/// Checks a table's invariants: unique names, a description each, start values of the declared
/// type and inside the bounds, dependencies that name inputs and only on outputs.
pub fn check_table(table: &[Variable]) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    for v in table {
        if !names.insert(v.name) {
            return Err(format!("variable name `{}` appears twice", v.name));
        }
        if v.description.trim().is_empty() {
            return Err(format!("variable `{}` has no description", v.name));
        }
        if let Some(s) = &v.start {
            if s.as_value().kind() != v.kind {
                return Err(format!("start value of `{}` has the wrong type", v.name));
            }
            if let Some(why) = s.as_value().as_f64().and_then(|x| v.out_of_range(x)) {
                return Err(format!("start value: {why}"));
            }
        }
        if (v.min.is_some() || v.max.is_some()) && !matches!(v.kind, Kind::Real | Kind::Integer) {
            return Err(format!("`{}`: only Real and Integer have bounds", v.name));
        }
        if v.unit.is_some() && v.kind != Kind::Real {
            return Err(format!("`{}`: only a Real has a unit", v.name));
        }
        if v.causality != Causality::Output && !v.depends_on.is_empty() {
            return Err(format!(
                "`{}` is not an output but declares dependencies",
                v.name
            ));
        }
        for dep in v.depends_on {
            if !table
                .iter()
                .any(|w| w.name == *dep && w.causality == Causality::Input)
            {
                return Err(format!(
                    "`{}` depends on `{dep}`, which is not an input",
                    v.name
                ));
            }
        }
    }
    continuous_states(table).map(|_| ())
}

/// The continuous states of a table, as (state, derivative) positions in the order of the
/// derivatives' declaration: the state vector of Model Exchange. A derivative is a Real local
/// naming, once, a Real continuous output or local that is no derivative itself.
pub fn continuous_states(table: &[Variable]) -> Result<Vec<(usize, usize)>, String> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    // By name, once: a model may declare hundreds of states.
    let mut index = std::collections::HashMap::new();
    if table.iter().any(|v| v.derivative_of.is_some()) {
        index.extend(table.iter().enumerate().map(|(i, w)| (w.name, i)));
    }
    let mut seen = std::collections::HashSet::new();
    for (d, v) in table.iter().enumerate() {
        let Some(state) = v.derivative_of else {
            continue;
        };
        if v.kind != Kind::Real || v.causality != Causality::Local {
            return Err(format!("`{}`: a derivative is a Real local", v.name));
        }
        let Some(&s) = index.get(state) else {
            return Err(format!(
                "`{}` is the derivative of `{state}`, which is not declared",
                v.name
            ));
        };
        let w = &table[s];
        if w.kind != Kind::Real
            || w.variability != Variability::Continuous
            || !w.is_calculated()
            || w.derivative_of.is_some()
        {
            return Err(format!(
                "`{}` is the derivative of `{state}`, which is not a continuous Real output or local",
                v.name
            ));
        }
        if !seen.insert(s) {
            return Err(format!("`{state}` has two derivatives"));
        }
        out.push((s, d));
    }
    Ok(out)
}
