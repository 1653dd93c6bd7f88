//! The description's XML: element order, round trips, the GUID, and another tool's defaults.
use super::*;

fn sample() -> ModelDescription {
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: "Sample".into(),
        guid: String::new(),
        description: Some("a sample & <test>".into()),
        version: Some("0.1.0".into()),
        copyright: Some("Copyright (c) 2026 the wmr-fmu developers".into()),
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some("test".into()),
        variable_naming_convention: "flat".into(),
        number_of_event_indicators: 0,
        model_exchange: Some(ModelExchange {
            model_identifier: "sample".into(),
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }),
        co_simulation: CoSimulation {
            model_identifier: "sample".into(),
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
        unit_definitions: Some(UnitDefinitions {
            units: vec![Unit {
                name: "m/s".into(),
                base_unit: BaseUnit {
                    m: 1,
                    s: -1,
                    ..Default::default()
                },
            }],
        }),
        log_categories: Some(LogCategories {
            categories: vec![Category {
                name: "logAll".into(),
                description: Some("everything".into()),
            }],
        }),
        default_experiment: Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(20.0),
            tolerance: None,
            step_size: Some(1e-3),
        }),
        model_variables: ModelVariables {
            variables: vec![
                ScalarVariable {
                    name: "u".into(),
                    value_reference: 0,
                    description: Some("input".into()),
                    causality: "input".into(),
                    variability: "continuous".into(),
                    initial: None,
                    kind: VariableKind::Real(RealType {
                        unit: Some("m/s".into()),
                        start: Some(0.0),
                        ..Default::default()
                    }),
                },
                ScalarVariable {
                    name: "y".into(),
                    value_reference: 1,
                    description: Some("output".into()),
                    causality: "output".into(),
                    variability: "continuous".into(),
                    initial: Some("calculated".into()),
                    kind: VariableKind::Real(RealType::default()),
                },
                ScalarVariable {
                    name: "mode".into(),
                    value_reference: 0,
                    description: None,
                    causality: "parameter".into(),
                    variability: "fixed".into(),
                    initial: Some("exact".into()),
                    kind: VariableKind::Integer(IntegerType {
                        min: Some(1),
                        max: Some(2),
                        start: Some(1),
                    }),
                },
            ],
        },
        model_structure: ModelStructure {
            outputs: Some(Unknowns {
                unknowns: vec![Unknown {
                    index: 2,
                    dependencies: Some(vec![1]),
                }],
            }),
            derivatives: Some(Unknowns {
                unknowns: vec![Unknown {
                    index: 2,
                    dependencies: None,
                }],
            }),
            initial_unknowns: Some(Unknowns {
                unknowns: vec![Unknown {
                    index: 2,
                    dependencies: None,
                }],
            }),
        },
    }
}

#[test]
fn writes_in_xsd_order_and_reads_back() {
    let md = sample().with_content_guid().unwrap();
    let xml = md.to_xml().unwrap();
    let order = [
        "<ModelExchange",
        "<CoSimulation",
        "<UnitDefinitions",
        "<LogCategories",
        "<DefaultExperiment",
        "<ModelVariables",
        "<ModelStructure",
        "<Outputs",
        "<Derivatives",
        "<InitialUnknowns",
    ];
    let pos: Vec<usize> = order
        .iter()
        .map(|t| {
            xml.find(t)
                .unwrap_or_else(|| panic!("{t} missing in\n{xml}"))
        })
        .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{xml}");
    assert!(xml.contains("dependencies=\"1\""), "{xml}");
    assert!(xml.contains("a sample &amp; &lt;test&gt;"), "{xml}");
    assert!(xml.contains("stepSize=\"0.001\""), "{xml}");
    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md);
}

#[test]
fn guid_follows_content() {
    let a = sample().with_content_guid().unwrap();
    let b = sample().with_content_guid().unwrap();
    assert_eq!(a.guid, b.guid);
    assert!(a.guid.starts_with('{') && a.guid.ends_with('}') && a.guid.len() == 38);
    let mut changed = sample();
    changed.model_variables.variables[0].name = "u_in".into();
    assert_ne!(changed.with_content_guid().unwrap().guid, a.guid);
}

#[test]
fn empty_dependencies_round_trip() {
    let mut md = sample();
    md.model_structure.outputs.as_mut().unwrap().unknowns[0].dependencies = Some(vec![]);
    let xml = md.to_xml().unwrap();
    assert!(xml.contains("dependencies=\"\""), "{xml}");
    assert_eq!(ModelDescription::from_xml(&xml).unwrap(), md);
}

/// Another tool's description that leaves out every optional attribute reads with the
/// XSD's defaults.
#[test]
fn optional_attributes_take_the_xsd_defaults() {
    let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}">
  <CoSimulation modelIdentifier="M" canHandleVariableCommunicationStepSize="true"/>
  <VendorAnnotations><Tool name="t"/></VendorAnnotations>
  <ModelVariables>
<ScalarVariable name="u" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
<ScalarVariable name="k" valueReference="2"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;
    let md = ModelDescription::from_xml(xml).unwrap();
    let cs = &md.co_simulation;
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(!cs.needs_execution_tool && !cs.can_get_and_set_fmu_state);
    assert_eq!(cs.max_output_derivative_order, 0);
    assert_eq!(
        (
            md.variable_naming_convention.as_str(),
            md.number_of_event_indicators
        ),
        ("flat", 0)
    );
    let k = md.variable("k").unwrap().1;
    assert_eq!(
        (k.causality.as_str(), k.variability.as_str()),
        ("local", "continuous")
    );
    assert_eq!(md.variable("u").unwrap().1.variability, "continuous");
}

/// An FMI 3.0 description of Scheduled Execution alone that leaves out the optional
/// attributes (as the Reference FMUs' `Clocks` does) reads with FMI 3.0's defaults: no
/// `<CoSimulation>`, a flat naming convention, `local` causality, and the type's variability.
#[test]
fn fmi3_optional_attributes_take_the_standard_defaults() {
    let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Ticks" instantiationToken="{t}">
  <ScheduledExecution modelIdentifier="Ticks"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Clock name="tick" valueReference="1" causality="input" intervalVariability="constant" intervalDecimal="0.5" priority="0"/>
    <Int32 name="count" valueReference="2" causality="output" clocks="1"/>
    <Float64 name="level" valueReference="3"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="1"/>
  </ModelStructure>
</fmiModelDescription>"#;
    let md = fmi3::ModelDescription::from_xml(xml).unwrap();
    assert!(md.co_simulation.is_none() && md.model_exchange.is_none());
    assert_eq!(
        md.scheduled_execution.as_ref().unwrap().model_identifier,
        "Ticks"
    );
    assert_eq!(md.variable_naming_convention, "flat");
    let vars = &md.model_variables.variables;
    let read = |i: usize| (vars[i].var().causality.as_str(), vars[i].variability());
    assert_eq!(read(1), ("input", "discrete"));
    assert_eq!(read(2), ("output", "discrete"));
    assert_eq!(read(3), ("local", "continuous"));
    assert_eq!(vars[1].var().interval_decimal.as_deref(), Some("0.5"));
}
