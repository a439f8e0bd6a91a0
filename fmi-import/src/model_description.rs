//! Typed FMI 2.0 `modelDescription.xml` (FMI 2.0.5 section 2.2), parsed with quick-xml + serde.
//!
//! Only what an importer acts on is typed; unknown elements and attributes (vendor annotations,
//! Model Exchange details) are skipped, so a tolerant reading of real-world files succeeds.

use std::collections::HashMap;

use serde::Deserialize;

use crate::error::{Error, Result};

/// `causality` of a scalar variable (default `local`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    /// Set before initialisation, fixed or tunable afterwards.
    Parameter,
    /// Computed from parameters during initialisation.
    CalculatedParameter,
    /// Set by the environment.
    Input,
    /// Read by the environment.
    Output,
    /// Internal.
    #[default]
    Local,
    /// The independent variable (time).
    Independent,
}

/// `variability` of a scalar variable (default `continuous`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialisation.
    Fixed,
    /// Changes only at event instants, by the environment.
    Tunable,
    /// Changes only at event instants.
    Discrete,
    /// May change at any time (Real only).
    #[default]
    Continuous,
}

/// `initial` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    /// The start value is the initial value.
    Exact,
    /// The start value is a guess the FMU may change.
    Approx,
    /// The FMU computes the initial value.
    Calculated,
}

/// The base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real` (f64).
    Real,
    /// `fmi2Integer` (i32); enumerations are read as Integer.
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

impl VarType {
    /// The XML element name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
        }
    }
}

/// Attributes of a `<Real>` element.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct RealAttributes {
    /// `declaredType`.
    #[serde(rename = "@declaredType")]
    pub declared_type: Option<String>,
    /// `quantity`.
    #[serde(rename = "@quantity")]
    pub quantity: Option<String>,
    /// `unit`.
    #[serde(rename = "@unit")]
    pub unit: Option<String>,
    /// `displayUnit`.
    #[serde(rename = "@displayUnit")]
    pub display_unit: Option<String>,
    /// `min`.
    #[serde(rename = "@min")]
    pub min: Option<f64>,
    /// `max`.
    #[serde(rename = "@max")]
    pub max: Option<f64>,
    /// `nominal`.
    #[serde(rename = "@nominal")]
    pub nominal: Option<f64>,
    /// `start`.
    #[serde(rename = "@start")]
    pub start: Option<f64>,
    /// `derivative`: 1-based index of the variable this one is the derivative of.
    #[serde(rename = "@derivative")]
    pub derivative: Option<u32>,
}

/// Attributes of an `<Integer>` or `<Enumeration>` element.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct IntegerAttributes {
    /// `declaredType`.
    #[serde(rename = "@declaredType")]
    pub declared_type: Option<String>,
    /// `quantity`.
    #[serde(rename = "@quantity")]
    pub quantity: Option<String>,
    /// `min`.
    #[serde(rename = "@min")]
    pub min: Option<i32>,
    /// `max`.
    #[serde(rename = "@max")]
    pub max: Option<i32>,
    /// `start`.
    #[serde(rename = "@start")]
    pub start: Option<i32>,
}

/// Attributes of a `<Boolean>` element.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct BooleanAttributes {
    /// `declaredType`.
    #[serde(rename = "@declaredType")]
    pub declared_type: Option<String>,
    /// `start`.
    #[serde(rename = "@start")]
    pub start: Option<bool>,
}

/// Attributes of a `<String>` element.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct StringAttributes {
    /// `declaredType`.
    #[serde(rename = "@declaredType")]
    pub declared_type: Option<String>,
    /// `start`.
    #[serde(rename = "@start")]
    pub start: Option<String>,
}

/// The type element of a scalar variable.
#[derive(Debug, Clone, Deserialize)]
pub enum TypeAttributes {
    /// `<Real .../>`.
    Real(RealAttributes),
    /// `<Integer .../>`.
    Integer(IntegerAttributes),
    /// `<Enumeration .../>` (accessed as Integer).
    Enumeration(IntegerAttributes),
    /// `<Boolean .../>`.
    Boolean(BooleanAttributes),
    /// `<String .../>`.
    String(StringAttributes),
}

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, Deserialize)]
pub struct ScalarVariable {
    /// `name` (unique).
    #[serde(rename = "@name")]
    pub name: String,
    /// `valueReference`.
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    /// `description`.
    #[serde(rename = "@description")]
    pub description: Option<String>,
    /// `causality`.
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    /// `variability`.
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    /// `initial` as written (see [`ScalarVariable::initial`] for the effective value).
    #[serde(rename = "@initial")]
    pub initial_attr: Option<Initial>,
    /// The type element with its attributes.
    #[serde(rename = "$value")]
    pub ty: TypeAttributes,
    /// Tool annotations (skipped; named so they are not taken for the type element).
    #[serde(rename = "Annotations", default)]
    _annotations: Option<serde::de::IgnoredAny>,
}

/// A start value, typed.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A Real value.
    Real(f64),
    /// An Integer (or enumeration) value.
    Integer(i32),
    /// A Boolean value.
    Boolean(bool),
    /// A String value.
    String(String),
}

impl ScalarVariable {
    /// The base type.
    pub fn var_type(&self) -> VarType {
        match self.ty {
            TypeAttributes::Real(_) => VarType::Real,
            TypeAttributes::Integer(_) | TypeAttributes::Enumeration(_) => VarType::Integer,
            TypeAttributes::Boolean(_) => VarType::Boolean,
            TypeAttributes::String(_) => VarType::String,
        }
    }

    /// The start value, if the XML gives one.
    pub fn start(&self) -> Option<Value> {
        match &self.ty {
            TypeAttributes::Real(a) => a.start.map(Value::Real),
            TypeAttributes::Integer(a) | TypeAttributes::Enumeration(a) => {
                a.start.map(Value::Integer)
            }
            TypeAttributes::Boolean(a) => a.start.map(Value::Boolean),
            TypeAttributes::String(a) => a.start.clone().map(Value::String),
        }
    }

    /// The unit of a Real variable (its own, not its declared type's).
    pub fn unit(&self) -> Option<&str> {
        match &self.ty {
            TypeAttributes::Real(a) => a.unit.as_deref(),
            _ => None,
        }
    }

    /// The effective `initial`: the attribute, or the default of FMI 2.0.5 section 2.2.7
    /// (table of causality × variability). `None` where no `initial` is allowed
    /// (inputs and the independent variable).
    pub fn initial(&self) -> Option<Initial> {
        if self.initial_attr.is_some() {
            return self.initial_attr;
        }
        match (self.causality, self.variability) {
            (Causality::Input | Causality::Independent, _) => None,
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (Causality::Output | Causality::Local, Variability::Constant) => Some(Initial::Exact),
            (Causality::Output | Causality::Local, _) => Some(Initial::Calculated),
        }
    }
}

/// `<CoSimulation>` capabilities.
#[derive(Debug, Clone, Deserialize)]
pub struct CoSimulation {
    /// `modelIdentifier`: the binary's file name without extension.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// `needsExecutionTool`.
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, as spelled by the standard).
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct DefaultExperiment {
    /// `startTime` (s).
    #[serde(rename = "@startTime")]
    pub start_time: Option<f64>,
    /// `stopTime` (s).
    #[serde(rename = "@stopTime")]
    pub stop_time: Option<f64>,
    /// `tolerance` (relative).
    #[serde(rename = "@tolerance")]
    pub tolerance: Option<f64>,
    /// `stepSize` (s).
    #[serde(rename = "@stepSize")]
    pub step_size: Option<f64>,
}

/// One `<Unknown>` of the model structure.
#[derive(Debug, Clone, Deserialize)]
pub struct Unknown {
    /// 1-based index into `ModelVariables`.
    #[serde(rename = "@index")]
    pub index: u32,
    /// Whitespace-separated 1-based indices; `None` = depends on all knowns, empty = on none.
    #[serde(rename = "@dependencies")]
    pub dependencies: Option<String>,
    /// Whitespace-separated kinds, one per dependency.
    #[serde(rename = "@dependenciesKind")]
    pub dependencies_kind: Option<String>,
}

impl Unknown {
    /// The parsed dependency indices (`None` = depends on all knowns).
    pub fn dependency_indices(&self) -> Option<Result<Vec<u32>>> {
        self.dependencies.as_ref().map(|d| {
            d.split_whitespace()
                .map(|s| {
                    s.parse::<u32>().map_err(|_| {
                        Error::MalformedXml(format!("dependency index \"{s}\" is not an integer"))
                    })
                })
                .collect()
        })
    }
}

/// A list of `<Unknown>` elements.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct Unknowns {
    /// The entries.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct ModelStructure {
    /// `<Outputs>`.
    #[serde(rename = "Outputs", default)]
    pub outputs: Unknowns,
    /// `<Derivatives>`.
    #[serde(rename = "Derivatives", default)]
    pub derivatives: Unknowns,
    /// `<InitialUnknowns>`.
    #[serde(rename = "InitialUnknowns", default)]
    pub initial_unknowns: Unknowns,
}

/// One `<Unit>` of `<UnitDefinitions>` (its name only).
#[derive(Debug, Clone, Deserialize)]
pub struct Unit {
    /// `name`, e.g. `kW`.
    #[serde(rename = "@name")]
    pub name: String,
}

#[derive(Debug, Clone, Default, Deserialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    units: Vec<Unit>,
}

#[derive(Debug, Clone, Default, Deserialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<ScalarVariable>,
}

#[derive(Debug, Deserialize)]
struct VersionOnly {
    #[serde(rename = "@fmiVersion")]
    fmi_version: Option<String>,
}

#[derive(Debug, Deserialize)]
struct Xml {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@generationTool")]
    generation_tool: Option<String>,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: Option<u32>,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<CoSimulation>,
    #[serde(rename = "UnitDefinitions", default)]
    unit_definitions: UnitDefinitions,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: Option<DefaultExperiment>,
    #[serde(rename = "ModelVariables", default)]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure", default)]
    model_structure: ModelStructure,
}

/// A parsed FMI 2.0 Co-Simulation model description.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    /// `fmiVersion` (always 2.0 here).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid`, passed to `fmi2Instantiate`.
    pub guid: String,
    /// `description`.
    pub description: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `numberOfEventIndicators`.
    pub number_of_event_indicators: u32,
    /// The Co-Simulation capabilities.
    pub co_simulation: CoSimulation,
    /// Units declared in `<UnitDefinitions>`.
    pub units: Vec<Unit>,
    /// `<DefaultExperiment>` (all `None` if absent).
    pub default_experiment: DefaultExperiment,
    /// `<ModelVariables>`, in file order (index i+1 in the model structure).
    pub variables: Vec<ScalarVariable>,
    /// `<ModelStructure>`.
    pub model_structure: ModelStructure,
    by_name: HashMap<String, usize>,
}

impl ModelDescription {
    /// Parses `modelDescription.xml` text.
    ///
    /// # Errors
    /// [`Error::MalformedXml`], [`Error::UnsupportedVersion`], [`Error::NoCoSimulation`].
    pub fn parse(xml: &str) -> Result<Self> {
        // Read the version first: a 1.0 or 3.0 file would not fit the 2.0 schema below, and
        // "wrong version" is the more useful message then.
        let version: VersionOnly =
            quick_xml::de::from_str(xml).map_err(|e| Error::MalformedXml(e.to_string()))?;
        let found = version.fmi_version.unwrap_or_default();
        if found.trim() != "2.0" && !found.trim().starts_with("2.0.") {
            return Err(Error::UnsupportedVersion { found });
        }
        let x: Xml =
            quick_xml::de::from_str(xml).map_err(|e| Error::MalformedXml(e.to_string()))?;
        let co_simulation = x.co_simulation.ok_or(Error::NoCoSimulation)?;
        let mut by_name = HashMap::with_capacity(x.model_variables.variables.len());
        for (i, v) in x.model_variables.variables.iter().enumerate() {
            if by_name.insert(v.name.clone(), i).is_some() {
                return Err(Error::MalformedXml(format!(
                    "variable name \"{}\" is used twice",
                    v.name
                )));
            }
        }
        let n = x.model_variables.variables.len();
        let ms = &x.model_structure;
        for u in ms
            .outputs
            .unknowns
            .iter()
            .chain(&ms.derivatives.unknowns)
            .chain(&ms.initial_unknowns.unknowns)
        {
            let mut indices = vec![u.index];
            if let Some(deps) = u.dependency_indices() {
                indices.extend(deps?);
            }
            if let Some(bad) = indices.iter().find(|&&i| i == 0 || i as usize > n) {
                return Err(Error::MalformedXml(format!(
                    "ModelStructure index {bad} is outside 1..={n}"
                )));
            }
        }
        Ok(Self {
            fmi_version: x.fmi_version,
            model_name: x.model_name,
            guid: x.guid,
            description: x.description,
            generation_tool: x.generation_tool,
            number_of_event_indicators: x.number_of_event_indicators.unwrap_or(0),
            co_simulation,
            units: x.unit_definitions.units,
            default_experiment: x.default_experiment.unwrap_or_default(),
            variables: x.model_variables.variables,
            model_structure: x.model_structure,
            by_name,
        })
    }

    /// The variable of that name.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`].
    pub fn variable(&self, name: &str) -> Result<&ScalarVariable> {
        self.by_name
            .get(name)
            .map(|&i| &self.variables[i])
            .ok_or_else(|| Error::UnknownVariable {
                name: name.to_owned(),
            })
    }

    /// The value reference of a variable, checking its type.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::TypeMismatch`].
    pub fn value_reference(&self, name: &str, ty: VarType) -> Result<u32> {
        let v = self.variable(name)?;
        if v.var_type() != ty {
            return Err(Error::TypeMismatch {
                name: name.to_owned(),
                actual: v.var_type().name(),
                requested: ty.name(),
            });
        }
        Ok(v.value_reference)
    }

    /// Variables with `causality="output"`, in file order.
    pub fn outputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    /// Variables with `causality="input"`, in file order.
    pub fn inputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEMO: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="demo" guid="{abc}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="demo" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="1"/>
  <UnitDefinitions><Unit name="kW"><BaseUnit kg="1" m="2" s="-3" factor="1000"/></Unit></UnitDefinitions>
  <LogCategories><Category name="logEvents"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0" unit="kW"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="on" valueReference="1" causality="parameter" variability="fixed"><Boolean start="true"/>
      <Annotations><Tool name="x"/></Annotations></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="tunable"><String start="a b"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="2" causality="local" variability="discrete"><Enumeration declaredType="M" start="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies=""/><Unknown index="3"/></Outputs>
    <InitialUnknowns><Unknown index="3" dependencies="1 2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_variables_capabilities_and_structure() {
        let md = ModelDescription::parse(DEMO).unwrap();
        assert_eq!(md.guid, "{abc}");
        assert_eq!(md.co_simulation.model_identifier, "demo");
        assert!(md.co_simulation.can_serialize_fmu_state);
        assert!(!md.co_simulation.can_interpolate_inputs);
        assert_eq!(md.default_experiment.stop_time, Some(5.0));
        assert_eq!(md.units[0].name, "kW");
        assert_eq!(md.variables.len(), 6);
        let u = md.variable("u").unwrap();
        assert_eq!(u.causality, Causality::Input);
        assert_eq!(u.unit(), Some("kW"));
        assert_eq!(u.initial(), None);
        assert_eq!(md.variable("x").unwrap().start(), Some(Value::Real(1.0)));
        assert_eq!(
            md.variable("n").unwrap().initial(),
            Some(Initial::Calculated)
        );
        assert_eq!(
            md.variable("on").unwrap().start(),
            Some(Value::Boolean(true))
        );
        assert_eq!(
            md.variable("label").unwrap().start(),
            Some(Value::String("a b".into()))
        );
        assert_eq!(md.variable("mode").unwrap().var_type(), VarType::Integer);
        assert_eq!(md.value_reference("n", VarType::Integer).unwrap(), 0);
        assert!(matches!(
            md.value_reference("n", VarType::Real),
            Err(Error::TypeMismatch { .. })
        ));
        assert!(matches!(
            md.variable("nope"),
            Err(Error::UnknownVariable { .. })
        ));
        let outs = &md.model_structure.outputs.unknowns;
        assert_eq!(outs.len(), 2);
        assert_eq!(
            outs[0].dependency_indices().unwrap().unwrap(),
            Vec::<u32>::new()
        );
        assert!(outs[1].dependency_indices().is_none());
        assert_eq!(md.outputs().count(), 2);
        assert_eq!(md.inputs().count(), 1);
    }

    #[test]
    fn rejects_other_versions_and_missing_cosimulation() {
        let v3 = DEMO.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"");
        assert!(matches!(
            ModelDescription::parse(&v3),
            Err(Error::UnsupportedVersion { found }) if found == "3.0"
        ));
        let me = DEMO.replace("<CoSimulation", "<ModelExchange");
        assert!(matches!(
            ModelDescription::parse(&me),
            Err(Error::NoCoSimulation)
        ));
    }

    #[test]
    fn rejects_malformed_xml_and_bad_indices() {
        let cut = &DEMO[..DEMO.len() / 2];
        assert!(matches!(
            ModelDescription::parse(cut),
            Err(Error::MalformedXml(_))
        ));
        let bad_index = DEMO.replace("dependencies=\"1 2\"", "dependencies=\"1 9\"");
        assert!(matches!(
            ModelDescription::parse(&bad_index),
            Err(Error::MalformedXml(m)) if m.contains('9')
        ));
        let no_vr = DEMO.replace(
            "valueReference=\"1\" causality=\"output\"",
            "causality=\"output\"",
        );
        assert!(matches!(
            ModelDescription::parse(&no_vr),
            Err(Error::MalformedXml(_))
        ));
    }
}
