//! `modelDescription.xml` (FMI 2.0, co-simulation) written from a variable table,
//! parsed back, and compared with the table.
//!
//! Choices the standard leaves open:
//! - `ModelStructure/Outputs`: an output whose `depends_on` is `Some` gets the
//!   1-based indices of those inputs, sorted, with `dependenciesKind="dependent"`
//!   for each. The table does not say how an input enters an output, and
//!   "dependent" (no particular structure) is always true; `constant`/`fixed`/
//!   `tunable` would promise linearity with a known kind of coefficient.
//!   `Some(&[])` writes `dependencies=""` (depends on no input); `None` leaves both
//!   attributes out (may depend on every input).
//! - `ModelStructure/InitialUnknowns`: the outputs with initial `approx`/`calculated`
//!   and the calculated parameters, in index order, without `dependencies`, which
//!   the standard reads as "depends on all knowns" — true, if not minimal.
//! - Reals are written in Rust's shortest round-trip form, so they parse back to
//!   the same bits (see [`format_real`]).

mod check;
mod schema;
mod validate;

pub use check::check_matches;
pub use schema::*;
pub use validate::{effective_initial, validate};

use crate::table::{Causality, Initial, Kind, ModelInfo, Variability, LOG_CATEGORIES};
use crate::units::{self, UnitDef};
use serde::Serialize;

/// `generationTool`: this crate and its version.
pub const GENERATION_TOOL: &str = concat!("shaketable model-description ", env!("CARGO_PKG_VERSION"));

/// `generationDateAndTime`: the date of the commit built (see build.rs), so
/// two builds of one commit give the same XML; `None` outside a git clone
/// without SOURCE_DATE_EPOCH.
pub fn generation_date_and_time() -> Option<&'static str> {
    Some(env!("GENERATION_DATE_AND_TIME")).filter(|s| !s.is_empty())
}

/// The complete `modelDescription.xml` of `info`, with GUID `guid`.
///
/// Refuses a table that breaks an FMI 2.0 rule ([`validate`]); the message names
/// each offending variable. The output depends on nothing but the arguments.
pub fn to_xml(info: &ModelInfo, guid: &str) -> Result<String, String> {
    validate(info)?;
    let doc = describe(info, guid);
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut out);
    ser.indent(' ', 2);
    doc.serialize(ser).map_err(|e| format!("{}: writing modelDescription.xml: {e}", info.model_identifier))?;
    out.push('\n');
    Ok(out)
}

/// Reads a `modelDescription.xml` (any FMI 2.0 one; unmodelled parts are ignored).
pub fn parse(xml: &str) -> Result<ParsedDescription, String> {
    quick_xml::de::from_str(xml).map_err(|e| format!("modelDescription.xml does not parse: {e}"))
}

/// A real in its shortest form that parses back to the same `f64`.
///
/// Plain decimals from 1e-5 to 1e16 ("0.0002", "4060000"), exponent form outside
/// ("1e-7"), where the decimal would be long; non-finite values as the `xs:double`
/// spellings "INF", "-INF", "NaN" (the table's own values are refused if not finite).
pub fn format_real(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        (if x > 0.0 { "INF" } else { "-INF" }).into()
    } else {
        format!("{x}")
    }
}

/// The capability flags every FMU of the project declares.
pub fn co_simulation(model_identifier: &str) -> CoSimulation {
    CoSimulation {
        model_identifier: model_identifier.to_string(),
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    }
}

/// The attribute values FMI 2.0 uses for the table's enums.
pub fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// See [`causality_name`].
pub fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// See [`causality_name`].
pub fn initial_name(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

/// The units `info` uses, once each, in order of first use.
pub fn used_units(info: &ModelInfo) -> Vec<&'static UnitDef> {
    let mut used: Vec<&'static UnitDef> = Vec::new();
    for v in info.variables {
        if let Kind::Real { unit: Some(u), .. } = v.kind {
            if let Some(def) = units::unit(u).filter(|d| !used.iter().any(|e| e.name == d.name)) {
                used.push(def);
            }
        }
    }
    used
}

/// The `<Unit>` element of a unit: its base unit and its display unit.
pub fn unit_xml(u: &UnitDef) -> UnitXml {
    let display_units = units::display_unit(u.name)
        .map(|d| DisplayUnitXml { name: d.name.into(), factor: Some(d.factor), offset: None })
        .into_iter()
        .collect();
    UnitXml { name: u.name.into(), base_unit: Some(base_unit(u)), display_units }
}

/// The `BaseUnit` element of a unit: non-zero exponents, factor only if not 1.
pub fn base_unit(u: &UnitDef) -> BaseUnit {
    let nz = |e: i32| (e != 0).then_some(e);
    BaseUnit {
        kg: nz(u.kg),
        m: nz(u.m),
        s: nz(u.s),
        a: nz(u.a),
        k: nz(u.k),
        mol: nz(u.mol),
        cd: nz(u.cd),
        rad: nz(u.rad),
        factor: (u.factor != 1.0).then_some(u.factor),
        offset: None,
    }
}

/// 1-based ModelVariables index of each variable that goes into ModelStructure:
/// the outputs with their dependencies, and the initial unknowns.
/// Assumes a table that passed [`validate`].
pub fn model_structure(info: &ModelInfo) -> ModelStructure {
    let index = |name: &str| info.variables.iter().position(|v| v.name == name).map(|i| i as u32 + 1);
    let mut outputs = Vec::new();
    let mut initial = Vec::new();
    for (i, v) in info.variables.iter().enumerate() {
        let idx = i as u32 + 1;
        if v.causality == Causality::Output {
            let deps = v.depends_on.map(|d| {
                let mut d: Vec<u32> = d.iter().filter_map(|n| index(n)).collect();
                d.sort_unstable();
                d
            });
            outputs.push(Unknown {
                index: idx,
                dependencies: deps.as_ref().map(|d| join(d.iter())),
                dependencies_kind: deps.filter(|d| !d.is_empty()).map(|d| join(d.iter().map(|_| "dependent"))),
            });
        }
        let calc = matches!(effective_initial(v), Ok(Some(Initial::Approx | Initial::Calculated)));
        if (v.causality == Causality::Output && calc) || v.causality == Causality::CalculatedParameter {
            initial.push(Unknown { index: idx, dependencies: None, dependencies_kind: None });
        }
    }
    let list = |u: Vec<Unknown>| (!u.is_empty()).then_some(Unknowns { unknowns: u });
    ModelStructure { outputs: list(outputs), derivatives: None, initial_unknowns: list(initial) }
}

fn join<T: ToString>(it: impl Iterator<Item = T>) -> String {
    it.map(|x| x.to_string()).collect::<Vec<_>>().join(" ")
}

fn text(s: &str) -> Option<String> {
    (!s.is_empty()).then(|| s.to_string())
}

/// The document for a table that passed [`validate`].
fn describe(info: &ModelInfo, guid: &str) -> ParsedDescription {
    let units = used_units(info);
    let e = info.default_experiment;
    ParsedDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid: guid.into(),
        description: text(info.description),
        author: text(info.author),
        version: text(info.version),
        generation_tool: Some(GENERATION_TOOL.into()),
        generation_date_and_time: generation_date_and_time().map(Into::into),
        variable_naming_convention: Some("flat".into()),
        number_of_event_indicators: Some(0),
        co_simulation: Some(co_simulation(info.model_identifier)),
        unit_definitions: (!units.is_empty())
            .then(|| UnitDefinitions { units: units.iter().map(|u| unit_xml(u)).collect() }),
        type_definitions: (!info.enumerations.is_empty()).then(|| TypeDefinitions {
            simple_types: info
                .enumerations
                .iter()
                .map(|t| SimpleType {
                    name: t.name.into(),
                    description: text(t.description),
                    enumeration: Some(EnumerationDef {
                        items: t
                            .items
                            .iter()
                            .map(|i| ItemXml { name: i.name.into(), value: i.value, description: text(i.description) })
                            .collect(),
                    }),
                })
                .collect(),
        }),
        log_categories: Some(LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|(n, d)| CategoryXml { name: (*n).into(), description: text(d) })
                .collect(),
        }),
        default_experiment: Some(DefaultExperimentXml {
            start_time: Some(e.start_time),
            stop_time: Some(e.stop_time),
            tolerance: None,
            step_size: Some(e.step_size),
        }),
        model_variables: ModelVariables { variables: info.variables.iter().map(scalar_variable).collect() },
        model_structure: model_structure(info),
    }
}

fn scalar_variable(v: &crate::table::Variable) -> ScalarVariable {
    let mut sv = ScalarVariable {
        name: v.name.into(),
        value_reference: v.vr,
        description: text(v.description),
        causality: Some(causality_name(v.causality).into()),
        variability: Some(variability_name(v.variability).into()),
        initial: v.initial.map(|i| initial_name(i).into()),
        real: None,
        integer: None,
        boolean: None,
        string: None,
        enumeration: None,
    };
    match v.kind {
        Kind::Real { unit, start, min, max } => {
            let display_unit = unit.and_then(units::display_unit).map(|d| d.name.into());
            sv.real = Some(RealXml { declared_type: None, unit: unit.map(Into::into), display_unit, start, min, max })
        }
        Kind::Integer { start, min, max } => sv.integer = Some(IntegerXml { start, min, max }),
        Kind::Boolean { start } => sv.boolean = Some(BooleanXml { start }),
        Kind::String { start } => sv.string = Some(StringXml { start: start.map(Into::into) }),
        Kind::Enumeration { type_name, start } => {
            sv.enumeration = Some(EnumerationXml { declared_type: type_name.into(), start, min: None, max: None })
        }
    }
    sv
}
