//! The model descriptions inside the packaged FMUs, checked by the fmi-rs
//! crate's FMI 2.0 validation, and against the contract of docs/interface.md.
//! (fmpy's validate_fmu, fmu-manipulation-toolbox's `fmutool -check` and the
//! XSD validation run in tests/python/test_conformance.py.)

use conformance::*;
use fmi_rs::model_description::fmi2::{Causality, ModelDescription, VariableType};

/// `ModelDescription::from_string(xml)` then `.validate()`: no problem.
#[test]
fn fmi_rs_validation_finds_no_problem() {
    for fmu in Fmu::all() {
        let md = ModelDescription::from_string(&fmu.xml).unwrap_or_else(|e| panic!("{}: {e:?}", fmu.model_identifier));
        let problems: Vec<String> = md.validate().into_iter().map(|p| p.message).collect();
        println!("checkers: fmi-rs validation of {}: {} problems", fmu.model_identifier, problems.len());
        assert!(problems.is_empty(), "{}: fmi-rs validation: {problems:#?}", fmu.model_identifier);
        let cs = md.coSimulation.as_ref().expect("a CoSimulation element");
        assert_eq!(cs.modelIdentifier, fmu.model_identifier);
        assert!(md.modelExchange.is_none(), "fmi2Instantiate refuses fmi2ModelExchange, so the XML must not offer it");
    }
}

/// The capability flags promise only what the binary does (each checked by
/// the misuse suite): FMU state get/set and serialization work, directional
/// derivatives and input interpolation are refused, no async steps.
#[test]
fn capability_flags_match_the_binary() {
    for fmu in Fmu::all() {
        let cs = fmu.md.coSimulation.as_ref().unwrap();
        assert!(cs.canGetAndSetFMUstate && cs.canSerializeFMUstate);
        assert!(!cs.providesDirectionalDerivative && !cs.canInterpolateInputs && cs.maxOutputDerivativeOrder == 0);
        assert!(!cs.canRunAsynchronuously && !cs.canBeInstantiatedOnlyOncePerProcess && !cs.needsExecutionTool);
        assert!(cs.canNotUseMemoryManagementFunctions, "the shell never calls allocateMemory");
    }
}

fn names(fmu: &Fmu, c: Causality) -> Vec<String> {
    fmu.variables().filter(|v| v.causality == c).map(|v| v.name.clone()).collect()
}

/// docs/interface.md: names, units, causalities and enumeration item names
/// are fixed. Every variable the contract names exists with its causality and
/// unit, and the enumerations have exactly the items it lists.
#[test]
fn spec_section_6_contract() {
    let p = Fmu::plant();
    let c = Fmu::controller();
    let unit = |fmu: &Fmu, name: &str| match &fmu.var(name).variableType {
        VariableType::Real { unit, .. } => unit.clone().unwrap_or_default(),
        _ => String::new(),
    };
    let check = |fmu: &Fmu, causality: Causality, list: &[(&str, &str)]| {
        for (name, u) in list {
            let v = fmu.var(name);
            assert_eq!(v.causality, causality, "{}: {name} is {:?}", fmu.model_identifier, v.causality);
            if !u.is_empty() {
                assert_eq!(unit(fmu, name), *u, "{}: unit of {name}", fmu.model_identifier);
            }
        }
    };
    check(p, Causality::Input, &[("valve_command", "V"), ("specimen_force_external", "N")]);
    check(
        p,
        Causality::Output,
        &[
            ("table_displacement", "m"),
            ("table_velocity", "m/s"),
            ("table_acceleration", "m/s2"),
            ("table_acceleration_sensor", "m/s2"),
            ("piston_displacement", "m"),
            ("cylinder_pressure", "Pa"),
            ("specimen_force", "N"),
            ("specimen_displacement", "m"),
        ],
    );
    let table1 = [
        "K_sv",
        "omega_sv",
        "zeta_sv",
        "C_al",
        "A_a",
        "K_a",
        "M_t",
        "M_a",
        "C_af",
        "C_j",
        "K_j",
        "M_b",
        "K_b",
        "C_b",
        "specimen_model",
    ];
    check(p, Causality::Parameter, &table1.map(|n| (n, "")));
    check(
        c,
        Causality::Input,
        &[
            ("acceleration_reference", "m/s2"),
            ("piston_displacement", "m"),
            ("table_acceleration", "m/s2"),
            ("cylinder_pressure", "Pa"),
        ],
    );
    check(
        c,
        Causality::Output,
        &[
            ("valve_command", "V"),
            ("displacement_reference", "m"),
            ("disturbance_estimate", "N"),
            ("dob_command", "V"),
            ("acceleration_reference_used", "m/s2"),
        ],
    );
    let table2 = [
        "K_ad",
        "K_ta",
        "K_pr",
        "F_p",
        "F_tv",
        "F_ta",
        "F_pr",
        "tau_int",
        "K1",
        "K2",
        "C",
        "B",
        "A_I",
        "V_I",
        "Ts",
        "dob_enabled",
        "omega_l",
        "omega_a",
        "omega_b",
        "reference_source",
    ];
    check(c, Causality::Parameter, &table2.map(|n| (n, "")));
    let items = |fmu: &Fmu, var: &str| -> Vec<String> {
        let VariableType::Enumeration { declaredType, .. } = &fmu.var(var).variableType else {
            panic!("{var} is not an enumeration")
        };
        fmu.enumeration_items(declaredType).into_iter().map(|(_, n)| n).collect()
    };
    assert_eq!(items(c, "reference_source"), ["external", "builtin"]);
    assert_eq!(
        items(p, "specimen_model"),
        ["none", "linear", "degrading", "bouc_wen", "external"],
        "docs/interface.md fixes the items of specimen_model"
    );
    // Every variable carries a description.
    for fmu in [p, c] {
        for v in fmu.variables() {
            assert!(
                v.description.as_deref().is_some_and(|d| !d.is_empty()),
                "{}: {} has no description",
                fmu.model_identifier,
                v.name
            );
        }
        assert!(!names(fmu, Causality::Output).is_empty());
    }
}
