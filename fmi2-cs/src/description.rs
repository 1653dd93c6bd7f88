//! The `modelDescription.xml` of a model, generated from its [`ModelInfo`].

use model_description as md;

use crate::instance::LogCategory;
use crate::variables::{Causality, ModelInfo, Start};

/// SI units these FMUs may use, with their base-unit exponents (kg, m, s, A, rad).
const UNITS: &[(&str, [i32; 5])] = &[
    ("m", [0, 1, 0, 0, 0]),
    ("rad", [0, 0, 0, 0, 1]),
    ("s", [0, 0, 1, 0, 0]),
    ("1/s", [0, 0, -1, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0]),
    ("rad/s", [0, 0, -1, 0, 1]),
    ("kg", [1, 0, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0, 0]),
    ("V", [1, 2, -3, -1, 0]),
    ("Ohm", [1, 2, -3, -2, 0]),
    ("N.m/A", [1, 2, -2, -1, 0]),
    ("V.s/rad", [1, 2, -2, -1, -1]),
];

/// The unit's base-unit exponents, if it is one this layer knows.
pub fn base_unit(name: &str) -> Option<md::BaseUnit> {
    UNITS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, [kg, m, s, a, rad])| md::BaseUnit {
            kg: *kg,
            m: *m,
            s: *s,
            a: *a,
            rad: *rad,
        })
}

/// The full model description with its content-derived GUID.
pub fn model_description(info: &ModelInfo) -> Result<md::ModelDescription, String> {
    info.check()?;
    let index_of = |name: &str| {
        info.variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i as u32 + 1)
            .ok_or_else(|| format!("unknown variable `{name}`"))
    };
    let mut units: Vec<md::Unit> = Vec::new();
    let mut variables = Vec::new();
    for v in info.variables {
        if let Some(u) = v.unit {
            let base = base_unit(u).ok_or_else(|| {
                format!(
                    "variable `{}`: unit `{u}` is not in the SI catalogue",
                    v.name
                )
            })?;
            if !units.iter().any(|x| x.name == u) {
                units.push(md::Unit {
                    name: u.to_string(),
                    base_unit: base,
                });
            }
        }
        let kind = match v.start {
            Start::Real(start) => md::VariableKind::Real(md::RealType {
                unit: v.unit.map(str::to_string),
                min: v.min,
                max: v.max,
                nominal: None,
                start,
            }),
            Start::Integer(start) => md::VariableKind::Integer(md::IntegerType {
                min: v.min.map(|m| m as i32),
                max: v.max.map(|m| m as i32),
                start: Some(start),
            }),
        };
        let initial = match v.causality {
            Causality::Parameter => Some("exact"),
            Causality::Input => None,
            Causality::Output => Some("calculated"),
        };
        variables.push(md::ScalarVariable {
            name: v.name.to_string(),
            value_reference: v.vr,
            description: Some(v.description.to_string()),
            causality: v.causality.as_str().to_string(),
            variability: v.variability.as_str().to_string(),
            initial: initial.map(str::to_string),
            kind,
        });
    }
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    for (i, v) in info.variables.iter().enumerate() {
        if v.causality == Causality::Output {
            let deps = v
                .depends_on
                .iter()
                .map(|d| index_of(d))
                .collect::<Result<Vec<_>, _>>()?;
            outputs.push(md::Unknown {
                index: i as u32 + 1,
                dependencies: Some(deps),
            });
            // Initial values of outputs may depend on every known (parameters and inputs).
            initial_unknowns.push(md::Unknown {
                index: i as u32 + 1,
                dependencies: None,
            });
        }
    }
    let d = md::ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid: String::new(),
        description: Some(info.description.into()),
        version: Some(info.version.into()),
        generation_tool: Some(format!("fmi2-cs {}", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: "flat".into(),
        number_of_event_indicators: 0,
        co_simulation: md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        },
        unit_definitions: (!units.is_empty()).then_some(md::UnitDefinitions { units }),
        log_categories: Some(md::LogCategories {
            categories: LogCategory::ALL
                .iter()
                .map(|c| md::Category {
                    name: c.name().into(),
                    description: Some(c.description().into()),
                })
                .collect(),
        }),
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(info.default_experiment.start),
            stop_time: Some(info.default_experiment.stop),
            tolerance: None,
            step_size: Some(info.default_experiment.step),
        }),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs: (!outputs.is_empty()).then_some(md::Unknowns { unknowns: outputs }),
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(md::Unknowns {
                unknowns: initial_unknowns,
            }),
        },
    };
    d.with_content_guid().map_err(|e| e.to_string())
}

/// The XML text and the GUID of a model.
pub fn model_description_xml(info: &ModelInfo) -> Result<(String, String), String> {
    let d = model_description(info)?;
    let xml = d.to_xml().map_err(|e| e.to_string())?;
    Ok((xml, d.guid))
}
