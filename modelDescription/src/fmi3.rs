//! The FMI 3.0 `modelDescription.xml` as serde types: the parts a Co-Simulation FMU, with or
//! without Model Exchange and Scheduled Execution, with scalar Float64/Int32/Boolean/String
//! variables and periodic input clocks needs, in the
//! element order of `fmi3ModelDescription.xsd`. Units, log categories and the default experiment have the same
//! form as in FMI 2.0 and reuse its types. Variables are one element per type (`<Float64>`,
//! `<Int32>`, ...) in value-reference order; `ModelStructure` names value references, not
//! indices.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{DefaultExperiment, Error, LogCategories, UnitDefinitions};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@instantiationToken")]
    pub instantiation_token: String,
    #[serde(
        rename = "@description",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub description: Option<String>,
    #[serde(rename = "@version", skip_serializing_if = "Option::is_none", default)]
    pub version: Option<String>,
    #[serde(
        rename = "@copyright",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub copyright: Option<String>,
    #[serde(rename = "@license", skip_serializing_if = "Option::is_none", default)]
    pub license: Option<String>,
    #[serde(
        rename = "@generationTool",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub generation_tool: Option<String>,
    /// `flat` where the attribute is absent (the XSD's default).
    #[serde(rename = "@variableNamingConvention", default = "flat")]
    pub variable_naming_convention: String,
    #[serde(
        rename = "ModelExchange",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub model_exchange: Option<ModelExchange>,
    /// Absent in an FMU of Scheduled Execution alone (the Reference FMUs' `Clocks`).
    #[serde(
        rename = "CoSimulation",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub co_simulation: Option<CoSimulation>,
    #[serde(
        rename = "ScheduledExecution",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub scheduled_execution: Option<ScheduledExecution>,
    #[serde(
        rename = "UnitDefinitions",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(
        rename = "TypeDefinitions",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub type_definitions: Option<TypeDefinitions>,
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

/// The `CoSimulation` element: the capability flags this layer states explicitly (each optional
/// in the XSD, false or 0 when absent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives", default)]
    pub provides_directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives", default)]
    pub provides_adjoint_derivatives: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    #[serde(rename = "@providesIntermediateUpdate", default)]
    pub provides_intermediate_update: bool,
    #[serde(rename = "@mightReturnEarlyFromDoStep", default)]
    pub might_return_early_from_do_step: bool,
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate", default)]
    pub can_return_early_after_intermediate_update: bool,
    #[serde(rename = "@hasEventMode", default)]
    pub has_event_mode: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates", default)]
    pub provides_evaluate_discrete_states: bool,
}

/// The `ModelExchange` element: the capability flags this layer states explicitly (each optional
/// in the XSD, false when absent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives", default)]
    pub provides_directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives", default)]
    pub provides_adjoint_derivatives: bool,
    #[serde(rename = "@needsCompletedIntegratorStep", default)]
    pub needs_completed_integrator_step: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates", default)]
    pub provides_evaluate_discrete_states: bool,
}

/// The `ScheduledExecution` element: the common capability flags (FMI 3.0 section 5.4), each
/// stated explicitly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScheduledExecution {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives", default)]
    pub provides_directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives", default)]
    pub provides_adjoint_derivatives: bool,
}

/// `TypeDefinitions`: one `Float64Type` per unit, which the Float64 variables of that unit name
/// as their `declaredType` (the form the Reference FMUs use).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TypeDefinitions {
    #[serde(rename = "Float64Type", default)]
    pub float64: Vec<Float64Type>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Float64Type {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@unit")]
    pub unit: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "$value", default)]
    pub variables: Vec<Variable>,
}

/// One variable: its element name is its type, its attributes a [`Var`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Variable {
    Float64(Var),
    Int32(Var),
    Boolean(Var),
    String(Var),
    /// A clock (FMI 3.0 section 2.2.9): `intervalVariability`, `intervalDecimal` and
    /// `priority` are its attributes of [`Var`].
    Clock(Var),
}

/// The attributes of a variable of any of the four types. Numbers are written in their shortest
/// round-trip form (`min`, `max`, `start` are text so one struct serves every type); a String's
/// start value is the `<Start value=".."/>` child FMI 3.0 gives it, the others' the `start`
/// attribute.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Var {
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
    /// FMI 3.0 section 2.4.7.4: `local` where the attribute is absent.
    #[serde(rename = "@causality", default = "local")]
    pub causality: String,
    /// Absent: the type's default ([`Variable::variability`]).
    #[serde(
        rename = "@variability",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub variability: Option<String>,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none", default)]
    pub initial: Option<String>,
    /// The name of a `Float64Type` of `TypeDefinitions` (which carries the unit).
    #[serde(
        rename = "@declaredType",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none", default)]
    pub min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none", default)]
    pub max: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none", default)]
    pub start: Option<String>,
    /// A Float64 that is the derivative of the variable with this value reference.
    #[serde(
        rename = "@derivative",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub derivative: Option<u32>,
    #[serde(rename = "Start", skip_serializing_if = "Option::is_none", default)]
    pub start_element: Option<StringStart>,
    /// A clock's type: constant, fixed, tunable, changing, countdown or triggered.
    #[serde(
        rename = "@intervalVariability",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub interval_variability: Option<String>,
    /// A periodic clock's interval (s).
    #[serde(
        rename = "@intervalDecimal",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub interval_decimal: Option<String>,
    /// An input clock's priority (mandatory in Scheduled Execution; smaller is more urgent).
    #[serde(rename = "@priority", skip_serializing_if = "Option::is_none", default)]
    pub priority: Option<u32>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StringStart {
    #[serde(rename = "@value")]
    pub value: String,
}

fn flat() -> String {
    "flat".into()
}

fn local() -> String {
    "local".into()
}

impl Variable {
    pub fn var(&self) -> &Var {
        match self {
            Variable::Float64(v)
            | Variable::Int32(v)
            | Variable::Boolean(v)
            | Variable::String(v)
            | Variable::Clock(v) => v,
        }
    }

    /// The variability, the attribute's or, where it is absent, the default of FMI 3.0
    /// section 2.4.7.4: `continuous` for a floating-point variable, `discrete` for any other.
    pub fn variability(&self) -> &str {
        match (self, self.var().variability.as_deref()) {
            (_, Some(v)) => v,
            (Variable::Float64(_), None) => "continuous",
            (_, None) => "discrete",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Output", default)]
    pub outputs: Vec<Unknown>,
    /// The derivatives of the continuous states, in the order of the state vector.
    #[serde(rename = "ContinuousStateDerivative", default)]
    pub continuous_state_derivatives: Vec<Unknown>,
    #[serde(rename = "InitialUnknown", default)]
    pub initial_unknowns: Vec<Unknown>,
}

/// An entry of `ModelStructure`: a value reference and the value references it depends on
/// (`None`: the attribute is absent, it may depend on every known).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@dependencies",
        skip_serializing_if = "Option::is_none",
        serialize_with = "write_refs",
        deserialize_with = "read_refs",
        default
    )]
    pub dependencies: Option<Vec<u32>>,
}

fn write_refs<S: Serializer>(v: &Option<Vec<u32>>, s: S) -> Result<S::Ok, S::Error> {
    let text: Vec<String> = v
        .as_deref()
        .unwrap_or_default()
        .iter()
        .map(u32::to_string)
        .collect();
    s.serialize_str(&text.join(" "))
}

fn read_refs<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<u32>>, D::Error> {
    let text = String::deserialize(d)?;
    text.split_whitespace()
        .map(|t| t.parse::<u32>().map_err(serde::de::Error::custom))
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

/// Namespace of the content-derived instantiation tokens (fixed, arbitrary, and not the FMI 2.0
/// GUIDs' namespace, so the two versions of one model never share a token).
const TOKEN_NAMESPACE: uuid::Uuid =
    uuid::Uuid::from_u128(0x3f0a_7d21_c4e8_4b96_8d1f_6a2e_b5c7_0e39);

impl ModelDescription {
    /// The XML document (UTF-8, two-space indentation, no time stamp).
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

    /// Sets the instantiation token to a name-based UUID of everything else in the description.
    pub fn with_content_token(mut self) -> Result<Self, Error> {
        self.instantiation_token.clear();
        let content = self.to_xml()?;
        self.instantiation_token = format!(
            "{{{}}}",
            uuid::Uuid::new_v5(&TOKEN_NAMESPACE, content.as_bytes())
        );
        Ok(self)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.model_variables
            .variables
            .iter()
            .find(|v| v.var().name == name)
    }
}
