//! An FMI 3.0 description read into the FMI 2.0 form the master reads every description in.
//!
//! The `fmi` crate's FMI 3.0 import cannot read these FMUs' descriptions (its schema names the
//! BaseUnit exponent `A` as `a`, and V, Ohm and N.m/A need it: tests/rust/fmi3_import.rs), so
//! this module reads them with the project's own FMI 3.0 types (`model_description::fmi3`):
//! scalar Float64, Int32, Boolean and String variables, which is what a controller, a plant or
//! a sensor of these loops declares, and the clock of Scheduled Execution. Each variable becomes
//! the FMI 2.0 form's (`ScalarVariable`: Float64 as Real, Int32 as Integer), so names, value
//! references, causalities and types are looked up one way whatever the version.

use std::path::Path;

use model_description::{
    BooleanType, CoSimulation, IntegerType, ModelDescription, ModelStructure, ModelVariables,
    RealType, ScalarVariable, StringType, Unknown, Unknowns, VariableKind, fmi3,
};

/// The value reference of the periodic input clock of a description with
/// `<ScheduledExecution>` (the first, if there are several; the project's FMUs have one).
pub fn scheduled_clock(xml: &str) -> Option<u32> {
    let md = fmi3::ModelDescription::from_xml(xml).ok()?;
    md.scheduled_execution.as_ref()?;
    md.model_variables.variables.iter().find_map(|v| match v {
        fmi3::Variable::Clock(c)
            if c.causality == "input"
                && matches!(
                    c.interval_variability.as_deref(),
                    Some("constant" | "fixed" | "tunable")
                ) =>
        {
            Some(c.value_reference)
        }
        _ => None,
    })
}

/// The FMI 3.0 description of the archive at `path`, read into the FMI 2.0 form (see the
/// module's documentation), or why it cannot be.
pub fn read_description(path: &Path, xml: &str) -> Result<ModelDescription, String> {
    let md = fmi3::ModelDescription::from_xml(xml).map_err(|e| {
        format!(
            "{}: {e} (this master reads FMI 3.0 descriptions of scalar Float64, Int32, Boolean and String variables)",
            path.display()
        )
    })?;
    let variables: Vec<ScalarVariable> = md
        .model_variables
        .variables
        .iter()
        .filter_map(|v| {
            let a = v.var();
            let num = |s: &Option<String>| s.as_deref().and_then(|t| t.parse::<f64>().ok());
            let int = |s: &Option<String>| s.as_deref().and_then(|t| t.parse::<i32>().ok());
            let kind = match v {
                fmi3::Variable::Float64(_) => VariableKind::Real(RealType {
                    min: num(&a.min),
                    max: num(&a.max),
                    start: num(&a.start),
                    ..Default::default()
                }),
                fmi3::Variable::Int32(_) => VariableKind::Integer(IntegerType {
                    min: int(&a.min),
                    max: int(&a.max),
                    start: int(&a.start),
                }),
                fmi3::Variable::Boolean(_) => VariableKind::Boolean(BooleanType {
                    start: a.start.as_deref().map(|s| s == "true" || s == "1"),
                }),
                fmi3::Variable::String(_) => VariableKind::String(StringType {
                    start: a.start_element.as_ref().map(|s| s.value.clone()),
                }),
                // Clocks are Scheduled Execution's ([`scheduled_clock`]), no variable of the
                // FMI 2.0 form.
                fmi3::Variable::Clock(_) => return None,
            };
            Some(ScalarVariable {
                name: a.name.clone(),
                value_reference: a.value_reference,
                description: a.description.clone(),
                causality: a.causality.clone(),
                variability: a.variability.clone(),
                initial: a.initial.clone(),
                kind,
            })
        })
        .collect();
    let index = |vr: u32| {
        variables
            .iter()
            .position(|v| v.value_reference == vr)
            .map(|i| i as u32 + 1)
    };
    let outputs = md
        .model_structure
        .outputs
        .iter()
        .filter_map(|u| {
            Some(Unknown {
                index: index(u.value_reference)?,
                dependencies: u
                    .dependencies
                    .as_ref()
                    .map(|d| d.iter().filter_map(|vr| index(*vr)).collect()),
            })
        })
        .collect();
    let cs = &md.co_simulation;
    Ok(ModelDescription {
        fmi_version: md.fmi_version.clone(),
        model_name: md.model_name.clone(),
        guid: md.instantiation_token.clone(),
        description: md.description.clone(),
        version: md.version.clone(),
        copyright: md.copyright.clone(),
        license: md.license.clone(),
        generation_tool: md.generation_tool.clone(),
        variable_naming_convention: md.variable_naming_convention.clone(),
        number_of_event_indicators: 0,
        model_exchange: None,
        co_simulation: CoSimulation {
            model_identifier: cs.model_identifier.clone(),
            needs_execution_tool: cs.needs_execution_tool,
            can_handle_variable_communication_step_size: cs
                .can_handle_variable_communication_step_size,
            can_interpolate_inputs: false,
            max_output_derivative_order: cs.max_output_derivative_order,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
            can_serialize_fmu_state: cs.can_serialize_fmu_state,
            provides_directional_derivative: cs.provides_directional_derivatives,
        },
        unit_definitions: None,
        log_categories: None,
        default_experiment: md.default_experiment.clone(),
        model_variables: ModelVariables { variables },
        model_structure: ModelStructure {
            outputs: Some(Unknowns { unknowns: outputs }),
            derivatives: None,
            initial_unknowns: None,
        },
    })
}
