//! Scenarios: what stands on the table, whether the DOB is on, and any other
//! parameter, by name. A scenario holds raw text assignments; [`resolve`] types
//! them against the FMUs' model descriptions, so a misspelt name or a bad value
//! is reported before anything runs.
//!
//! The file format is documented in `scenarios/paper.toml`, which is also the
//! built-in list of docs/scenarios.md.

use crate::fmu::{Fmu, Value};
use crate::master::MasterKind;
use crate::narrative::{self, Narrative};
use anyhow::{anyhow, bail, Context, Result};
use clap::ValueEnum;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;
use table_physics::{SPECIMEN_13_2HZ, SPECIMEN_3_9HZ, SPECIMEN_6_6HZ};

/// The built-in scenario list (docs/scenarios.md).
pub const PAPER_TOML: &str = include_str!("../scenarios/paper.toml");

/// The feedforward presets of docs/presets.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// A_I = 0.0369, V_I = 0.177, B = 0.025 (the FMU's start values).
    Tuned,
    /// A_I = 0.008, V_I = 0.12, B = 0.25 (Table 2 as printed).
    Paper,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Preset::Tuned => "tuned",
            Preset::Paper => "paper",
        }
    }

    /// (A_I, V_I, B).
    pub fn gains(self) -> [(&'static str, f64); 3] {
        match self {
            Preset::Tuned => [("A_I", 0.0369), ("V_I", 0.177), ("B", 0.025)],
            Preset::Paper => [("A_I", 0.008), ("V_I", 0.12), ("B", 0.25)],
        }
    }
}

/// Which FMU an assignment is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Plant,
    Controller,
    /// The specimen FMU of `run --specimen-fmu`.
    Specimen,
}

impl Side {
    pub fn prefix(self) -> &'static str {
        match self {
            Side::Plant => "plant",
            Side::Controller => "controller",
            Side::Specimen => "specimen",
        }
    }
}

/// `plant.K_b=1e6`: a variable of one FMU and the text of its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    pub side: Side,
    pub name: String,
    pub value: String,
}

impl Assignment {
    pub fn new(side: Side, name: &str, value: impl ToString) -> Self {
        Assignment { side, name: name.to_owned(), value: value.to_string() }
    }
}

impl FromStr for Assignment {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (lhs, value) =
            s.split_once('=').ok_or_else(|| format!("{s:?} is not FMU.VARIABLE=VALUE, e.g. plant.K_b=1e6"))?;
        let (fmu, name) = lhs.trim().split_once('.').ok_or_else(|| {
            format!("{lhs:?} names no FMU: write plant.{0}, controller.{0} or specimen.{0}", lhs.trim())
        })?;
        let side = match fmu {
            "plant" | "ShakingTable" => Side::Plant,
            "controller" | "DobController" => Side::Controller,
            "specimen" | "Specimen" => Side::Specimen,
            other => return Err(format!("unknown FMU {other:?} in {s:?}: use plant, controller or specimen")),
        };
        if name.is_empty() || value.trim().is_empty() {
            return Err(format!("{s:?} needs a variable name and a value"));
        }
        Ok(Assignment { side, name: name.to_owned(), value: value.trim().to_owned() })
    }
}

impl fmt::Display for Assignment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}={}", self.side.prefix(), self.name, self.value)
    }
}

/// The specimen shorthands of the command line and of scenario files.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Specimen {
    None,
    /// The plant's own M_b, K_b, C_b.
    Linear,
    /// A Table 1 specimen (docs/paper-reading.md#k_b): frequency label, K_b, C_b; M_b = 590 kg.
    Table1(&'static str, f64, f64),
    /// 6.55 → 3.86 Hz over 20–80 % of the run (8–32 s of 40 s; docs/scenarios.md#the-degrading-specimen).
    Degrading,
    /// The plant's own specimen, losing stiffness with the energy it dissipates.
    DegradingEnergy,
    /// The plant's own specimen as a hysteretic Bouc–Wen spring.
    BoucWen,
}

/// M_b of every Table 1 specimen, kg.
pub const M_B: f64 = SPECIMEN_6_6HZ.m_b;

impl FromStr for Specimen {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s.trim().trim_end_matches("Hz").trim_end_matches("hz").trim() {
            "none" | "bare" => Specimen::None,
            "linear" => Specimen::Linear,
            "degrading" | "degrading-time" => Specimen::Degrading,
            "degrading-energy" => Specimen::DegradingEnergy,
            "bouc_wen" | "bouc-wen" => Specimen::BoucWen,
            "3.9" => Specimen::Table1("3.9", SPECIMEN_3_9HZ.k_b, SPECIMEN_3_9HZ.c_b),
            "6.6" => Specimen::Table1("6.6", SPECIMEN_6_6HZ.k_b, SPECIMEN_6_6HZ.c_b),
            "13.2" => Specimen::Table1("13.2", SPECIMEN_13_2HZ.k_b, SPECIMEN_13_2HZ.c_b),
            _ => {
                return Err(format!(
                    "unknown specimen {s:?}: use none, linear, 3.9, 6.6, 13.2, degrading (in time), degrading-energy or bouc_wen"
                ))
            }
        })
    }
}

impl Specimen {
    /// A short identifier: bare, linear, degrading, 3.9Hz, ...
    pub fn key(&self) -> String {
        match self {
            Specimen::None => "bare".into(),
            Specimen::Linear => "linear".into(),
            Specimen::Degrading => "degrading".into(),
            Specimen::DegradingEnergy => "degrading-energy".into(),
            Specimen::BoucWen => "bouc_wen".into(),
            Specimen::Table1(f, ..) => format!("{f}Hz"),
        }
    }

    pub fn title(&self) -> String {
        match self {
            Specimen::None => "Bare table".into(),
            Specimen::Linear => "Linear specimen".into(),
            Specimen::Degrading => "Degrading 6.55 → 3.86 Hz".into(),
            Specimen::DegradingEnergy => "Energy-degrading specimen".into(),
            Specimen::BoucWen => "Bouc–Wen specimen".into(),
            Specimen::Table1(f, ..) => format!("{f} Hz specimen"),
        }
    }

    /// The plant assignments this shorthand stands for in a run of `duration` s.
    pub fn assignments(&self, duration: f64) -> Vec<Assignment> {
        let p = |n: &str, v: f64| Assignment::new(Side::Plant, n, format!("{v:?}"));
        let model = |m: &str| Assignment::new(Side::Plant, "specimen_model", m);
        match *self {
            Specimen::None => vec![model("none")],
            Specimen::Linear => vec![model("linear")],
            Specimen::Table1(_, k, c) => vec![model("linear"), p("M_b", M_B), p("K_b", k), p("C_b", c)],
            Specimen::Degrading => {
                let k = |f: f64| M_B * (2.0 * PI * f).powi(2);
                vec![
                    model("degrading"),
                    p("M_b", M_B),
                    p("K_b", k(6.55)),
                    p("K_b_end", k(3.86)),
                    // 20 % and 80 % of the run: 8 and 32 s of the paper's 40 s.
                    p("degrading_t_start", duration / 5.0),
                    p("degrading_t_end", duration * 4.0 / 5.0),
                    p("C_b", SPECIMEN_6_6HZ.c_b),
                ]
            }
            Specimen::DegradingEnergy => {
                vec![model("degrading"), Assignment::new(Side::Plant, "degrading_mode", "energy")]
            }
            Specimen::BoucWen => vec![model("bouc_wen")],
        }
    }
}

/// One run's description before it is typed against the FMUs.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub title: String,
    /// Pairs of one group (DOB off and on) are compared.
    pub group: String,
    pub specimen: Option<Specimen>,
    pub dob: Option<bool>,
    /// The scenario's own assignments, after the shorthands.
    pub sets: Vec<Assignment>,
    /// The specimen is the third FMU (Specimen.fmu); the plant gets
    /// `specimen_model = external`.
    pub specimen_fmu: bool,
    /// Named after the settings the FMUs report once initialized (the `run`
    /// flags' scenarios), rather than by a scenario file.
    pub auto_name: bool,
    /// A baseline: every specimen setting, of the scenario and of --set, is dropped.
    pub baseline_only: bool,
}

/// Whether a plant variable describes the specimen (dropped from a baseline).
pub fn is_specimen_variable(name: &str) -> bool {
    matches!(name, "specimen_model" | "M_b" | "K_b" | "C_b" | "K_b_end" | "specimen_force_external")
        || ["degrading_", "damage_", "bouc_wen_"].iter().any(|p| name.starts_with(p))
}

fn is_specimen_setting(a: &Assignment) -> bool {
    a.side == Side::Specimen || (a.side == Side::Plant && is_specimen_variable(&a.name))
}

impl Scenario {
    /// A scenario from the `run` command's flags.
    pub fn from_flags(specimen: Specimen, dob: bool) -> Scenario {
        let state = if dob { "dob" } else { "nodob" };
        let on = if dob { "on" } else { "off" };
        Scenario {
            name: format!("{}-{state}", specimen.key()),
            title: format!("{}, DOB {on}", specimen.title()),
            group: specimen.key(),
            specimen: Some(specimen),
            dob: Some(dob),
            sets: Vec::new(),
            specimen_fmu: false,
            auto_name: true,
            baseline_only: false,
        }
    }

    /// The same configuration with the specimen removed: the bare table, the
    /// same controller settings, no specimen setting (docs/scenarios.md#the-baseline).
    pub fn baseline(&self) -> Scenario {
        Scenario {
            name: format!("baseline-{}", self.name),
            title: format!("Bare table (baseline of {})", self.name),
            group: "baseline".into(),
            specimen: Some(Specimen::None),
            dob: self.dob,
            sets: self.sets.iter().filter(|a| !is_specimen_setting(a)).cloned().collect(),
            specimen_fmu: false,
            auto_name: true,
            baseline_only: true,
        }
    }

    /// `run --specimen-fmu`: the specimen is Specimen.fmu, the plant's is external.
    pub fn specimen_fmu(dob: bool) -> Scenario {
        let state = if dob { "dob" } else { "nodob" };
        let on = if dob { "on" } else { "off" };
        Scenario {
            name: format!("specimen-fmu-{state}"),
            title: format!("Specimen.fmu on the table, DOB {on}"),
            group: "specimen-fmu".into(),
            specimen: None,
            dob: Some(dob),
            sets: Vec::new(),
            specimen_fmu: true,
            auto_name: true,
            baseline_only: false,
        }
    }
}

/// A parsed scenario file: its settings and scenarios.
#[derive(Debug, Clone, Default)]
pub struct ScenarioFile {
    pub preset: Option<Preset>,
    pub seed: Option<i32>,
    pub duration: Option<f64>,
    pub master: Option<MasterKind>,
    pub step: Option<f64>,
    pub baseline: Option<String>,
    pub scenarios: Vec<Scenario>,
    /// Explanations for report.md (`[[narrative]]`).
    pub narratives: Vec<Narrative>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileFormat {
    preset: Option<Preset>,
    seed: Option<i32>,
    duration: Option<f64>,
    master: Option<MasterKind>,
    step: Option<f64>,
    baseline: Option<String>,
    #[serde(default)]
    scenario: Vec<EntryFormat>,
    #[serde(default)]
    narrative: Vec<Narrative>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EntryFormat {
    name: String,
    title: Option<String>,
    group: Option<String>,
    specimen: Option<String>,
    dob: Option<bool>,
    #[serde(default)]
    plant: toml::Table,
    #[serde(default)]
    controller: toml::Table,
}

fn table_assignments(side: Side, table: &toml::Table, scenario: &str) -> Result<Vec<Assignment>> {
    table
        .iter()
        .map(|(k, v)| {
            let text = match v {
                toml::Value::String(s) => s.clone(),
                toml::Value::Float(x) => format!("{x:?}"),
                toml::Value::Integer(i) => i.to_string(),
                toml::Value::Boolean(b) => b.to_string(),
                other => {
                    bail!("scenario {scenario:?}: {}.{k} = {other} is not a number, boolean or name", side.prefix())
                }
            };
            Ok(Assignment::new(side, k, text))
        })
        .collect()
}

impl ScenarioFile {
    pub fn parse(text: &str, origin: &str) -> Result<ScenarioFile> {
        let f: FileFormat = toml::from_str(text).with_context(|| format!("reading the scenario file {origin}"))?;
        let mut scenarios = Vec::new();
        for e in f.scenario {
            if e.name.is_empty() || e.name.contains(['/', '\\']) || e.name.starts_with('.') {
                bail!("{origin}: scenario name {:?} cannot be a file name", e.name);
            }
            if scenarios.iter().any(|s: &Scenario| s.name == e.name) {
                bail!("{origin}: two scenarios are named {:?}", e.name);
            }
            let specimen = e
                .specimen
                .as_deref()
                .map(Specimen::from_str)
                .transpose()
                .map_err(|m| anyhow!("{origin}: scenario {:?}: {m}", e.name))?;
            let mut sets = table_assignments(Side::Plant, &e.plant, &e.name)?;
            sets.extend(table_assignments(Side::Controller, &e.controller, &e.name)?);
            let group = e.group.or_else(|| specimen.map(|s| s.key())).unwrap_or_else(|| e.name.clone());
            scenarios.push(Scenario {
                title: e.title.unwrap_or_else(|| e.name.clone()),
                name: e.name,
                group,
                specimen,
                dob: e.dob,
                sets,
                specimen_fmu: false,
                auto_name: false,
                baseline_only: false,
            });
        }
        if scenarios.is_empty() {
            bail!("{origin} has no [[scenario]]");
        }
        if let Some(b) = &f.baseline {
            if !scenarios.iter().any(|s| &s.name == b) {
                bail!("{origin}: baseline {b:?} is not one of its scenarios");
            }
        }
        for n in &f.narrative {
            if !scenarios.iter().any(|s| s.group == n.group) {
                bail!("{origin}: narrative {:?} is about no group of its scenarios", n.group);
            }
            narrative::check(n, origin)?;
        }
        Ok(ScenarioFile {
            narratives: f.narrative,
            preset: f.preset,
            seed: f.seed,
            duration: f.duration,
            master: f.master,
            step: f.step,
            baseline: f.baseline,
            scenarios,
        })
    }

    /// The built-in list of docs/scenarios.md.
    pub fn paper() -> ScenarioFile {
        // The embedded file is checked by a unit test, so this cannot fail at run time.
        ScenarioFile::parse(PAPER_TOML, "scenarios/paper.toml").unwrap_or_default()
    }
}

/// The settings shared by every scenario of one invocation.
#[derive(Debug, Clone)]
pub struct Settings {
    pub preset: Preset,
    pub seed: Option<i32>,
    /// Seconds simulated; also the built-in signal's duration.
    pub duration: f64,
    pub master: MasterKind,
    /// Communication step; None: the controller's Ts.
    pub step: Option<f64>,
    /// The controller reads an external reference instead of its built-in one.
    pub external_reference: bool,
    /// The command line's --set, applied last.
    pub sets: Vec<Assignment>,
}

/// A scenario typed against the FMUs: what is set on each before initialization.
#[derive(Debug, Clone)]
pub struct Resolved {
    pub plant: Vec<(u32, Value)>,
    pub controller: Vec<(u32, Value)>,
    /// The specimen FMU's (empty without one).
    pub specimen: Vec<(u32, Value)>,
    /// Every assignment as applied, "plant.K_b = 1000000.0", in order.
    pub applied: Vec<String>,
    pub dob: bool,
    /// The controller's sample period, s.
    pub ts: f64,
    pub seed: i32,
}

struct Builder<'a> {
    plant: &'a Fmu,
    ctrl: &'a Fmu,
    specimen: Option<&'a Fmu>,
    out: Resolved,
    names: Vec<(Side, String)>,
}

impl Builder<'_> {
    fn set(&mut self, a: &Assignment) -> Result<()> {
        let fmu = match a.side {
            Side::Plant => self.plant,
            Side::Controller => self.ctrl,
            Side::Specimen => {
                self.specimen.ok_or_else(|| anyhow!("{a}: there is no specimen FMU (run --specimen-fmu)"))?
            }
        };
        let (vr, value) = fmu.parse_value(&a.name, &a.value).with_context(|| format!("in {a}"))?;
        let list = match a.side {
            Side::Plant => &mut self.out.plant,
            Side::Controller => &mut self.out.controller,
            Side::Specimen => &mut self.out.specimen,
        };
        // A later assignment of the same variable replaces the earlier one.
        if let Some(i) = list.iter().position(|(v, _)| *v == vr) {
            list.remove(i);
            let j = self.names.iter().position(|(s, n)| *s == a.side && *n == a.name);
            if let Some(j) = j {
                self.names.remove(j);
                self.out.applied.remove(j);
            }
        }
        list.push((vr, value));
        self.names.push((a.side, a.name.clone()));
        let shown = match value {
            Value::Enumeration(v) if a.value.parse::<i32>().is_err() => format!("{} ({v})", a.value),
            v => v.to_string(),
        };
        self.out.applied.push(format!("{}.{} = {shown}", a.side.prefix(), a.name));
        Ok(())
    }

    fn plant_value(&self, name: &str) -> Result<Value> {
        let vr = self.plant.vr(name)?;
        match self.out.plant.iter().find(|(v, _)| *v == vr) {
            Some(&(_, value)) => Ok(value),
            None => self.plant.start_value(name),
        }
    }

    /// A time-degrading specimen must degrade within the run: a window that
    /// ends after it would give the numbers of a linear specimen, quietly.
    fn check_degrading_window(&self, duration: f64) -> Result<()> {
        let (_, degrading) = self.plant.parse_value("specimen_model", "degrading")?;
        let (_, time) = self.plant.parse_value("degrading_mode", "time")?;
        if self.plant_value("specimen_model")? != degrading || self.plant_value("degrading_mode")? != time {
            return Ok(());
        }
        let (Value::Real(t0), Value::Real(t1)) =
            (self.plant_value("degrading_t_start")?, self.plant_value("degrading_t_end")?)
        else {
            bail!("plant.degrading_t_start and degrading_t_end must be reals");
        };
        if t1 > duration {
            bail!(
                "the degrading window plant.degrading_t_start = {t0} s .. degrading_t_end = {t1} s ends after the run's \
                 {duration} s: set a window inside the run (--set plant.degrading_t_end=...) or a longer --duration"
            );
        }
        Ok(())
    }

    fn controller_value(&self, name: &str) -> Result<Value> {
        let vr = self.ctrl.vr(name)?;
        match self.out.controller.iter().find(|(v, _)| *v == vr) {
            Some(&(_, value)) => Ok(value),
            None => self.ctrl.start_value(name),
        }
    }
}

/// Types every assignment of `sc` under `st` against the FMUs, in the
/// documented order: preset, reference, specimen, dob, the scenario's own, --set.
/// `specimen` is the specimen FMU, used by scenarios with `specimen_fmu`; in
/// the others `specimen.*` assignments of --set are skipped (the bare baseline
/// of `run --specimen-fmu` has no specimen).
pub fn resolve(plant: &Fmu, ctrl: &Fmu, specimen: Option<&Fmu>, sc: &Scenario, st: &Settings) -> Result<Resolved> {
    let empty =
        Resolved { plant: vec![], controller: vec![], specimen: vec![], applied: vec![], dob: true, ts: 0.0, seed: 0 };
    if sc.specimen_fmu && specimen.is_none() {
        bail!("scenario {:?} needs the specimen FMU", sc.name);
    }
    let specimen = specimen.filter(|_| sc.specimen_fmu);
    let mut b = Builder { plant, ctrl, specimen, out: empty, names: vec![] };
    let c = |n: &str, v: String| Assignment::new(Side::Controller, n, v);
    for (n, v) in st.preset.gains() {
        b.set(&c(n, format!("{v:?}")))?;
    }
    if st.external_reference {
        b.set(&c("reference_source", "external".into()))?;
    } else {
        b.set(&c("reference_source", "builtin".into()))?;
        b.set(&c("reference_duration", format!("{:?}", st.duration)))?;
        // The ramps must fit twice into the record; a short run gets shorter ramps.
        if let Value::Real(ramp) = ctrl.start_value("reference_ramp")? {
            if st.duration <= 4.0 * ramp {
                b.set(&c("reference_ramp", format!("{:?}", st.duration / 4.0)))?;
            }
        }
        if let Some(seed) = st.seed {
            b.set(&c("reference_seed", seed.to_string()))?;
        }
    }
    for a in sc.specimen.map(|s| s.assignments(st.duration)).unwrap_or_default() {
        b.set(&a)?;
    }
    if sc.specimen_fmu {
        b.set(&Assignment::new(Side::Plant, "specimen_model", "external"))?;
    }
    if let Some(dob) = sc.dob {
        b.set(&c("dob_enabled", dob.to_string()))?;
    }
    let has_specimen = b.specimen.is_some();
    let keep =
        |a: &&Assignment| (a.side != Side::Specimen || has_specimen) && !(sc.baseline_only && is_specimen_setting(a));
    for a in sc.sets.iter().chain(&st.sets).filter(keep) {
        b.set(a).with_context(|| format!("scenario {:?}", sc.name))?;
    }
    b.check_degrading_window(st.duration).with_context(|| format!("scenario {:?}", sc.name))?;
    b.out.dob = matches!(b.controller_value("dob_enabled")?, Value::Boolean(true));
    b.out.ts = match b.controller_value("Ts")? {
        Value::Real(ts) if ts > 0.0 => ts,
        other => bail!("controller.Ts = {other} is not a positive sample period"),
    };
    b.out.seed = match b.controller_value("reference_seed")? {
        Value::Integer(s) => s,
        _ => 0,
    };
    Ok(b.out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_parse_from_the_command_line() {
        let a: Assignment = "plant.K_b=1e6".parse().unwrap();
        assert_eq!(a, Assignment::new(Side::Plant, "K_b", "1e6"));
        let a: Assignment = "controller.dob_enabled = false".parse().unwrap();
        assert_eq!(a, Assignment::new(Side::Controller, "dob_enabled", "false"));
        let a: Assignment = "DobController.reference_source=builtin".parse().unwrap();
        assert_eq!(a.side, Side::Controller);
        assert!("K_b=1e6".parse::<Assignment>().unwrap_err().contains("plant.K_b"));
        assert!("plant.K_b".parse::<Assignment>().is_err());
        assert!("table.K_b=1".parse::<Assignment>().unwrap_err().contains("unknown FMU"));
        assert_eq!("specimen.k_1=2e6".parse::<Assignment>().unwrap(), Assignment::new(Side::Specimen, "k_1", "2e6"));
        assert!("plant.K_b=".parse::<Assignment>().is_err());
    }

    #[test]
    fn specimens_parse_and_expand() {
        assert_eq!("13.2".parse::<Specimen>().unwrap(), Specimen::Table1("13.2", 4.06e6, 97.86), "Table 1");
        assert_eq!("6.6Hz".parse::<Specimen>().unwrap().key(), "6.6Hz");
        assert_eq!("bare".parse::<Specimen>().unwrap(), Specimen::None);
        assert!("7".parse::<Specimen>().is_err());
        let d = Specimen::Degrading.assignments(40.0);
        let kb: f64 = d.iter().find(|a| a.name == "K_b").unwrap().value.parse().unwrap();
        let kb_end: f64 = d.iter().find(|a| a.name == "K_b_end").unwrap().value.parse().unwrap();
        assert!(((kb / M_B).sqrt() / (2.0 * PI) - 6.55).abs() < 1e-12);
        assert!(((kb_end / M_B).sqrt() / (2.0 * PI) - 3.86).abs() < 1e-12);
        // The window is 20–80 % of the run: exactly 8 and 32 s at 40 s, 1 and 4 s at 5 s.
        let at = |d: &[Assignment], n: &str| d.iter().find(|a| a.name == n).unwrap().value.clone();
        assert_eq!((at(&d, "degrading_t_start"), at(&d, "degrading_t_end")), ("8.0".into(), "32.0".into()));
        let d = Specimen::Degrading.assignments(5.0);
        assert_eq!((at(&d, "degrading_t_start"), at(&d, "degrading_t_end")), ("1.0".into(), "4.0".into()));
        assert_eq!("bouc_wen".parse::<Specimen>().unwrap(), Specimen::BoucWen);
        assert_eq!("degrading-energy".parse::<Specimen>().unwrap().key(), "degrading-energy");
    }

    #[test]
    fn a_baseline_drops_every_specimen_setting_and_keeps_the_rest() {
        let mut s = Scenario::from_flags(Specimen::Linear, false);
        s.sets = vec![
            Assignment::new(Side::Plant, "specimen_model", "bouc_wen"),
            Assignment::new(Side::Plant, "bouc_wen_alpha", "0.2"),
            Assignment::new(Side::Plant, "K_j", "4e8"),
            Assignment::new(Side::Controller, "dob_enabled", "true"),
            Assignment::new(Side::Specimen, "k_1", "2e6"),
        ];
        let b = s.baseline();
        assert_eq!(b.specimen, Some(Specimen::None));
        assert_eq!(b.dob, Some(false));
        let names: Vec<&str> = b.sets.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["K_j", "dob_enabled"]);
        assert!(b.baseline_only && !b.specimen_fmu);
    }

    #[test]
    fn the_paper_list_parses() {
        let f = ScenarioFile::parse(PAPER_TOML, "paper.toml").unwrap();
        assert_eq!(f.scenarios.len(), 10);
        assert_eq!(f.baseline, None, "each scenario has its own baseline");
        assert_eq!(f.preset, Some(Preset::Tuned));
        let groups: Vec<&str> = f.scenarios.iter().map(|s| s.group.as_str()).collect();
        assert_eq!(groups.iter().filter(|g| **g == "13.2Hz").count(), 2);
        assert!(f.scenarios.iter().all(|s| s.dob.is_some() && s.specimen.is_some()));
    }

    #[test]
    fn scenario_tables_become_assignments() {
        let text = r#"
            master = "jacobi"
            [[scenario]]
            name = "soft"
            specimen = "linear"
            [scenario.plant]
            K_b = 2.5e5
            specimen_model = "linear"
            [scenario.controller]
            dob_enabled = false
            reference_seed = 7
        "#;
        let f = ScenarioFile::parse(text, "test").unwrap();
        assert_eq!(f.master, Some(MasterKind::Jacobi));
        let s = &f.scenarios[0];
        assert_eq!(s.group, "linear");
        assert!(s.sets.contains(&Assignment::new(Side::Plant, "K_b", "250000.0")));
        assert!(s.sets.contains(&Assignment::new(Side::Controller, "dob_enabled", "false")));
        assert!(s.sets.contains(&Assignment::new(Side::Controller, "reference_seed", "7")));
    }

    #[test]
    fn bad_scenario_files_are_refused_with_the_reason() {
        let e = ScenarioFile::parse("[[scenario]]\nname = \"a\"\nspecimen = \"7\"\n", "f").unwrap_err();
        assert!(format!("{e:#}").contains("unknown specimen"));
        let e = ScenarioFile::parse("[[scenario]]\nname = \"a\"\nsurprise = 1\n", "f").unwrap_err();
        assert!(format!("{e:#}").contains("surprise"));
        let e = ScenarioFile::parse("baseline = \"x\"\n[[scenario]]\nname = \"a\"\n", "f").unwrap_err();
        assert!(format!("{e:#}").contains("baseline"));
        assert!(ScenarioFile::parse("", "f").is_err());
    }
}
