//! Tables that break an FMI 2.0 rule are refused, with the variable named.

mod common;
use common::*;
use model_description::xml::to_xml;
use model_description::*;

fn refused(info: &ModelInfo) -> String {
    to_xml(info, "{guid}").expect_err("must be refused")
}

#[test]
fn duplicate_value_reference() {
    let info = with_changed("M_t", |v| v.vr = 20);
    let e = refused(&info);
    assert!(e.contains("M_t: value reference 20 is already used by K_sv"), "{e}");
}

#[test]
fn duplicate_name() {
    let info = with_changed("M_t", |v| v.name = "Ts");
    assert!(refused(&info).contains("Ts: name used twice"));
}

#[test]
fn unknown_unit() {
    let info =
        with_changed("K_b", |v| v.kind = Kind::Real { unit: Some("N/mm"), start: Some(1.0), min: None, max: None });
    let e = refused(&info);
    assert!(e.contains("K_b: unit \"N/mm\" is not defined"), "{e}");
}

#[test]
fn start_on_calculated_output() {
    let info = with_changed("table_displacement", |v| {
        v.kind = Kind::Real { unit: Some("m"), start: Some(0.0), min: None, max: None }
    });
    let e = refused(&info);
    assert!(e.contains("table_displacement: must not have a start value"), "{e}");
}

#[test]
fn missing_start_on_input_and_parameter() {
    let info =
        with_changed("valve_command", |v| v.kind = Kind::Real { unit: Some("V"), start: None, min: None, max: None });
    assert!(refused(&info).contains("valve_command: needs a start value"));
    let info = with_changed("noise_seed", |v| v.kind = Kind::Integer { start: None, min: None, max: None });
    assert!(refused(&info).contains("noise_seed: needs a start value"));
}

#[test]
fn dependency_on_a_non_input() {
    let info = with_changed("valve_feedthrough", |v| v.depends_on = Some(&["valve_command", "M_t"]));
    let e = refused(&info);
    assert!(e.contains("valve_feedthrough: depends on M_t, which is a Parameter, not an input"), "{e}");
    let info = with_changed("valve_feedthrough", |v| v.depends_on = Some(&["nothing"]));
    assert!(refused(&info).contains("valve_feedthrough: depends on \"nothing\", which is not a variable"));
    let info = with_changed("M_t", |v| v.depends_on = Some(&["valve_command"]));
    assert!(refused(&info).contains("M_t: depends_on is only for outputs"));
}

#[test]
fn enumeration_start_and_type() {
    let info =
        with_changed("specimen_model", |v| v.kind = Kind::Enumeration { type_name: "SpecimenModel", start: Some(7) });
    let e = refused(&info);
    assert!(e.contains("specimen_model: start 7 is not an item of SpecimenModel"), "{e}");
    let info = with_changed("specimen_model", |v| v.kind = Kind::Enumeration { type_name: "Nope", start: Some(1) });
    assert!(refused(&info).contains("specimen_model: enumeration type \"Nope\" is not declared"));
}

#[test]
fn range_and_finiteness() {
    let info =
        with_changed("M_t", |v| v.kind = Kind::Real { unit: Some("kg"), start: Some(-1.0), min: Some(0.0), max: None });
    assert!(refused(&info).contains("M_t: start = -1 outside [min, max] = [0, -]"));
    let info =
        with_changed("M_t", |v| v.kind = Kind::Real { unit: Some("kg"), start: Some(f64::NAN), min: None, max: None });
    assert!(refused(&info).contains("M_t: start = NaN must be finite"));
    let info = with_changed("noise_seed", |v| v.kind = Kind::Integer { start: Some(1), min: Some(5), max: Some(2) });
    assert!(refused(&info).contains("noise_seed: min = 5 > max = 2"));
}

#[test]
fn illegal_causality_variability_initial() {
    let info = with_changed("M_t", |v| v.variability = Variability::Continuous);
    assert!(refused(&info).contains("M_t: causality Parameter with variability Continuous is not allowed"));
    let info = with_changed("M_t", |v| v.initial = Some(Initial::Calculated));
    assert!(refused(&info).contains("M_t: initial Calculated is not allowed"));
    let info = with_changed("noise_seed", |v| v.variability = Variability::Continuous);
    assert!(refused(&info).contains("noise_seed: causality Parameter with variability Continuous"));
    let info = with_changed("step_count", |v| v.variability = Variability::Continuous);
    assert!(refused(&info).contains("step_count: only Real variables can be continuous"));
}

#[test]
fn type_name_clash_and_bad_identifier() {
    let info = with_changed("preset", |v| v.name = "SpecimenModel");
    assert!(refused(&info).contains("SpecimenModel: a variable may not have the name of a type"));
    let info = ModelInfo { model_identifier: "Shaking Table", ..SAMPLE };
    assert!(refused(&info).contains("modelIdentifier \"Shaking Table\" is not a C identifier"));
}

#[test]
fn every_violation_is_listed() {
    let mut vars = VARIABLES.to_vec();
    vars[8].vr = 20; // M_t
    vars[12].kind = Kind::Real { unit: Some("furlong"), start: Some(1.0), min: None, max: None }; // K_b
    let e = refused(&with_variables(vars));
    assert_eq!(e.lines().count(), 2, "{e}");
    assert!(e.contains("M_t") && e.contains("K_b"));
}
