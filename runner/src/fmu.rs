//! Loading an FMU the way any FMI master does: unzip the archive, parse its
//! `modelDescription.xml`, load the platform binary, and address variables by
//! the names the description declares. Nothing here knows the models.
//!
//! The importer is `fmi-rs`; this module adds what a master needs on top of it:
//! errors that name the call, the instance and the FMU's own log messages;
//! values typed by the variable's declared type; and name look-up that suggests
//! close matches.

use anyhow::{anyhow, bail, Context, Result};
use fmi_rs::fmi2::log::Logger;
use fmi_rs::fmi2::types::{fmi2False, fmi2Status, fmi2True, fmi2ValueReference};
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::model_description::fmi2::{Causality, ModelDescription, ScalarVariable, VariableType};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// An unpacked FMU: its description and the directory its archive was extracted to.
/// Instances are made from it on any thread; the directory lives as long as this.
pub struct Fmu {
    /// The `.fmu` archive this was loaded from.
    pub path: PathBuf,
    pub description: ModelDescription,
    pub model_identifier: String,
    /// Every enumeration type's (name, value) items. Read from the XML here:
    /// fmi-rs 0.3.4 keeps only the first SimpleType of TypeDefinitions.
    enumerations: Vec<(String, Vec<(String, i32)>)>,
    /// None only for a description parsed on its own (tests).
    unpacked: Option<tempfile::TempDir>,
}

/// A value typed by the variable it is meant for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    /// An enumeration's item value (set through fmi2SetInteger).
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

/// An enumeration type's name and its items (name, value).
type Enumeration = (String, Vec<(String, i32)>);

/// The enumeration types of a modelDescription.xml with their items.
fn enumerations(xml: &str) -> Result<Vec<Enumeration>> {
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

impl Fmu {
    /// Extracts `path` into a temporary directory and parses its model description.
    pub fn load(path: &Path) -> Result<Fmu> {
        let unpacked = tempfile::Builder::new()
            .prefix("shaketable-fmu-")
            .tempdir()
            .context("creating a directory to unpack the FMU into")?;
        fmi_rs::zip::extract_zip_archive(path, unpacked.path())
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("unzipping {}", path.display()))?;
        let md_path = unpacked.path().join("modelDescription.xml");
        let description = ModelDescription::from_path(&md_path)
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("reading modelDescription.xml of {}", path.display()))?;
        let model_identifier = description
            .coSimulation
            .as_ref()
            .map(|cs| cs.modelIdentifier.clone())
            .ok_or_else(|| anyhow!("{} does not support co-simulation", path.display()))?;
        let xml = std::fs::read_to_string(&md_path).with_context(|| format!("reading {}", md_path.display()))?;
        let enumerations = enumerations(&xml)?;
        Ok(Fmu { path: path.to_owned(), description, model_identifier, enumerations, unpacked: Some(unpacked) })
    }

    /// An FMU known only by its description: typing and look-up work, instantiation does not.
    #[cfg(test)]
    pub fn from_description_xml(xml: &str) -> Result<Fmu> {
        let description = ModelDescription::from_string(xml).map_err(|e| anyhow!("{e}"))?;
        let model_identifier = description.coSimulation.as_ref().map(|c| c.modelIdentifier.clone()).unwrap_or_default();
        let enumerations = enumerations(xml)?;
        Ok(Fmu { path: PathBuf::from("test.fmu"), description, model_identifier, enumerations, unpacked: None })
    }

    pub fn guid(&self) -> &str {
        &self.description.guid
    }

    /// The variable called `name`, or an error listing the closest names.
    pub fn variable(&self, name: &str) -> Result<&ScalarVariable> {
        if let Some(v) = self.description.modelVariables.iter().find(|v| v.name == name) {
            return Ok(v);
        }
        let names: Vec<&str> = self.description.modelVariables.iter().map(|v| v.name.as_str()).collect();
        let close = close_matches(name, &names);
        let hint = if close.is_empty() {
            format!("run `shaketable info` to list its {} variables", names.len())
        } else {
            format!("did you mean {}?", close.join(", "))
        };
        bail!("{} has no variable named {name:?}; {hint}", self.model_identifier)
    }

    /// The value reference of `name`.
    pub fn vr(&self, name: &str) -> Result<fmi2ValueReference> {
        Ok(self.variable(name)?.valueReference)
    }

    /// The value references of `names`, in order.
    pub fn vrs(&self, names: &[&str]) -> Result<Vec<fmi2ValueReference>> {
        names.iter().map(|n| self.vr(n)).collect()
    }

    /// Whether output `output` depends directly on input `input`, as the
    /// description's ModelStructure declares (no `dependencies` attribute
    /// means: on every input, FMI 2.0 section 2.2.8).
    pub fn depends_on(&self, output: &str, input: &str) -> Result<bool> {
        let vars = &self.description.modelVariables;
        let index = |name: &str| -> Result<u32> {
            self.variable(name)?;
            Ok(vars.iter().position(|v| v.name == name).map_or(0, |i| i as u32 + 1))
        };
        let (o, i) = (index(output)?, index(input)?);
        let unknown = self.description.outputs.iter().find(|u| u.index == o).ok_or_else(|| {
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
        let value = match &var.variableType {
            VariableType::Real { .. } => Value::Real(
                text.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| anyhow!("{}: not a finite real number", what()))?,
            ),
            VariableType::Integer { .. } => {
                Value::Integer(text.parse().map_err(|_| anyhow!("{}: not an integer", what()))?)
            }
            VariableType::Boolean { .. } => Value::Boolean(match text.to_ascii_lowercase().as_str() {
                "true" | "1" | "on" | "yes" => true,
                "false" | "0" | "off" | "no" => false,
                _ => bail!("{}: not a boolean (true/false, 1/0, on/off)", what()),
            }),
            VariableType::Enumeration { declaredType, .. } => {
                let items = self.enum_items(declaredType);
                let by_name = items.iter().find(|(n, _)| n == text).map(|&(_, v)| v);
                let by_value = text.parse::<i32>().ok().filter(|v| items.iter().any(|(_, x)| x == v));
                match by_name.or(by_value) {
                    Some(v) => Value::Enumeration(v),
                    None => {
                        let list: Vec<String> = items.iter().map(|(n, v)| format!("{n} ({v})")).collect();
                        bail!("{}: not an item of {declaredType}; its items are {}", what(), list.join(", "))
                    }
                }
            }
            VariableType::String { .. } => bail!("{}: string variables are not supported", what()),
        };
        Ok((var.valueReference, value))
    }

    /// The (name, value) items of the enumeration type `type_name`.
    pub fn enum_items(&self, type_name: &str) -> Vec<(String, i32)> {
        self.enumerations.iter().find(|(n, _)| n == type_name).map(|(_, items)| items.clone()).unwrap_or_default()
    }

    /// The start value of `name` as declared, typed.
    pub fn start_value(&self, name: &str) -> Result<Value> {
        let var = self.variable(name)?;
        let start = var
            .variableType
            .start()
            .clone()
            .ok_or_else(|| anyhow!("{}.{name} has no start value", self.model_identifier))?;
        let value = match &var.variableType {
            VariableType::Real { .. } => Value::Real(start.parse()?),
            VariableType::Integer { .. } => Value::Integer(start.parse()?),
            VariableType::Enumeration { .. } => Value::Enumeration(start.parse()?),
            VariableType::Boolean { .. } => Value::Boolean(start == "true" || start == "1"),
            VariableType::String { .. } => bail!("{}.{name} is a string", self.model_identifier),
        };
        Ok(value)
    }

    /// Loads the binary and instantiates it for co-simulation.
    pub fn instantiate(&self, instance_name: &str, trace_calls: bool) -> Result<Instance> {
        let dir = self.unpacked.as_ref().ok_or_else(|| anyhow!("{} was not unpacked", self.path.display()))?;
        let log = Arc::new(Collector::new(instance_name, trace_calls));
        let fmu = FMU2::<CS>::new(
            dir.path(),
            &self.model_identifier,
            instance_name,
            &self.description.guid,
            false,
            true,
            trace_calls,
            log.clone(),
            false,
        )
        .map_err(|e| anyhow!("{e}{}", log.tail()))
        .with_context(|| format!("instantiating {} from {}", self.model_identifier, self.path.display()))?;
        Ok(Instance { fmu, log, name: instance_name.to_owned() })
    }
}

/// A co-simulation instance. Every call checks its status: anything worse than
/// fmi2Warning is an error that names the call and carries the FMU's messages.
pub struct Instance {
    fmu: Arc<FMU2<CS>>,
    log: Arc<Collector>,
    pub name: String,
}

impl Instance {
    fn check(&self, status: fmi2Status, call: impl FnOnce() -> String) -> Result<()> {
        if status > fmi2Status::Warning {
            bail!("{}: {} returned {status:?}{}", self.name, call(), self.log.tail());
        }
        Ok(())
    }

    pub fn setup_experiment(&self, start: f64, stop: f64) -> Result<()> {
        let s = self.fmu.setupExperiment(None, start, Some(stop));
        self.check(s, || format!("fmi2SetupExperiment(startTime={start}, stopTime={stop})"))
    }

    pub fn enter_initialization_mode(&self) -> Result<()> {
        self.check(self.fmu.enterInitializationMode(), || "fmi2EnterInitializationMode".into())
    }

    pub fn exit_initialization_mode(&self) -> Result<()> {
        self.check(self.fmu.exitInitializationMode(), || "fmi2ExitInitializationMode".into())
    }

    pub fn terminate(&self) -> Result<()> {
        self.check(self.fmu.terminate(), || "fmi2Terminate".into())
    }

    /// Sets one typed value.
    pub fn set(&self, vr: fmi2ValueReference, value: Value) -> Result<()> {
        let status = match value {
            Value::Real(x) => self.fmu.setReal(&[vr], &[x]),
            Value::Integer(i) | Value::Enumeration(i) => self.fmu.setInteger(&[vr], &[i]),
            Value::Boolean(b) => self.fmu.setBoolean(&[vr], &[if b { fmi2True } else { fmi2False }]),
        };
        self.check(status, || format!("setting value reference {vr} to {value}"))
    }

    /// Reads one value back, typed like `like` (the type the variable was set with).
    pub fn get(&self, vr: fmi2ValueReference, like: Value) -> Result<Value> {
        let call = || format!("reading value reference {vr} back");
        Ok(match like {
            Value::Real(_) => {
                let mut x = [0.0];
                self.check(self.fmu.getReal(&[vr], &mut x), call)?;
                Value::Real(x[0])
            }
            Value::Integer(_) | Value::Enumeration(_) => {
                let mut i = [0];
                self.check(self.fmu.getInteger(&[vr], &mut i), call)?;
                if matches!(like, Value::Integer(_)) {
                    Value::Integer(i[0])
                } else {
                    Value::Enumeration(i[0])
                }
            }
            Value::Boolean(_) => {
                let mut b = [fmi2False];
                self.check(self.fmu.getBoolean(&[vr], &mut b), call)?;
                Value::Boolean(b[0] != fmi2False)
            }
        })
    }

    /// fmi2SetReal; `vrs` and `values` have the same length (the master's buffers).
    #[inline]
    pub fn set_real(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> Result<()> {
        let s = self.fmu.setReal(vrs, values);
        self.check(s, || format!("fmi2SetReal(vr={vrs:?}, values={values:?})"))
    }

    /// fmi2GetReal into a preallocated buffer.
    #[inline]
    pub fn get_real(&self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> Result<()> {
        let s = self.fmu.getReal(vrs, values);
        self.check(s, || format!("fmi2GetReal(vr={vrs:?})"))
    }

    #[inline]
    pub fn do_step(&self, t: f64, h: f64) -> Result<()> {
        let s = self.fmu.doStep(t, h, fmi2True);
        self.check(s, || format!("fmi2DoStep(currentCommunicationPoint={t}, communicationStepSize={h})"))
    }

    /// The warnings the FMU logged, for the run's summary.
    pub fn warnings(&self) -> Vec<String> {
        self.log.warnings()
    }
}

/// Keeps the FMU's log messages (the last few, and every warning up to a cap),
/// so errors can show them; optionally traces every FMI call to stderr.
struct Collector {
    instance: String,
    trace: bool,
    inner: Mutex<CollectorState>,
}

#[derive(Default)]
struct CollectorState {
    recent: std::collections::VecDeque<String>,
    warnings: Vec<String>,
    dropped_warnings: usize,
}

const RECENT: usize = 8;
const MAX_WARNINGS: usize = 20;

impl Collector {
    fn new(instance: &str, trace: bool) -> Self {
        Collector { instance: instance.to_owned(), trace, inner: Mutex::new(CollectorState::default()) }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, CollectorState> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The recent messages, formatted to follow an error line.
    fn tail(&self) -> String {
        let st = self.lock();
        if st.recent.is_empty() {
            return String::new();
        }
        let lines: Vec<String> = st.recent.iter().map(|m| format!("\n  FMU log: {m}")).collect();
        lines.concat()
    }

    fn warnings(&self) -> Vec<String> {
        let st = self.lock();
        let mut w = st.warnings.clone();
        if st.dropped_warnings > 0 {
            w.push(format!("... and {} more warnings", st.dropped_warnings));
        }
        w
    }
}

impl Logger for Collector {
    fn log_call(&self, _status: fmi2Status, message: &str) {
        if self.trace {
            eprintln!("[FMI {}] {message}", self.instance);
        }
    }

    fn log_message(&self, status: fmi2Status, category: &str, message: &str) {
        let line = format!("[{status:?}] [{category}] {}", message.trim_end());
        if self.trace {
            eprintln!("[FMI {}] {line}", self.instance);
        }
        let mut st = self.lock();
        if st.recent.len() == RECENT {
            st.recent.pop_front();
        }
        st.recent.push_back(line.clone());
        if status == fmi2Status::Warning {
            if st.warnings.len() < MAX_WARNINGS {
                st.warnings.push(line);
            } else {
                st.dropped_warnings += 1;
            }
        }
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
