//! The `modelDescription.xml` of a model, generated from its [`ModelInfo`] and its declared
//! variables ([`Model::Vars`]).

use fmu_core::declaration::{
    check_table, default_experiment, initial, log_categories, output_dependencies, state_roles,
    unit_definitions,
};
use fmu_core::{Model, ModelInfo};
use fmu_decl::{Kind, OwnedValue, Variable};
use model_description as md;

/// The row of `v` (value reference `vr`); `state` the 1-based index of the state `v` is the
/// derivative of.
fn scalar(v: &Variable, vr: u32, state: Option<u32>) -> md::ScalarVariable {
    let kind = match (v.kind, v.start.clone()) {
        (Kind::Real, start) => md::VariableKind::Real(md::RealType {
            unit: v.unit.map(str::to_string),
            min: v.min,
            max: v.max,
            nominal: None,
            start: match start {
                Some(OwnedValue::Real(x)) => Some(x),
                _ => None,
            },
            derivative: state,
        }),
        (Kind::Integer, start) => md::VariableKind::Integer(md::IntegerType {
            min: v.min.map(|m| m as i32),
            max: v.max.map(|m| m as i32),
            start: match start {
                Some(OwnedValue::Integer(x)) => Some(x),
                _ => None,
            },
        }),
        (Kind::Boolean, start) => md::VariableKind::Boolean(md::BooleanType {
            start: match start {
                Some(OwnedValue::Boolean(x)) => Some(x),
                _ => None,
            },
        }),
        (Kind::String, start) => md::VariableKind::String(md::StringType {
            start: match start {
                Some(OwnedValue::String(x)) => Some(x),
                _ => None,
            },
        }),
    };
    let initial = initial(v.causality);
    md::ScalarVariable {
        name: v.name.to_string(),
        value_reference: vr,
        description: Some(v.description.to_string()),
        causality: v.causality.as_str().to_string(),
        variability: v.variability.as_str().to_string(),
        initial: initial.map(str::to_string),
        kind,
    }
}

/// The full model description with its content-derived GUID.
pub fn model_description<M: Model>() -> Result<md::ModelDescription, String> {
    // Built here, not taken from `Declared::table`'s process-wide cache: a cache inside the
    // FMU's library would outlive every fmi2FreeInstance and be lost at dlclose.
    let table = &fmu_decl::build_table::<M::Vars>();
    check_table::<M>(table)?;
    let info: &ModelInfo = M::info();
    let states = fmu_decl::continuous_states(table)?;
    let (state_of, is_state) = state_roles(table)?;
    let variables = table
        .iter()
        .enumerate()
        .map(|(i, v)| scalar(v, i as u32, state_of[i].map(|x| x as u32 + 1)))
        .collect();
    let outputs: Vec<md::Unknown> = output_dependencies(table)?
        .into_iter()
        .map(|(i, deps)| md::Unknown {
            index: i as u32 + 1,
            dependencies: Some(deps.iter().map(|&d| d as u32 + 1).collect()),
        })
        .collect();
    // The derivatives, in the order of the state vector, each depending on every known (the
    // states and the inputs: the attribute left out).
    let derivatives: Vec<md::Unknown> = states
        .iter()
        .map(|&(_, d)| md::Unknown {
            index: d as u32 + 1,
            dependencies: None,
        })
        .collect();
    // Section 2.2.8: the outputs, the continuous states and the state derivatives (all
    // calculated here), in index order, may depend on every known in initialisation mode.
    let initial_unknowns: Vec<md::Unknown> = table
        .iter()
        .enumerate()
        .filter(|&(i, v)| {
            v.causality == fmu_decl::Causality::Output || v.derivative_of.is_some() || is_state[i]
        })
        .map(|(i, _)| md::Unknown {
            index: i as u32 + 1,
            dependencies: None,
        })
        .collect();
    let caps = info.capabilities;
    let d = md::ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid: String::new(),
        description: Some(info.description.into()),
        version: Some(fmu_core::release::VERSION.into()),
        copyright: Some(fmu_core::release::COPYRIGHT.into()),
        license: Some(fmu_core::release::LICENSE.into()),
        generation_tool: Some(format!("fmi2-export {}", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: "flat".into(),
        number_of_event_indicators: 0,
        model_exchange: M::MODEL_EXCHANGE.then(|| md::ModelExchange {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: caps.get_set_state,
            can_serialize_fmu_state: caps.serialize_state,
            provides_directional_derivative: false,
        }),
        co_simulation: md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: caps.variable_step,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: caps.get_set_state,
            can_serialize_fmu_state: caps.serialize_state,
            provides_directional_derivative: false,
        },
        unit_definitions: unit_definitions(info, table),
        log_categories: Some(log_categories()),
        default_experiment: Some(default_experiment(info)),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs: (!outputs.is_empty()).then_some(md::Unknowns { unknowns: outputs }),
            derivatives: (!derivatives.is_empty()).then_some(md::Unknowns {
                unknowns: derivatives,
            }),
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(md::Unknowns {
                unknowns: initial_unknowns,
            }),
        },
    };
    d.with_content_guid().map_err(|e| e.to_string())
}

/// The XML text and the GUID of a model.
pub fn model_description_xml<M: Model>() -> Result<(String, String), String> {
    let d = model_description::<M>()?;
    let xml = d.to_xml().map_err(|e| e.to_string())?;
    Ok((xml, d.guid))
}
