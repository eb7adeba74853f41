//! A run's name and title from the settings the FMUs report once initialized
//! (`master::READ_BACK`), so `--dob on --set controller.dob_enabled=false` is
//! called `…-nodob`, and `--specimen linear --set plant.specimen_model=bouc_wen`
//! is called `bouc_wen-…`: the label says what ran, not what was asked for.

use crate::fmu::{Fmu, Value};
use crate::scenario::{Scenario, Specimen, M_B};
use std::f64::consts::PI;

/// (name, title, group) of a run, e.g. ("6.6Hz-nodob", "6.6 Hz specimen, DOB off", "6.6Hz").
pub fn label(plant: &Fmu, settings: &[(String, Value)]) -> (String, String, String) {
    let real = |n: &str| match get(settings, n) {
        Some(Value::Real(x)) => x,
        _ => f64::NAN,
    };
    let item = |var: &str, type_name: &str| {
        let v = match get(settings, var) {
            Some(Value::Enumeration(v)) => v,
            _ => return String::new(),
        };
        plant.enum_items(type_name).into_iter().find(|(_, x)| *x == v).map(|(n, _)| n).unwrap_or_default()
    };
    let (m_b, k_b, c_b) = (real("plant.M_b"), real("plant.K_b"), real("plant.C_b"));
    let f = |k: f64| (k / m_b).sqrt() / (2.0 * PI);
    let (key, title) = match item("plant.specimen_model", "SpecimenModel").as_str() {
        "none" => ("bare".to_string(), "Bare table".to_string()),
        "linear" => match table1(m_b, k_b, c_b) {
            Some(s) => (s.key(), s.title()),
            None => (format!("linear-{:.2}Hz", f(k_b)), format!("Linear specimen, f_n = {:.2} Hz", f(k_b))),
        },
        "degrading" if item("plant.degrading_mode", "DegradingMode") == "energy" => {
            ("degrading-energy".into(), format!("Energy-degrading specimen from {:.2} Hz", f(k_b)))
        }
        "degrading" => (
            "degrading".into(),
            format!(
                "Degrading specimen {:.2} → {:.2} Hz ({}–{} s)",
                f(k_b),
                f(real("plant.K_b_end")),
                real("plant.degrading_t_start"),
                real("plant.degrading_t_end")
            ),
        ),
        "bouc_wen" => ("bouc_wen".into(), format!("Bouc–Wen specimen, initially {:.2} Hz", f(k_b))),
        "external" => ("specimen-fmu".into(), "Specimen.fmu on the table".into()),
        other => (other.to_string(), format!("specimen_model {other}")),
    };
    let dob = matches!(get(settings, "controller.dob_enabled"), Some(Value::Boolean(true)));
    let (state, on) = if dob { ("dob", "on") } else { ("nodob", "off") };
    (format!("{key}-{state}"), format!("{title}, DOB {on}"), key)
}

/// Whether a scenario file's declared `specimen` and `dob` agree with what ran
/// (the read-back `group` of [`label`] and DOB state).
pub fn declares(s: &Scenario, group: &str, dob: bool) -> bool {
    let specimen = match s.specimen {
        None => true,
        // The plant's own parameters: any linear label.
        Some(Specimen::Linear) => group.starts_with("linear") || group.ends_with("Hz"),
        Some(sp) => sp.key() == group,
    };
    specimen && s.dob.is_none_or(|d| d == dob)
}

fn get(settings: &[(String, Value)], name: &str) -> Option<Value> {
    settings.iter().find(|(n, _)| n == name).map(|&(_, v)| v)
}

/// The Table 1 specimen with exactly these parameters, if any.
fn table1(m_b: f64, k_b: f64, c_b: f64) -> Option<Specimen> {
    ["3.9", "6.6", "13.2"]
        .iter()
        .filter_map(|s| s.parse::<Specimen>().ok())
        .find(|s| matches!(*s, Specimen::Table1(_, k, c) if m_b == M_B && k == k_b && c == c_b))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plant's two enumerations with the items and values of fmu-plant/src/variables.rs.
    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="P" guid="{0}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="P"/>
  <TypeDefinitions>
    <SimpleType name="SpecimenModel"><Enumeration><Item name="none" value="1"/><Item name="linear" value="2"/><Item name="degrading" value="3"/><Item name="bouc_wen" value="4"/><Item name="external" value="5"/></Enumeration></SimpleType>
    <SimpleType name="DegradingMode"><Enumeration><Item name="time" value="1"/><Item name="energy" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="specimen_model" valueReference="200" causality="parameter" variability="fixed"><Enumeration declaredType="SpecimenModel" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

    const SIX: table_physics::LinearSpecimen = table_physics::SPECIMEN_6_6HZ;

    fn settings(model: i32, k_b: f64, dob: bool) -> Vec<(String, Value)> {
        vec![
            ("plant.specimen_model".into(), Value::Enumeration(model)),
            ("plant.M_b".into(), Value::Real(SIX.m_b)),
            ("plant.K_b".into(), Value::Real(k_b)),
            ("plant.C_b".into(), Value::Real(SIX.c_b)),
            ("controller.dob_enabled".into(), Value::Boolean(dob)),
        ]
    }

    #[test]
    fn labels_follow_what_the_fmus_report() {
        let plant = Fmu::from_description_xml(XML).unwrap();
        assert_eq!(label(&plant, &settings(2, SIX.k_b, false)).0, "6.6Hz-nodob");
        let (name, title, group) = label(&plant, &settings(2, 2.0e6, true));
        // √(2e6/590)/2π = 9.266 Hz.
        assert_eq!((name.as_str(), group.as_str()), ("linear-9.27Hz-dob", "linear-9.27Hz"));
        assert!(title.ends_with("DOB on"), "{title}");
        assert_eq!(label(&plant, &settings(4, SIX.k_b, true)).0, "bouc_wen-dob");
        assert_eq!(label(&plant, &settings(1, SIX.k_b, false)).0, "bare-nodob");
    }
}
