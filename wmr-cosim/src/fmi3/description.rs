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

/// The interfaces of an FMI 3.0 description this master runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Interfaces {
    /// It has `<CoSimulation>`.
    pub co_simulation: bool,
    /// The periodic input clock of a description with `<ScheduledExecution>` (the first, if
    /// there are several; the project's FMUs have one).
    pub clock: Option<PeriodicClock>,
}

/// A periodic input clock (FMI 3.0 section 2.2.9.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicClock {
    pub value_reference: u32,
    /// The interval of a `constant` clock, which no importer may change (`fixed` and `tunable`
    /// ones take the scheduler's with fmi3SetIntervalDecimal).
    pub constant: Option<f64>,
}

/// The interfaces of the FMI 3.0 description `xml` (none if it cannot be read).
pub fn interfaces(xml: &str) -> Interfaces {
    let Ok(md) = fmi3::ModelDescription::from_xml(xml) else {
        return Interfaces::default();
    };
    Interfaces {
        co_simulation: md.co_simulation.is_some(),
        clock: scheduled_clock(&md),
    }
}

fn scheduled_clock(md: &fmi3::ModelDescription) -> Option<PeriodicClock> {
    md.scheduled_execution.as_ref()?;
    md.model_variables.variables.iter().find_map(|v| match v {
        fmi3::Variable::Clock(c)
            if c.causality == "input"
                && matches!(
                    c.interval_variability.as_deref(),
                    Some("constant" | "fixed" | "tunable")
                ) =>
        {
            let constant = c.interval_variability.as_deref() == Some("constant");
            Some(PeriodicClock {
                value_reference: c.value_reference,
                constant: c
                    .interval_decimal
                    .as_deref()
                    .and_then(|d| d.parse::<f64>().ok())
                    .filter(|_| constant),
            })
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
                variability: v.variability().to_string(),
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
    let co_simulation = match (&md.co_simulation, &md.scheduled_execution) {
        (Some(cs), _) => CoSimulation {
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
        // Scheduled Execution alone: the form's interface element carries its model identifier
        // and flags, and the import refuses a Co-Simulation instance ([`super::Import`]).
        (None, Some(se)) => CoSimulation {
            model_identifier: se.model_identifier.clone(),
            needs_execution_tool: se.needs_execution_tool,
            can_handle_variable_communication_step_size: false,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: se.can_be_instantiated_only_once_per_process,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: se.can_get_and_set_fmu_state,
            can_serialize_fmu_state: se.can_serialize_fmu_state,
            provides_directional_derivative: se.provides_directional_derivatives,
        },
        (None, None) => {
            return Err(format!(
                "{}: the description has neither <CoSimulation> nor <ScheduledExecution> (this master runs FMUs of those interfaces)",
                path.display()
            ));
        }
    };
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
        co_simulation,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn description(interface: &str, clock: &str) -> String {
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="T" instantiationToken="{{t}}">
  {interface}
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    {clock}
    <Int32 name="count" valueReference="2" causality="output"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="2"/></ModelStructure>
</fmiModelDescription>"#
        )
    }

    /// A scheduler keeps a constant clock's interval and sets a fixed one's; an FMU of
    /// Scheduled Execution alone has no Co-Simulation to instantiate.
    #[test]
    fn interfaces_name_the_clock_and_whether_co_simulation_exists() {
        let se = r#"<ScheduledExecution modelIdentifier="T"/>"#;
        let both =
            r#"<CoSimulation modelIdentifier="T"/><ScheduledExecution modelIdentifier="T"/>"#;
        let clock = |variability: &str| {
            format!(
                r#"<Clock name="c" valueReference="1" causality="input" intervalVariability="{variability}" intervalDecimal="0.5" priority="0"/>"#
            )
        };
        let constant = interfaces(&description(se, &clock("constant")));
        assert!(!constant.co_simulation);
        assert_eq!(
            constant.clock,
            Some(PeriodicClock {
                value_reference: 1,
                constant: Some(0.5)
            })
        );
        let fixed = interfaces(&description(both, &clock("fixed")));
        assert!(fixed.co_simulation);
        assert_eq!(fixed.clock.map(|c| c.constant), Some(None));
        // A triggered clock is no task's: nothing to activate periodically.
        assert_eq!(
            interfaces(&description(se, &clock("triggered"))).clock,
            None
        );
        // Co-Simulation alone: no clock to schedule.
        let cs = interfaces(&description(r#"<CoSimulation modelIdentifier="T"/>"#, ""));
        assert_eq!((cs.co_simulation, cs.clock), (true, None));
        let md = read_description(Path::new("t.fmu"), &description(se, &clock("constant")));
        assert_eq!(md.unwrap().co_simulation.model_identifier, "T");
    }
}
