//! The FMI 3.0 `modelDescription.xml` of a model, generated from the same [`ModelInfo`] and
//! declared variables ([`Model::Vars`]) as the FMI 2.0 one: the same names, value references,
//! units, bounds, starts and dependencies, plus the independent variable `time` FMI 3.0
//! requires, at the value reference after the declared ones. A Float64 variable's unit is given
//! through a `Float64Type` of that unit named after it (`declaredType`), as the Reference FMUs
//! do, rather than as a `unit` attribute on the variable. A model with Model Exchange has its
//! `<ModelExchange>` element beside `<CoSimulation>`, each derivative names its state's value
//! reference (`derivative`), and `ModelStructure` lists the derivatives in the order of the
//! state vector (`ContinuousStateDerivative`). A model with Scheduled Execution has its
//! `<ScheduledExecution>` element and its clock `sample` after `time`.

use fmu_core::declaration::{
    check_table, default_experiment, initial, log_categories, output_dependencies, state_roles,
    unit_definitions,
};
use fmu_core::{Model, ModelInfo};
use fmu_decl::{Kind, OwnedValue, Variable};
use model_description::fmi3 as md;

/// The value reference of the independent variable `time` for a model with `n` declared
/// variables.
pub fn time_reference(n: usize) -> u32 {
    n as u32
}

/// The value reference of the clock `sample` of a model with Scheduled Execution and `n`
/// declared variables: after `time`.
pub fn clock_reference(n: usize) -> u32 {
    n as u32 + 1
}

fn number(x: f64) -> String {
    format!("{x:?}")
}

/// The element of `v` (value reference `vr`); `state` the value reference of the state `v` is
/// the derivative of.
fn var(v: &Variable, vr: u32, state: Option<u32>) -> md::Variable {
    let mut out = md::Var {
        name: v.name.to_string(),
        value_reference: vr,
        description: Some(v.description.to_string()),
        causality: v.causality.as_str().to_string(),
        variability: Some(v.variability.as_str().to_string()),
        initial: initial(v.causality).map(str::to_string),
        ..md::Var::default()
    };
    match v.kind {
        Kind::Real => {
            out.declared_type = v.unit.map(str::to_string);
            out.min = v.min.map(number);
            out.max = v.max.map(number);
            out.derivative = state;
        }
        Kind::Integer => {
            out.min = v.min.map(|m| (m as i32).to_string());
            out.max = v.max.map(|m| (m as i32).to_string());
        }
        Kind::Boolean | Kind::String => {}
    }
    // FMI 3.0: an output or local with initial = calculated has no start value.
    let start = if v.is_calculated() {
        None
    } else {
        v.start.clone()
    };
    match start {
        Some(OwnedValue::Real(x)) => out.start = Some(number(x)),
        Some(OwnedValue::Integer(i)) => out.start = Some(i.to_string()),
        Some(OwnedValue::Boolean(b)) => out.start = Some(b.to_string()),
        Some(OwnedValue::String(s)) => out.start_element = Some(md::StringStart { value: s }),
        None => {}
    }
    match v.kind {
        Kind::Real => md::Variable::Float64(out),
        Kind::Integer => md::Variable::Int32(out),
        Kind::Boolean => md::Variable::Boolean(out),
        Kind::String => md::Variable::String(out),
    }
}

/// The FMI 3.0 model description with its content-derived instantiation token.
pub fn model_description<M: Model>() -> Result<md::ModelDescription, String> {
    // Built here, not taken from a process-wide cache (see fmi2-export's description).
    let table = &fmu_decl::build_table::<M::Vars>();
    check_table::<M>(table)?;
    let info: &ModelInfo = M::info();
    let states = fmu_decl::continuous_states(table)?;
    let (state_of, is_state) = state_roles(table)?;
    let units = unit_definitions(info, table);
    let seconds = units
        .as_ref()
        .is_some_and(|u| u.units.iter().any(|u| u.name == "s"));
    let mut variables = vec![md::Variable::Float64(md::Var {
        name: "time".into(),
        value_reference: time_reference(table.len()),
        description: Some("Simulation time (the independent variable)".into()),
        causality: "independent".into(),
        variability: Some("continuous".into()),
        declared_type: seconds.then(|| "s".to_string()),
        ..md::Var::default()
    })];
    variables.extend(
        table
            .iter()
            .enumerate()
            .map(|(i, v)| var(v, i as u32, state_of[i].map(|x| x as u32))),
    );
    if M::SCHEDULED_EXECUTION {
        // Scheduled Execution's task clock (fmu_core::scheduled): a fixed periodic input clock
        // whose partition is one sample of the model; the variables stay unclocked, as one
        // description serves Co-Simulation, whose master reads them in Step Mode, and Model
        // Exchange, where the outputs are continuous-time (docs/design.md, "Scheduled
        // Execution").
        variables.push(md::Variable::Clock(md::Var {
            name: fmu_core::scheduled::CLOCK_NAME.into(),
            value_reference: clock_reference(table.len()),
            description: Some(format!(
                "The sample: Scheduled Execution activates one sample update at each tick, every {} s from the start time unless fmi3SetIntervalDecimal sets another interval in Initialization Mode",
                number(info.default_experiment.step)
            )),
            causality: "input".into(),
            variability: Some("discrete".into()),
            interval_variability: Some("fixed".into()),
            interval_decimal: Some(number(info.default_experiment.step)),
            priority: Some(0),
            ..md::Var::default()
        }));
    }
    // Value references are positions in the table.
    let outputs = output_dependencies(table)?
        .into_iter()
        .map(|(i, deps)| md::Unknown {
            value_reference: i as u32,
            dependencies: Some(deps.iter().map(|&d| d as u32).collect()),
        })
        .collect();
    // FMI 3.0 section 2.4 (ModelStructure): the derivatives in the order of the state vector,
    // each depending on every known (the attribute left out); without Model Exchange there are
    // none to list (a Co-Simulation importer ignores them without directional derivatives).
    let continuous_state_derivatives = states
        .iter()
        .filter(|_| M::MODEL_EXCHANGE)
        .map(|&(_, d)| md::Unknown {
            value_reference: d as u32,
            dependencies: None,
        })
        .collect();
    // The outputs, and with Model Exchange the continuous states and their derivatives (all
    // calculated here), once each in value-reference order, may depend on every known in
    // Initialization Mode.
    let initial_unknowns = table
        .iter()
        .enumerate()
        .filter(|&(i, v)| {
            v.causality == fmu_decl::Causality::Output
                || (M::MODEL_EXCHANGE && (is_state[i] || state_of[i].is_some()))
        })
        .map(|(i, _)| md::Unknown {
            value_reference: i as u32,
            dependencies: None,
        })
        .collect();
    let caps = info.capabilities;
    let d = md::ModelDescription {
        fmi_version: "3.0".into(),
        model_name: info.model_name.into(),
        instantiation_token: String::new(),
        description: Some(info.description.into()),
        version: Some(fmu_core::release::VERSION.into()),
        copyright: Some(fmu_core::release::COPYRIGHT.into()),
        license: Some(fmu_core::release::LICENSE.into()),
        generation_tool: Some(format!("fmi3-export {}", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: "flat".into(),
        model_exchange: M::MODEL_EXCHANGE.then(|| md::ModelExchange {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: caps.get_set_state,
            can_serialize_fmu_state: caps.serialize_state,
            provides_directional_derivatives: false,
            provides_adjoint_derivatives: false,
            needs_completed_integrator_step: false,
            provides_evaluate_discrete_states: false,
        }),
        co_simulation: Some(md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: caps.get_set_state,
            can_serialize_fmu_state: caps.serialize_state,
            provides_directional_derivatives: false,
            provides_adjoint_derivatives: false,
            can_handle_variable_communication_step_size: caps.variable_step,
            max_output_derivative_order: 0,
            provides_intermediate_update: false,
            might_return_early_from_do_step: false,
            can_return_early_after_intermediate_update: false,
            has_event_mode: false,
            provides_evaluate_discrete_states: false,
        }),
        scheduled_execution: M::SCHEDULED_EXECUTION.then(|| md::ScheduledExecution {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: caps.get_set_state,
            can_serialize_fmu_state: caps.serialize_state,
            provides_directional_derivatives: false,
            provides_adjoint_derivatives: false,
        }),
        type_definitions: units.as_ref().map(|u| md::TypeDefinitions {
            float64: u
                .units
                .iter()
                .map(|u| md::Float64Type {
                    name: u.name.clone(),
                    unit: u.name.clone(),
                })
                .collect(),
        }),
        unit_definitions: units,
        log_categories: Some(log_categories()),
        default_experiment: Some(default_experiment(info)),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs,
            continuous_state_derivatives,
            initial_unknowns,
        },
    };
    d.with_content_token().map_err(|e| e.to_string())
}

/// The XML text and the instantiation token of a model.
pub fn model_description_xml<M: Model>() -> Result<(String, String), String> {
    let d = model_description::<M>()?;
    let xml = d.to_xml().map_err(|e| e.to_string())?;
    Ok((xml, d.instantiation_token))
}
