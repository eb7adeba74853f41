//! What the master reads from a `modelDescription.xml`, the same for FMI 2.0
//! and FMI 3.0: the version, the variables with their type and start value,
//! the enumerations and the outputs' direct dependencies. Parsed by `fmi-rs`
//! (its FMI 2.0 or FMI 3.0 parser, by the file's `fmiVersion`), then copied
//! into these version-free types so the rest of the runner has one path.

use anyhow::{anyhow, bail, Context, Result};
use fmi_rs::model_description::{fmi2, fmi3};
use std::fmt;

/// The FMI standard an archive implements, read from its `fmiVersion` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    V2,
    V3,
}

impl FmiVersion {
    /// The major version as a number: 2 or 3.
    pub fn major(self) -> u8 {
        match self {
            FmiVersion::V2 => 2,
            FmiVersion::V3 => 3,
        }
    }
}

impl fmt::Display for FmiVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "FMI {}.0", self.major())
    }
}

/// A variable's causality (FMI 3.0's structuralParameter has no 2.0 counterpart).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    StructuralParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// A variable's type, as far as the master sets and reads it.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// FMI 2.0 Real, FMI 3.0 Float64.
    Real,
    /// FMI 2.0 Integer, FMI 3.0 Int32.
    Integer,
    Boolean,
    /// Its item values go through fmi2SetInteger (Int32) or fmi3SetInt64.
    Enumeration {
        declared_type: String,
    },
    String,
    /// An FMI 3.0 type the runner does not exchange (Float32, UInt64, Binary, Clock, ...).
    Other,
}

/// One variable of the description.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub kind: Kind,
    /// The element's name in the XML: Real, Integer, Float64, Int32, Enumeration, ...
    pub type_name: &'static str,
    pub start: Option<String>,
    pub unit: Option<String>,
    pub description: Option<String>,
}

/// An output of the ModelStructure and the value references it depends on
/// directly; None: on every input (FMI 2.0 §2.2.8, FMI 3.0 §2.4.8).
#[derive(Debug, Clone)]
pub struct Output {
    pub value_reference: u32,
    pub dependencies: Option<Vec<u32>>,
}

/// An enumeration type's name and its (item name, value) pairs.
pub type Enumeration = (String, Vec<(String, i32)>);

#[derive(Debug, Clone)]
pub struct Description {
    pub fmi_version: FmiVersion,
    pub model_name: String,
    /// FMI 2.0's guid, FMI 3.0's instantiationToken.
    pub guid: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    /// The co-simulation interface's modelIdentifier, if it has one.
    pub cs_model_identifier: Option<String>,
    pub variables: Vec<Variable>,
    pub outputs: Vec<Output>,
    pub enumerations: Vec<Enumeration>,
}

/// The `fmiVersion` of a modelDescription.xml.
pub fn fmi_version(xml: &str) -> Result<FmiVersion> {
    let doc = roxmltree::Document::parse(xml).context("parsing modelDescription.xml")?;
    let v = doc.root_element().attribute("fmiVersion").ok_or_else(|| anyhow!("it has no fmiVersion attribute"))?;
    match v.split('.').next() {
        Some("2") => Ok(FmiVersion::V2),
        Some("3") => Ok(FmiVersion::V3),
        _ => bail!("fmiVersion = {v:?}; the runner loads FMI 2.0 and FMI 3.0 archives"),
    }
}

impl Description {
    /// Parses `xml` with the fmi-rs parser of its `fmiVersion`.
    pub fn parse(xml: &str) -> Result<Description> {
        match fmi_version(xml)? {
            FmiVersion::V2 => from_fmi2(xml),
            FmiVersion::V3 => from_fmi3(xml),
        }
    }
}

/// The enumeration types of an FMI 2.0 description. Read from the XML here:
/// fmi-rs 0.3.4 keeps only the first SimpleType of TypeDefinitions.
fn fmi2_enumerations(xml: &str) -> Result<Vec<Enumeration>> {
    let doc = roxmltree::Document::parse(xml).context("parsing modelDescription.xml")?;
    let mut out = Vec::new();
    for t in doc.descendants().filter(|n| n.has_tag_name("SimpleType")) {
        if !t.children().any(|c| c.has_tag_name("Enumeration")) {
            continue;
        }
        let mut items = Vec::new();
        for i in t.descendants().filter(|n| n.has_tag_name("Item")) {
            let value = i.attribute("value").unwrap_or_default();
            let value = value.parse().with_context(|| format!("Item value {value:?} is not an integer"))?;
            items.push((i.attribute("name").unwrap_or_default().to_owned(), value));
        }
        out.push((t.attribute("name").unwrap_or_default().to_owned(), items));
    }
    Ok(out)
}

fn from_fmi2(xml: &str) -> Result<Description> {
    use fmi2::{Causality as C, VariableType as T};
    let md = fmi2::ModelDescription::from_string(xml).map_err(|e| anyhow!("{e}"))?;
    let variables = md
        .modelVariables
        .iter()
        .map(|v| {
            let kind = match &v.variableType {
                T::Real { .. } => Kind::Real,
                T::Integer { .. } => Kind::Integer,
                T::Boolean { .. } => Kind::Boolean,
                T::String { .. } => Kind::String,
                T::Enumeration { declaredType, .. } => Kind::Enumeration { declared_type: declaredType.clone() },
            };
            let causality = match v.causality {
                C::Parameter => Causality::Parameter,
                C::CalculatedParameter => Causality::CalculatedParameter,
                C::Input => Causality::Input,
                C::Output => Causality::Output,
                C::Local => Causality::Local,
                C::Independent => Causality::Independent,
            };
            Variable {
                name: v.name.clone(),
                value_reference: v.valueReference,
                causality,
                kind,
                type_name: v.variableType.name(),
                start: v.variableType.start().clone(),
                unit: md.get_unit(v).map(str::to_owned),
                description: v.description.clone(),
            }
        })
        .collect::<Vec<_>>();
    // FMI 2.0 names variables by their 1-based index in ModelVariables.
    let vr_of = |index: u32| -> Result<u32> {
        let v = (index as usize).checked_sub(1).and_then(|i| variables.get(i));
        v.map(|v| v.value_reference).ok_or_else(|| anyhow!("ModelStructure names variable index {index}, which is not"))
    };
    let mut outputs = Vec::new();
    for u in &md.outputs {
        let dependencies = u.dependencies.as_ref().map(|d| d.iter().map(|&i| vr_of(i)).collect()).transpose()?;
        outputs.push(Output { value_reference: vr_of(u.index)?, dependencies });
    }
    Ok(Description {
        fmi_version: FmiVersion::V2,
        model_name: md.modelName.clone(),
        guid: md.guid.clone(),
        description: md.description.clone(),
        generation_tool: md.generationTool.clone(),
        cs_model_identifier: md.coSimulation.as_ref().map(|c| c.modelIdentifier.clone()),
        variables,
        outputs,
        enumerations: fmi2_enumerations(xml)?,
    })
}

fn from_fmi3(xml: &str) -> Result<Description> {
    use fmi3::{Causality as C, TypeDefinition as D, VariableType as T};
    let md = fmi3::ModelDescription::from_string(xml).map_err(|e| anyhow!("{e}"))?;
    let mut variables = Vec::new();
    for v in &md.modelVariables {
        let kind = match &v.variableType {
            T::Float64 { .. } => Kind::Real,
            T::Int32 { .. } => Kind::Integer,
            T::Boolean { .. } => Kind::Boolean,
            T::String { .. } => Kind::String,
            T::Enumeration { declaredType, .. } => Kind::Enumeration { declared_type: declaredType.clone() },
            _ => Kind::Other,
        };
        let causality = match v.causality {
            C::Parameter => Causality::Parameter,
            C::CalculatedParameter => Causality::CalculatedParameter,
            C::StructuralParameter => Causality::StructuralParameter,
            C::Input => Causality::Input,
            C::Output => Causality::Output,
            C::Local => Causality::Local,
            C::Independent => Causality::Independent,
        };
        // Arrays (dimensions) are not exchanged by this master; a scalar has one start value.
        let start = v.variableType.start().map(|s| s.join(" "));
        variables.push(Variable {
            name: v.name.clone(),
            value_reference: v.valueReference,
            causality,
            kind,
            type_name: v.variableType.name(),
            start,
            unit: md.get_unit(v).map(str::to_owned),
            description: v.description.clone(),
        });
    }
    let outputs = md
        .outputs
        .iter()
        .map(|u| Output { value_reference: u.valueReference, dependencies: u.dependencies.clone() })
        .collect();
    let mut enumerations = Vec::new();
    for t in &md.typeDefinitions {
        let D::Enumeration { name, items, .. } = t else { continue };
        let mut typed = Vec::new();
        for i in items {
            // The runner's values are Int32 (they are in every FMU of this project); a wider one is refused.
            let value = i32::try_from(i.value).map_err(|_| {
                anyhow!("enumeration {name}, item {}: value {} does not fit in 32 bits", i.name, i.value)
            })?;
            typed.push((i.name.clone(), value));
        }
        enumerations.push((name.clone(), typed));
    }
    Ok(Description {
        fmi_version: FmiVersion::V3,
        model_name: md.modelName.clone(),
        guid: md.instantiationToken.clone(),
        description: md.description.clone(),
        generation_tool: md.generationTool.clone(),
        cs_model_identifier: md.coSimulation.as_ref().map(|c| c.modelIdentifier.clone()),
        variables,
        outputs,
        enumerations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_version_is_read_from_the_fmi_version_attribute() {
        let md = |v: &str| format!(r#"<fmiModelDescription fmiVersion="{v}" modelName="T"/>"#);
        assert_eq!(fmi_version(&md("2.0")).unwrap(), FmiVersion::V2);
        assert_eq!(fmi_version(&md("3.0")).unwrap(), FmiVersion::V3);
        let e = format!("{:#}", fmi_version(&md("1.0")).unwrap_err());
        assert!(e.contains("fmiVersion = \"1.0\""), "{e}");
        assert!(fmi_version("<fmiModelDescription/>").is_err());
    }
}
