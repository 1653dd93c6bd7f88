//! What every FMI version's `modelDescription.xml` states alike, from a model's [`ModelInfo`] and
//! declared variables: the declaration's checks, unit definitions, log categories, the default
//! experiment, `initial` and the outputs' dependencies. Each version's layer writes its own
//! document from these.

use fmu_decl::{Causality, Variable};
use model_description as md;

use crate::logger::LogCategory;
use crate::model::{Model, ModelInfo};

/// Checks the model's declaration: the table's invariants and that every unit is declared.
pub fn check<M: Model>() -> Result<(), String> {
    check_table::<M>(&fmu_decl::build_table::<M::Vars>())
}

pub fn check_table<M: Model>(table: &[Variable]) -> Result<(), String> {
    fmu_decl::check_table(table)?;
    let info = M::info();
    for v in table {
        if let Some(u) = v.unit
            && !info.units.iter().any(|x| x.name == u)
        {
            return Err(format!(
                "variable `{}`: unit `{u}` is not among the model's unit definitions",
                v.name
            ));
        }
    }
    Ok(())
}

/// The unit definitions of the units `table` uses (None if it uses none). Shared by every FMI
/// version's description.
pub fn unit_definitions(info: &ModelInfo, table: &[Variable]) -> Option<md::UnitDefinitions> {
    let units: Vec<md::Unit> = info
        .units
        .iter()
        .filter(|u| table.iter().any(|v| v.unit == Some(u.name)))
        .map(|u| md::Unit {
            name: u.name.to_string(),
            base_unit: md::BaseUnit {
                kg: u.kg,
                m: u.m,
                s: u.s,
                a: u.a,
                rad: u.rad,
            },
        })
        .collect();
    (!units.is_empty()).then_some(md::UnitDefinitions { units })
}

/// The log categories every description declares.
pub fn log_categories() -> md::LogCategories {
    md::LogCategories {
        categories: LogCategory::ALL
            .iter()
            .map(|c| md::Category {
                name: c.name().into(),
                description: Some(c.description().into()),
            })
            .collect(),
    }
}

pub fn default_experiment(info: &ModelInfo) -> md::DefaultExperiment {
    md::DefaultExperiment {
        start_time: Some(info.default_experiment.start),
        stop_time: Some(info.default_experiment.stop),
        tolerance: None,
        step_size: Some(info.default_experiment.step),
    }
}

/// The `initial` attribute of a variable of `causality` (both versions use the same rule).
pub fn initial(causality: Causality) -> Option<&'static str> {
    match causality {
        Causality::Parameter => Some("exact"),
        Causality::Input => None,
        Causality::Output | Causality::Local => Some("calculated"),
    }
}

/// Per variable of `table`: the position of the state it is the derivative of, if it is a
/// continuous state's derivative, and whether it is a continuous state (the states of
/// [`fmu_decl::continuous_states`]). Both versions' descriptions name these, each in its own
/// form (FMI 2.0 a 1-based index, FMI 3.0 a value reference).
pub fn state_roles(table: &[Variable]) -> Result<(Vec<Option<usize>>, Vec<bool>), String> {
    let mut state_of = vec![None; table.len()];
    let mut is_state = vec![false; table.len()];
    for (x, d) in fmu_decl::continuous_states(table)? {
        state_of[d] = Some(x);
        is_state[x] = true;
    }
    Ok((state_of, is_state))
}

/// Per output of `table` (in table order): its position and the positions of the variables
/// its value depends on directly (the declared `depends`). Both versions' `ModelStructure`.
pub fn output_dependencies(table: &[Variable]) -> Result<Vec<(usize, Vec<usize>)>, String> {
    let position = |name: &str| {
        table
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| format!("unknown variable `{name}`"))
    };
    table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| {
            Ok((
                i,
                v.depends_on
                    .iter()
                    .map(|d| position(d))
                    .collect::<Result<_, String>>()?,
            ))
        })
        .collect()
}

/// The GUID (FMI 2.0) or instantiation token (FMI 3.0) of model `M` in version `version`,
/// computed by `compute` (from the whole description) the first time a process asks, then
/// kept: an instantiation checks it, and a description of thousands of variables takes
/// milliseconds to build. Kept without a heap allocation (a token is 38 bytes: `{` a UUID `}`),
/// so nothing is left behind when the library is unloaded; a token of another length, or more
/// models in one process than there are slots (tests), is computed every time.
pub fn cached_token<M: Model>(
    version: crate::states::Version,
    compute: impl FnOnce() -> Result<String, String>,
) -> Result<String, String> {
    use std::any::TypeId;
    use std::sync::Mutex;
    const SLOTS: usize = 16;
    type Slot = Option<(TypeId, crate::states::Version, [u8; 38])>;
    static CACHE: Mutex<[Slot; SLOTS]> = Mutex::new([None; SLOTS]);
    let key = TypeId::of::<M>();
    let found = |cache: &[Slot; SLOTS]| {
        cache
            .iter()
            .flatten()
            .find(|(k, v, _)| *k == key && *v == version)
            .map(|(_, _, t)| {
                String::from_utf8(t.to_vec()).expect("a kept token is the UTF-8 it was")
            })
    };
    if let Some(t) = CACHE.lock().ok().and_then(|c| found(&c)) {
        return Ok(t);
    }
    let token = compute()?;
    if let (Ok(bytes), Ok(mut cache)) = (<[u8; 38]>::try_from(token.as_bytes()), CACHE.lock())
        && let Some(free) = cache.iter_mut().find(|s| s.is_none())
    {
        *free = Some((key, version, bytes));
    }
    Ok(token)
}
