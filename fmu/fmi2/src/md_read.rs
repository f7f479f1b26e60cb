//! A lenient reader of `modelDescription.xml` (FMI 2.0): the elements a master needs, with
//! unknown elements, attributes and annotations skipped.

use serde::Deserialize;

use crate::variable::VarType;

/// `modelDescription.xml` could not be read.
#[derive(Debug, thiserror::Error)]
#[error("modelDescription.xml is not readable")]
pub struct ParseError(#[source] pub quick_xml::DeError);

/// The parsed model description.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[non_exhaustive]
pub struct ModelDescription {
    /// `fmiVersion` ("2.0").
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    /// `modelName`.
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// `guid`.
    #[serde(rename = "@guid")]
    pub guid: String,
    /// `description`.
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
    /// `generationTool`.
    #[serde(rename = "@generationTool", default)]
    pub generation_tool: Option<String>,
    /// The `CoSimulation` element, if the FMU supports co-simulation.
    #[serde(rename = "CoSimulation", default)]
    pub co_simulation: Option<CoSimulation>,
    /// `UnitDefinitions`.
    #[serde(rename = "UnitDefinitions", default)]
    pub unit_definitions: UnitDefinitions,
    /// `TypeDefinitions` (the Enumeration types are read).
    #[serde(rename = "TypeDefinitions", default)]
    pub type_definitions: TypeDefinitions,
    /// `DefaultExperiment`.
    #[serde(rename = "DefaultExperiment", default)]
    pub default_experiment: Option<DefaultExperimentXml>,
    /// `ModelVariables`.
    #[serde(rename = "ModelVariables", default)]
    pub model_variables: ModelVariables,
    /// `ModelStructure`.
    #[serde(rename = "ModelStructure", default)]
    pub model_structure: ModelStructure,
}

/// The `CoSimulation` element.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[non_exhaustive]
#[allow(missing_docs)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
}

/// `UnitDefinitions`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct UnitDefinitions {
    /// The units.
    #[serde(rename = "Unit", default)]
    pub units: Vec<UnitXml>,
}

/// A `Unit` (its base unit is not read).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct UnitXml {
    /// `name`.
    #[serde(rename = "@name")]
    pub name: String,
}

/// `TypeDefinitions`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct TypeDefinitions {
    /// The `SimpleType`s.
    #[serde(rename = "SimpleType", default)]
    pub simple_types: Vec<SimpleType>,
}

/// A `SimpleType`; only an Enumeration's items are read.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SimpleType {
    /// `name`, what a variable's `declaredType` refers to.
    #[serde(rename = "@name")]
    pub name: String,
    /// The `Enumeration` element, for an enumeration type.
    #[serde(rename = "Enumeration", default)]
    pub enumeration: Option<EnumerationXml>,
}

/// The `Enumeration` of a `SimpleType`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct EnumerationXml {
    /// Its items.
    #[serde(rename = "Item", default)]
    pub items: Vec<ItemXml>,
}

/// An `Item` of an enumeration type.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ItemXml {
    /// `name`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `value`, the Integer a master sets for this item.
    #[serde(rename = "@value")]
    pub value: i32,
}

/// `DefaultExperiment`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct DefaultExperimentXml {
    #[serde(rename = "@startTime", default)]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime", default)]
    pub stop_time: Option<f64>,
    #[serde(rename = "@tolerance", default)]
    pub tolerance: Option<f64>,
    #[serde(rename = "@stepSize", default)]
    pub step_size: Option<f64>,
}

/// `ModelVariables`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct ModelVariables {
    /// The variables in file order (index i + 1 in `ModelStructure`).
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// The type element of a scalar variable (`Real`, `Integer`, ...), the attributes we read.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[allow(missing_docs)]
pub struct TypeAttributes {
    #[serde(rename = "@start", default)]
    pub start: Option<String>,
    #[serde(rename = "@unit", default)]
    pub unit: Option<String>,
    #[serde(rename = "@min", default)]
    pub min: Option<String>,
    #[serde(rename = "@max", default)]
    pub max: Option<String>,
    #[serde(rename = "@declaredType", default)]
    pub declared_type: Option<String>,
}

/// A `ScalarVariable`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(missing_docs)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
    /// Defaults to `"local"`.
    #[serde(rename = "@causality", default = "local")]
    pub causality: String,
    /// Defaults to `"continuous"`.
    #[serde(rename = "@variability", default = "continuous")]
    pub variability: String,
    #[serde(rename = "@initial", default)]
    pub initial: Option<String>,
    #[serde(rename = "Real", default)]
    pub real: Option<TypeAttributes>,
    #[serde(rename = "Integer", default)]
    pub integer: Option<TypeAttributes>,
    #[serde(rename = "Boolean", default)]
    pub boolean: Option<TypeAttributes>,
    #[serde(rename = "String", default)]
    pub string: Option<TypeAttributes>,
    #[serde(rename = "Enumeration", default)]
    pub enumeration: Option<TypeAttributes>,
}

fn local() -> String {
    "local".into()
}
fn continuous() -> String {
    "continuous".into()
}

impl ScalarVariable {
    /// The base type; an Enumeration counts as Integer, as in the C API.
    pub fn var_type(&self) -> Option<VarType> {
        if self.real.is_some() {
            Some(VarType::Real)
        } else if self.integer.is_some() || self.enumeration.is_some() {
            Some(VarType::Integer)
        } else if self.boolean.is_some() {
            Some(VarType::Boolean)
        } else if self.string.is_some() {
            Some(VarType::String)
        } else {
            None
        }
    }

    /// The type element's attributes.
    pub fn attributes(&self) -> Option<&TypeAttributes> {
        [
            &self.real,
            &self.integer,
            &self.boolean,
            &self.string,
            &self.enumeration,
        ]
        .into_iter()
        .flatten()
        .next()
    }
}

/// `ModelStructure`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct ModelStructure {
    /// `Outputs`.
    #[serde(rename = "Outputs", default)]
    pub outputs: Unknowns,
    /// `InitialUnknowns`.
    #[serde(rename = "InitialUnknowns", default)]
    pub initial_unknowns: Unknowns,
}

/// A list of `Unknown` elements.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct Unknowns {
    /// The entries.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// An `Unknown`: a 1-based index into `ModelVariables`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Unknown {
    /// `index`.
    #[serde(rename = "@index")]
    pub index: usize,
}

impl ModelDescription {
    /// Parses the text of a `modelDescription.xml`.
    pub fn parse(xml: &str) -> Result<ModelDescription, ParseError> {
        quick_xml::de::from_str(xml).map_err(ParseError)
    }

    /// The variables in file order.
    pub fn variables(&self) -> &[ScalarVariable] {
        &self.model_variables.variables
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables().iter().find(|v| v.name == name)
    }

    /// The items of an Enumeration variable's declared type (`None` for any other variable).
    pub fn enumeration_items(&self, var: &ScalarVariable) -> Option<&[ItemXml]> {
        let declared = var.enumeration.as_ref()?.declared_type.as_deref()?;
        self.type_definitions
            .simple_types
            .iter()
            .find(|t| t.name == declared)?
            .enumeration
            .as_ref()
            .map(|e| e.items.as_slice())
    }

    /// The variables listed in `ModelStructure/Outputs`, in their order.
    pub fn outputs(&self) -> Vec<&ScalarVariable> {
        let vars = self.variables();
        let index = |u: &Unknown| u.index.checked_sub(1).and_then(|i| vars.get(i));
        self.model_structure
            .outputs
            .unknowns
            .iter()
            .filter_map(index)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerates_unknown_elements_and_annotations() {
        let xml = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{1}" vendorThing="x">
  <CoSimulation modelIdentifier="M" canGetAndSetFMUstate="true"><SourceFiles><File name="a.c"/></SourceFiles></CoSimulation>
  <VendorAnnotations><Tool name="t"><anything deep="1"/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="3" causality="input"><Real start="1.5" unit="mm"/><Annotations/></ScalarVariable>
    <!-- a comment -->
    <ScalarVariable name="y" valueReference="4" causality="output" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;
        let md = ModelDescription::parse(xml).unwrap();
        assert_eq!(md.co_simulation.as_ref().unwrap().model_identifier, "M");
        assert!(md.co_simulation.as_ref().unwrap().can_get_and_set_fmu_state);
        assert_eq!(md.variables().len(), 2);
        let u = md.variable("u").unwrap();
        assert_eq!((u.value_reference, u.var_type()), (3, Some(VarType::Real)));
        assert_eq!(u.attributes().unwrap().start.as_deref(), Some("1.5"));
        assert_eq!(md.outputs()[0].name, "y");
        assert_eq!(md.variable("y").unwrap().var_type(), Some(VarType::Integer));
    }

    #[test]
    fn enumeration_items_come_from_the_declared_type() {
        let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{1}">
  <TypeDefinitions>
    <SimpleType name="Other"><Real/></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="off" value="1"/><Item name="on" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="m" valueReference="0" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="2"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="1" causality="parameter" variability="fixed"><Integer start="2"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;
        let md = ModelDescription::parse(xml).unwrap();
        let m = md.variable("m").unwrap();
        assert_eq!(m.var_type(), Some(VarType::Integer));
        let items = md.enumeration_items(m).unwrap();
        assert_eq!((items[1].name.as_str(), items[1].value), ("on", 2));
        assert_eq!(md.enumeration_items(md.variable("k").unwrap()), None);
    }

    #[test]
    fn a_broken_file_is_an_error() {
        assert!(ModelDescription::parse("<fmiModelDescription fmiVersion=\"2.0\">").is_err());
        assert!(ModelDescription::parse("not xml").is_err());
    }
}
