//! A sample table with a variable of every kind, shared by the tests.
#![allow(dead_code)] // each test file uses a different part

use model_description::*;

/// The sample's enumeration.
pub const SPECIMEN_MODEL: EnumType = EnumType {
    name: "SpecimenModel",
    description: "Which specimen sits on the table",
    items: &[
        EnumItem { name: "none", value: 1, description: "bare table" },
        EnumItem { name: "linear", value: 2, description: "mass-spring-damper, eq. (2)" },
        EnumItem { name: "external", value: 3, description: "force from input specimen_force_external" },
    ],
};

const fn real(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    start: Option<f64>,
    c: Causality,
    v: Variability,
) -> Variable {
    Variable {
        vr,
        name,
        kind: Kind::Real { unit: Some(unit), start, min: None, max: None },
        causality: c,
        variability: v,
        initial: None,
        description: "sample variable",
        depends_on: None,
    }
}

use Causality as C;
use Variability as V;

pub static VARIABLES: &[Variable] = &[
    Variable {
        vr: 0,
        name: "time",
        kind: Kind::Real { unit: Some("s"), start: None, min: None, max: None },
        causality: C::Independent,
        variability: V::Continuous,
        initial: None,
        description: "simulation time",
        depends_on: None,
    },
    real(1, "valve_command", "V", Some(0.0), C::Input, V::Continuous),
    real(2, "specimen_force_external", "N", Some(-0.0), C::Input, V::Continuous),
    real(10, "table_displacement", "m", None, C::Output, V::Continuous),
    Variable { depends_on: Some(&[]), ..real(11, "table_acceleration", "m/s2", None, C::Output, V::Continuous) },
    Variable {
        depends_on: Some(&["specimen_force_external", "valve_command"]),
        description: "feedthrough V_e = E + ..., eq. (19) & <test> \"quoted\"",
        ..real(12, "valve_feedthrough", "V", None, C::Output, V::Continuous)
    },
    Variable {
        initial: Some(Initial::Exact),
        ..real(13, "cylinder_pressure", "Pa", Some(1.5e5), C::Output, V::Continuous)
    },
    real(20, "K_sv", "m3/(s.V)", Some(1.23e-4), C::Parameter, V::Fixed),
    Variable {
        kind: Kind::Real { unit: Some("kg"), start: Some(590.0), min: Some(0.0), max: Some(1e4) },
        ..real(21, "M_t", "kg", None, C::Parameter, V::Fixed)
    },
    real(22, "Ts", "s", Some(2e-4), C::Parameter, V::Fixed),
    real(23, "odd_real", "1", Some(0.30000000000000004), C::Parameter, V::Tunable),
    real(24, "tiny_real", "1", Some(1e-300), C::Parameter, V::Tunable),
    real(25, "K_b", "N/m", Some(4.06e6), C::Parameter, V::Tunable),
    real(26, "natural_frequency", "Hz", None, C::CalculatedParameter, V::Fixed),
    Variable {
        vr: 30,
        name: "specimen_model",
        kind: Kind::Enumeration { type_name: "SpecimenModel", start: Some(2) },
        causality: C::Parameter,
        variability: V::Fixed,
        initial: None,
        description: "specimen model, section 2",
        depends_on: None,
    },
    Variable {
        vr: 31,
        name: "noise_seed",
        kind: Kind::Integer { start: Some(42), min: Some(0), max: None },
        causality: C::Parameter,
        variability: V::Fixed,
        initial: Some(Initial::Exact),
        description: "seed of the accelerometer noise",
        depends_on: None,
    },
    Variable {
        vr: 32,
        name: "dob_enabled",
        kind: Kind::Boolean { start: Some(true) },
        causality: C::Parameter,
        variability: V::Tunable,
        initial: None,
        description: "DOB on/off",
        depends_on: None,
    },
    Variable {
        vr: 33,
        name: "preset",
        kind: Kind::String { start: Some("tuned") },
        causality: C::Parameter,
        variability: V::Fixed,
        initial: None,
        description: "",
        depends_on: None,
    },
    Variable {
        vr: 34,
        name: "step_count",
        kind: Kind::Integer { start: None, min: None, max: None },
        causality: C::Output,
        variability: V::Discrete,
        initial: None,
        description: "communication steps taken",
        depends_on: Some(&[]),
    },
];

pub static SAMPLE: ModelInfo = ModelInfo {
    model_name: "Sample table",
    model_identifier: "Sample",
    description: "A table to test the writer with",
    author: "tests",
    version: "0.1",
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 40.0, step_size: 2e-4 },
    enumerations: &[SPECIMEN_MODEL],
    variables: VARIABLES,
};

/// The sample with its variables replaced (leaked: tests only).
pub fn with_variables(vars: Vec<Variable>) -> ModelInfo {
    ModelInfo { variables: Box::leak(vars.into_boxed_slice()), ..SAMPLE }
}

/// The sample with variable `name` changed by `f`.
pub fn with_changed(name: &str, f: impl Fn(&mut Variable)) -> ModelInfo {
    let mut vars = VARIABLES.to_vec();
    let v = vars.iter_mut().find(|v| v.name == name).expect("sample variable");
    f(v);
    with_variables(vars)
}
