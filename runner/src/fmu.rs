//! Loading an FMU the way any FMI master does: unzip the archive, parse its
//! `modelDescription.xml`, load the platform binary, and address variables by
//! the names the description declares. Nothing here knows the models.
//!
//! FMI 2.0 and FMI 3.0 archives are both loaded; the version is the one the
//! description's `fmiVersion` states. The importer is `fmi-rs`; this module
//! adds what a master needs on top of it: errors that name the call, the
//! instance and the FMU's own log messages; values typed by the variable's
//! declared type; and name look-up that suggests close matches.

pub use crate::description::{Causality, Description, FmiVersion, Kind, Variable};
pub use crate::instance::Instance;
use anyhow::{anyhow, bail, Context, Result};
use fmi_rs::fmi2::types::fmi2ValueReference;
use std::fmt;
use std::path::{Path, PathBuf};

/// An unpacked FMU: its description and the directory its archive was extracted to.
/// Instances are made from it on any thread; the directory lives as long as this.
pub struct Fmu {
    /// The `.fmu` archive this was loaded from.
    pub path: PathBuf,
    pub description: Description,
    pub model_identifier: String,
    /// The platform binary, loaded once for as long as this lives. Each
    /// instance loads it again and unloads it when freed; without this handle
    /// the last free unloads the library, so the next run (a sweep's next
    /// point) would pay for loading it again and lose what the FMU keeps
    /// between its instances (the controller's last built-in reference).
    /// Declared before `unpacked`, so it is unloaded before the files go.
    resident: Option<libloading::Library>,
    /// None only for a description parsed on its own (tests).
    unpacked: Option<tempfile::TempDir>,
}

/// A value typed by the variable it is meant for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    /// An enumeration's item value (set through fmi2SetInteger, or fmi3SetInt64).
    Enumeration(i32),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x:?}"),
            Value::Integer(i) | Value::Enumeration(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
        }
    }
}

impl Fmu {
    /// Extracts `path` into a temporary directory and parses its model description
    /// (FMI 2.0 or 3.0, by its `fmiVersion`).
    pub fn load(path: &Path) -> Result<Fmu> {
        let unpacked = tempfile::Builder::new()
            .prefix("shaketable-fmu-")
            .tempdir()
            .context("creating a directory to unpack the FMU into")?;
        fmi_rs::zip::extract_zip_archive(path, unpacked.path())
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("unzipping {}", path.display()))?;
        let md_path = unpacked.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path)
            .with_context(|| format!("reading modelDescription.xml of {}", path.display()))?;
        let mut fmu = Fmu::from_xml(path, &xml)?;
        let platform = match fmu.fmi_version() {
            FmiVersion::V2 => fmi_rs::fmi2::PLATFORM,
            FmiVersion::V3 => fmi_rs::fmi3::native::PLATFORM_TUPLE,
        };
        let binary = unpacked.path().join("binaries").join(platform).join(format!(
            "{}.{}",
            fmu.model_identifier,
            std::env::consts::DLL_EXTENSION
        ));
        // A missing or unloadable binary is left to instantiation, whose error names the call.
        // SAFETY: this is the library every instance of this FMU loads: loading it here
        // only runs its initialisers before the first instance does.
        fmu.resident = unsafe { libloading::Library::new(&binary) }.ok();
        fmu.unpacked = Some(unpacked);
        Ok(fmu)
    }

    fn from_xml(path: &Path, xml: &str) -> Result<Fmu> {
        let description =
            Description::parse(xml).with_context(|| format!("reading modelDescription.xml of {}", path.display()))?;
        let model_identifier = description
            .cs_model_identifier
            .clone()
            .ok_or_else(|| anyhow!("{} does not support co-simulation", path.display()))?;
        Ok(Fmu { path: path.to_owned(), description, model_identifier, resident: None, unpacked: None })
    }

    /// An FMU known only by its description: typing and look-up work, instantiation does not.
    #[cfg(test)]
    pub fn from_description_xml(xml: &str) -> Result<Fmu> {
        Fmu::from_xml(Path::new("test.fmu"), xml)
    }

    /// The FMI version of the archive, as its modelDescription.xml declares it.
    pub fn fmi_version(&self) -> FmiVersion {
        self.description.fmi_version
    }

    /// FMI 2.0's guid or FMI 3.0's instantiationToken.
    pub fn guid(&self) -> &str {
        &self.description.guid
    }

    /// The variable called `name`, or an error listing the closest names.
    pub fn variable(&self, name: &str) -> Result<&Variable> {
        let vars = &self.description.variables;
        if let Some(v) = vars.iter().find(|v| v.name == name) {
            return Ok(v);
        }
        let names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
        let close = close_matches(name, &names);
        let hint = if close.is_empty() {
            format!("run `shaketable info` to list its {} variables", names.len())
        } else {
            format!("did you mean {}?", close.join(", "))
        };
        bail!("{} has no variable named {name:?}; {hint}", self.model_identifier)
    }

    /// The name of the variable with value reference `vr`, if there is one.
    pub fn name_of(&self, vr: fmi2ValueReference) -> Option<&str> {
        self.description.variables.iter().find(|v| v.value_reference == vr).map(|v| v.name.as_str())
    }

    /// The value reference of `name`.
    pub fn vr(&self, name: &str) -> Result<fmi2ValueReference> {
        Ok(self.variable(name)?.value_reference)
    }

    /// The value references of `names`, in order.
    pub fn vrs(&self, names: &[&str]) -> Result<Vec<fmi2ValueReference>> {
        names.iter().map(|n| self.vr(n)).collect()
    }

    /// Whether output `output` depends directly on input `input`, as the
    /// description's ModelStructure declares (no `dependencies` attribute
    /// means: on every input, FMI 2.0 section 2.2.8, FMI 3.0 section 2.4.8).
    pub fn depends_on(&self, output: &str, input: &str) -> Result<bool> {
        let (o, i) = (self.vr(output)?, self.vr(input)?);
        let unknown = self.description.outputs.iter().find(|u| u.value_reference == o).ok_or_else(|| {
            anyhow!("Fmu::depends_on: {output} is not among the outputs of {}'s ModelStructure", self.model_identifier)
        })?;
        Ok(unknown.dependencies.as_ref().is_none_or(|d| d.contains(&i)))
    }

    /// Parses `text` as a value of the variable `name`, by its declared type:
    /// reals and integers as numbers, booleans as true/false/1/0/on/off,
    /// enumerations by item name or item value.
    pub fn parse_value(&self, name: &str, text: &str) -> Result<(fmi2ValueReference, Value)> {
        let var = self.variable(name)?;
        match var.causality {
            Causality::Parameter | Causality::Input => {}
            c => bail!("{}.{name} is {c:?} and cannot be set; only parameters and inputs can", self.model_identifier),
        }
        let text = text.trim();
        let what = || format!("{}.{name} = {text:?}", self.model_identifier);
        let value = match &var.kind {
            Kind::Real => Value::Real(
                text.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| anyhow!("{}: not a finite real number", what()))?,
            ),
            Kind::Integer => Value::Integer(text.parse().map_err(|_| anyhow!("{}: not an integer", what()))?),
            Kind::Boolean => Value::Boolean(match text.to_ascii_lowercase().as_str() {
                "true" | "1" | "on" | "yes" => true,
                "false" | "0" | "off" | "no" => false,
                _ => bail!("{}: not a boolean (true/false, 1/0, on/off)", what()),
            }),
            Kind::Enumeration { declared_type } => {
                let items = self.enum_items(declared_type);
                let by_name = items.iter().find(|(n, _)| n == text).map(|&(_, v)| v);
                let by_value = text.parse::<i32>().ok().filter(|v| items.iter().any(|(_, x)| x == v));
                match by_name.or(by_value) {
                    Some(v) => Value::Enumeration(v),
                    None => {
                        let list: Vec<String> = items.iter().map(|(n, v)| format!("{n} ({v})")).collect();
                        bail!("{}: not an item of {declared_type}; its items are {}", what(), list.join(", "))
                    }
                }
            }
            Kind::String | Kind::Other => bail!("{}: {} variables are not supported", what(), var.type_name),
        };
        Ok((var.value_reference, value))
    }

    /// The (name, value) items of the enumeration type `type_name`.
    pub fn enum_items(&self, type_name: &str) -> Vec<(String, i32)> {
        let e = &self.description.enumerations;
        e.iter().find(|(n, _)| n == type_name).map(|(_, items)| items.clone()).unwrap_or_default()
    }

    /// The start value of `name` as declared, typed.
    pub fn start_value(&self, name: &str) -> Result<Value> {
        let var = self.variable(name)?;
        let start =
            var.start.as_deref().ok_or_else(|| anyhow!("{}.{name} has no start value", self.model_identifier))?;
        let bad = || anyhow!("{}.{name}: start = {start:?} is not a {}", self.model_identifier, var.type_name);
        let value = match &var.kind {
            Kind::Real => Value::Real(start.parse().map_err(|_| bad())?),
            Kind::Integer => Value::Integer(start.parse().map_err(|_| bad())?),
            Kind::Enumeration { .. } => Value::Enumeration(start.parse().map_err(|_| bad())?),
            Kind::Boolean => Value::Boolean(start == "true" || start == "1"),
            Kind::String | Kind::Other => bail!("{}.{name} is a {}", self.model_identifier, var.type_name),
        };
        Ok(value)
    }

    /// Loads the binary and instantiates it for co-simulation, through the
    /// FMI version of the description.
    pub fn instantiate(&self, instance_name: &str, trace_calls: bool) -> Result<Instance> {
        let dir = self.unpacked.as_ref().ok_or_else(|| anyhow!("{} was not unpacked", self.path.display()))?;
        let v = self.fmi_version();
        Instance::new(v, dir.path(), &self.model_identifier, self.guid(), instance_name, trace_calls)
            .with_context(|| format!("instantiating {} ({v}) from {}", self.model_identifier, self.path.display()))
    }
}

/// Names in `names` close to `wanted`: same but for case, one contains the
/// other, or within a small edit distance. Best first, at most five.
pub fn close_matches(wanted: &str, names: &[&str]) -> Vec<String> {
    let w = wanted.to_ascii_lowercase();
    let mut scored: Vec<(usize, &str)> = names
        .iter()
        .filter_map(|&n| {
            let l = n.to_ascii_lowercase();
            let d = levenshtein(&w, &l);
            let limit = (w.len().max(l.len()) / 3).max(2);
            if l == w {
                Some((0, n))
            } else if w.len() >= 3 && l.len() >= 3 && (l.contains(&w) || w.contains(&l)) {
                Some((1 + d.min(limit), n))
            } else if d <= limit {
                Some((1 + d, n))
            } else {
                None
            }
        })
        .collect();
    scored.sort();
    scored.into_iter().take(5).map(|(_, n)| n.to_owned()).collect()
}

/// Edit distance (insertions, deletions, substitutions) between two strings.
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == cb { prev } else { 1 + prev.min(row[j]).min(cur) };
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="T" guid="{0}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="T"/>
  <TypeDefinitions>
    <SimpleType name="Model"><Enumeration><Item name="none" value="1"/><Item name="linear" value="2"/><Item name="external" value="5"/></Enumeration></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="time" value="1"/><Item name="energy" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="K_b" valueReference="202" causality="parameter" variability="fixed"><Real start="1000000"/></ScalarVariable>
    <ScalarVariable name="seed" valueReference="301" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="dob_enabled" valueReference="200" causality="parameter" variability="tunable"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="specimen_model" valueReference="210" causality="parameter" variability="fixed"><Enumeration declaredType="Model" start="1"/></ScalarVariable>
    <ScalarVariable name="table_acceleration" valueReference="12" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="degrading_mode" valueReference="211" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="5"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn values_are_typed_by_the_declared_type() {
        let f = Fmu::from_description_xml(XML).unwrap();
        assert_eq!(f.parse_value("K_b", "1e6").unwrap(), (202, Value::Real(1e6)));
        assert_eq!(f.parse_value("seed", "7").unwrap(), (301, Value::Integer(7)));
        assert_eq!(f.parse_value("dob_enabled", "off").unwrap(), (200, Value::Boolean(false)));
        assert_eq!(f.parse_value("dob_enabled", "TRUE").unwrap(), (200, Value::Boolean(true)));
        assert_eq!(f.parse_value("specimen_model", "linear").unwrap(), (210, Value::Enumeration(2)));
        assert_eq!(f.parse_value("specimen_model", "5").unwrap(), (210, Value::Enumeration(5)));
        // Regression: fmi-rs 0.3.4 reads only the first SimpleType; the second must work too.
        assert_eq!(f.parse_value("degrading_mode", "energy").unwrap(), (211, Value::Enumeration(2)));
        assert_eq!(f.start_value("K_b").unwrap(), Value::Real(1e6));
        assert_eq!(f.start_value("dob_enabled").unwrap(), Value::Boolean(true));
    }

    #[test]
    fn bad_values_and_names_are_explained() {
        let f = Fmu::from_description_xml(XML).unwrap();
        let msg = |r: Result<(u32, Value)>| format!("{:#}", r.unwrap_err());
        assert!(msg(f.parse_value("K_b", "stiff")).contains("not a finite real"));
        assert!(msg(f.parse_value("K_b", "inf")).contains("not a finite real"));
        assert!(msg(f.parse_value("seed", "1.5")).contains("not an integer"));
        assert!(msg(f.parse_value("dob_enabled", "maybe")).contains("not a boolean"));
        let e = msg(f.parse_value("specimen_model", "bouncy"));
        assert!(e.contains("none (1), linear (2), external (5)"), "{e}");
        assert!(msg(f.parse_value("specimen_model", "3")).contains("not an item"));
        let e = msg(f.parse_value("k_B", "1"));
        assert!(e.contains("did you mean K_b"), "{e}");
        assert!(msg(f.parse_value("table_acceleration", "1")).contains("cannot be set"));
        assert!(f.instantiate("x", false).is_err());
    }

    #[test]
    fn levenshtein_counts_edits() {
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(levenshtein("K_b", "K_b"), 0);
    }

    #[test]
    fn close_matches_suggest_the_intended_name() {
        let names = ["K_b", "K_b_end", "C_b", "M_b", "specimen_model", "dob_enabled", "table_acceleration"];
        assert_eq!(close_matches("k_b", &names)[0], "K_b");
        assert!(close_matches("specimen", &names).contains(&"specimen_model".to_owned()));
        assert_eq!(close_matches("dob_enable", &names), vec!["dob_enabled"]);
        // A one-letter name is not "contained" in every longer one.
        assert_eq!(close_matches("dob_enabeld", &["dob_enabled", "B", "C"]), vec!["dob_enabled"]);
        assert!(close_matches("zzzzzzzz", &names).is_empty());
    }
}
