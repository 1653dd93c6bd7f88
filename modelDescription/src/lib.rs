//! The FMI 2.0 `modelDescription.xml` as serde types: the parts a Co-Simulation FMU with scalar
//! Real/Integer/Boolean/String variables needs. Fields are declared in the element order of the
//! FMI 2.0 XSD (`fmi2ModelDescription.xsd`), so the serialised XML validates; attributes carry
//! the `@` prefix quick-xml uses.
//!
//! [`ModelDescription::to_xml`] writes the document; [`ModelDescription::from_xml`] reads it back.
//! [`ModelDescription::with_content_guid`] derives the GUID from the content, so any change of
//! the interface changes the GUID. The FMI 3.0 document is [`fmi3`]; the elements both versions
//! share are in `common`; [`xml_in_fmu`] reads the document out of an archive.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

mod archive;
mod common;
pub mod fmi3;

pub use archive::xml_in_fmu;
pub use common::{BaseUnit, Category, DefaultExperiment, LogCategories, Unit, UnitDefinitions};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot write modelDescription.xml: {0}")]
    Write(#[from] quick_xml::SeError),
    #[error("cannot read modelDescription.xml: {0}")]
    Read(#[from] quick_xml::DeError),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@guid")]
    pub guid: String,
    #[serde(
        rename = "@description",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub description: Option<String>,
    #[serde(rename = "@version", skip_serializing_if = "Option::is_none", default)]
    pub version: Option<String>,
    #[serde(
        rename = "@generationTool",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub generation_tool: Option<String>,
    #[serde(rename = "@variableNamingConvention", default = "flat")]
    pub variable_naming_convention: String,
    /// Optional in the XSD (a Co-Simulation FMU need not say); 0 when absent.
    #[serde(rename = "@numberOfEventIndicators", default)]
    pub number_of_event_indicators: u32,
    #[serde(
        rename = "ModelExchange",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub model_exchange: Option<ModelExchange>,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    #[serde(
        rename = "UnitDefinitions",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(
        rename = "LogCategories",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub log_categories: Option<LogCategories>,
    #[serde(
        rename = "DefaultExperiment",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub default_experiment: Option<DefaultExperiment>,
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// The `CoSimulation` element and its capability flags (each optional in the XSD, false or 0
/// when absent; written always).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// The `ModelExchange` element and its capability flags (each optional in the XSD, false when
/// absent; written always).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@completedIntegratorStepNotNeeded", default)]
    pub completed_integrator_step_not_needed: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@description",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub description: Option<String>,
    #[serde(rename = "@causality", default = "local")]
    pub causality: String,
    #[serde(rename = "@variability", default = "continuous")]
    pub variability: String,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none", default)]
    pub initial: Option<String>,
    #[serde(rename = "$value")]
    pub kind: VariableKind,
}

/// The type element of a scalar variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum VariableKind {
    Real(RealType),
    Integer(IntegerType),
    Boolean(BooleanType),
    String(StringType),
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RealType {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none", default)]
    pub unit: Option<String>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none", default)]
    pub min: Option<f64>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none", default)]
    pub max: Option<f64>,
    #[serde(rename = "@nominal", skip_serializing_if = "Option::is_none", default)]
    pub nominal: Option<f64>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none", default)]
    pub start: Option<f64>,
    /// The 1-based index of the state this variable is the derivative of.
    #[serde(
        rename = "@derivative",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub derivative: Option<u32>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct IntegerType {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none", default)]
    pub min: Option<i32>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none", default)]
    pub max: Option<i32>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none", default)]
    pub start: Option<i32>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BooleanType {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none", default)]
    pub start: Option<bool>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StringType {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none", default)]
    pub start: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none", default)]
    pub outputs: Option<Unknowns>,
    #[serde(
        rename = "Derivatives",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub derivatives: Option<Unknowns>,
    #[serde(
        rename = "InitialUnknowns",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub initial_unknowns: Option<Unknowns>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknowns {
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// An entry of `ModelStructure`: the 1-based index of a variable in `ModelVariables` and the
/// 1-based indices it depends on (`None`: the attribute is absent, i.e. it may depend on all
/// knowns; `Some(vec![])`: it depends on none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    #[serde(rename = "@index")]
    pub index: u32,
    #[serde(
        rename = "@dependencies",
        skip_serializing_if = "Option::is_none",
        serialize_with = "write_indices",
        deserialize_with = "read_indices",
        default
    )]
    pub dependencies: Option<Vec<u32>>,
}

fn write_indices<S: Serializer>(v: &Option<Vec<u32>>, s: S) -> Result<S::Ok, S::Error> {
    let list = v.as_deref().unwrap_or_default();
    let text: Vec<String> = list.iter().map(u32::to_string).collect();
    s.serialize_str(&text.join(" "))
}

fn read_indices<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<u32>>, D::Error> {
    let text = String::deserialize(d)?;
    text.split_whitespace()
        .map(|t| t.parse::<u32>().map_err(serde::de::Error::custom))
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

// The XSD's defaults of the optional attributes that are not false or 0.
fn flat() -> String {
    "flat".into()
}

fn local() -> String {
    "local".into()
}

fn continuous() -> String {
    "continuous".into()
}

/// Namespace of the content-derived GUIDs (a fixed, arbitrary UUID).
const GUID_NAMESPACE: uuid::Uuid = uuid::Uuid::from_u128(0x8e1c_4b6a_93f2_4d0e_a5b7_2c61_f0d3_9a14);

impl ModelDescription {
    /// The XML document, UTF-8, two-space indentation, no time stamp (so two builds of the same
    /// interface give the same bytes).
    pub fn to_xml(&self) -> Result<String, Error> {
        let mut body = String::new();
        let mut ser = quick_xml::se::Serializer::new(&mut body);
        ser.indent(' ', 2);
        self.serialize(ser)?;
        Ok(format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
        ))
    }

    pub fn from_xml(xml: &str) -> Result<Self, Error> {
        Ok(quick_xml::de::from_str(xml)?)
    }

    /// Sets the GUID to a name-based UUID of everything else in the description.
    pub fn with_content_guid(mut self) -> Result<Self, Error> {
        self.guid.clear();
        let content = self.to_xml()?;
        self.guid = format!(
            "{{{}}}",
            uuid::Uuid::new_v5(&GUID_NAMESPACE, content.as_bytes())
        );
        Ok(self)
    }

    /// The variable called `name` and its 1-based index.
    pub fn variable(&self, name: &str) -> Option<(u32, &ScalarVariable)> {
        let vars = &self.model_variables.variables;
        vars.iter()
            .position(|v| v.name == name)
            .map(|i| (i as u32 + 1, &vars[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> ModelDescription {
        ModelDescription {
            fmi_version: "2.0".into(),
            model_name: "Sample".into(),
            guid: String::new(),
            description: Some("a sample & <test>".into()),
            version: Some("0.1.0".into()),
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
}
