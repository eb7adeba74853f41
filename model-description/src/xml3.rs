//! The FMI 3.0 `modelDescription.xml` (co-simulation), written from the same
//! variable table as the FMI 2.0 one ([`crate::xml`]).
//!
//! What differs from FMI 2.0, and why:
//! - the GUID is the `instantiationToken`;
//! - variables are typed elements (`<Float64>`, `<Int32>`, `<Boolean>`,
//!   `<String>`, `<Enumeration>`), a String's start is a `<Start>` child;
//! - FMI 3.0 wants exactly one independent variable: the table's models have
//!   none, so `time` is added under [`time_vr`], the first value reference the
//!   table leaves free (the FMI 3.0 shell answers it with the current time);
//! - `<ModelStructure>` names value references, not indices: `<Output>` with its
//!   dependencies (as in FMI 2.0, `dependent`), `<InitialUnknown>` for the
//!   calculated outputs and calculated parameters;
//! - enumeration types are `<EnumerationType>`; their variables are read and
//!   written through fmi3GetInt64/fmi3SetInt64.

use crate::table::{Causality, Kind, ModelInfo, Variable, LOG_CATEGORIES};
use crate::units;
use crate::xml::{
    base_unit, causality_name, effective_initial, format_real, generation_date_and_time, initial_name, used_units,
    validate, variability_name, GENERATION_TOOL,
};
use crate::Initial;
use std::fmt::Write;

/// The value reference of the independent variable `time` in the FMI 3.0
/// description: one past the table's largest.
pub fn time_vr(info: &ModelInfo) -> u32 {
    info.variables.iter().map(|v| v.vr + 1).max().unwrap_or(0)
}

/// XML attribute text: `&`, `<`, `>` and `"` escaped.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// ` name="value"` for each pair whose value is `Some`.
fn attrs(pairs: &[(&str, Option<String>)]) -> String {
    let mut out = String::new();
    for (k, v) in pairs {
        if let Some(v) = v {
            let _ = write!(out, " {k}=\"{}\"", esc(v));
        }
    }
    out
}

fn text(s: &str) -> Option<String> {
    (!s.is_empty()).then(|| s.to_string())
}

/// The complete FMI 3.0 `modelDescription.xml` of `info`, with `token` as its
/// instantiationToken. Refuses a table that breaks a rule ([`validate`]).
pub fn to_xml3(info: &ModelInfo, token: &str) -> Result<String, String> {
    validate(info)?;
    let t = |b: bool| Some(b.to_string());
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription{}>",
        attrs(&[
            ("fmiVersion", Some("3.0".into())),
            ("modelName", Some(info.model_name.into())),
            ("instantiationToken", Some(token.into())),
            ("description", text(info.description)),
            ("author", text(info.author)),
            ("version", text(info.version)),
            ("generationTool", Some(GENERATION_TOOL.into())),
            ("generationDateAndTime", generation_date_and_time().map(Into::into)),
            ("variableNamingConvention", Some("flat".into())),
        ])
    );
    let _ = writeln!(
        x,
        "  <CoSimulation{}/>",
        attrs(&[
            ("modelIdentifier", Some(info.model_identifier.into())),
            ("needsExecutionTool", t(false)),
            ("canBeInstantiatedOnlyOncePerProcess", t(false)),
            ("canGetAndSetFMUState", t(true)),
            ("canSerializeFMUState", t(true)),
            ("providesDirectionalDerivatives", t(false)),
            ("providesAdjointDerivatives", t(false)),
            ("canHandleVariableCommunicationStepSize", t(true)),
            ("maxOutputDerivativeOrder", Some("0".into())),
            ("providesIntermediateUpdate", t(false)),
            ("canReturnEarlyAfterIntermediateUpdate", t(false)),
            ("hasEventMode", t(false)),
            ("providesEvaluateDiscreteStates", t(false)),
        ])
    );
    let units = used_units(info);
    if !units.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for u in units {
            let b = base_unit(u);
            let e = |v: Option<i32>| v.map(|v| v.to_string());
            let base = attrs(&[
                ("kg", e(b.kg)),
                ("m", e(b.m)),
                ("s", e(b.s)),
                ("A", e(b.a)),
                ("K", e(b.k)),
                ("mol", e(b.mol)),
                ("cd", e(b.cd)),
                ("rad", e(b.rad)),
                ("factor", b.factor.map(format_real)),
            ]);
            // FMI 3.0 §2.4.3: value shown = factor × value in the unit, as in FMI 2.0.
            let display = units::display_unit(u.name).map_or(String::new(), |d| {
                let a = attrs(&[("name", Some(d.name.into())), ("factor", Some(format_real(d.factor)))]);
                format!("      <DisplayUnit{a}/>\n")
            });
            let _ = writeln!(
                x,
                "    <Unit{}>\n      <BaseUnit{base}/>\n{display}    </Unit>",
                attrs(&[("name", Some(u.name.into()))])
            );
        }
        x.push_str("  </UnitDefinitions>\n");
    }
    if !info.enumerations.is_empty() {
        x.push_str("  <TypeDefinitions>\n");
        for e in info.enumerations {
            let _ = writeln!(
                x,
                "    <EnumerationType{}>",
                attrs(&[("name", Some(e.name.into())), ("description", text(e.description))])
            );
            for i in e.items {
                let _ = writeln!(
                    x,
                    "      <Item{}/>",
                    attrs(&[
                        ("name", Some(i.name.into())),
                        ("value", Some(i.value.to_string())),
                        ("description", text(i.description))
                    ])
                );
            }
            x.push_str("    </EnumerationType>\n");
        }
        x.push_str("  </TypeDefinitions>\n");
    }
    x.push_str("  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        let d = d.replace("fmi2", "fmi3");
        let _ = writeln!(x, "    <Category{}/>", attrs(&[("name", Some((*n).into())), ("description", text(&d))]));
    }
    x.push_str("  </LogCategories>\n");
    let e = info.default_experiment;
    let _ = writeln!(
        x,
        "  <DefaultExperiment{}/>",
        attrs(&[
            ("startTime", Some(format_real(e.start_time))),
            ("stopTime", Some(format_real(e.stop_time))),
            ("stepSize", Some(format_real(e.step_size))),
        ])
    );
    x.push_str("  <ModelVariables>\n");
    let _ = writeln!(
        x,
        "    <Float64{}/>",
        attrs(&[
            ("name", Some("time".into())),
            ("valueReference", Some(time_vr(info).to_string())),
            ("description", Some("Simulation time".into())),
            ("causality", Some("independent".into())),
            ("variability", Some("continuous".into())),
            ("unit", units_has_s(info).then(|| "s".into())),
        ])
    );
    for v in info.variables {
        variable(&mut x, v);
    }
    x.push_str("  </ModelVariables>\n");
    x.push_str("  <ModelStructure>\n");
    for v in info.variables.iter().filter(|v| v.causality == Causality::Output) {
        let deps = v.depends_on.map(|d| {
            let mut d: Vec<u32> = d.iter().filter_map(|n| info.variable(n)).map(|v| v.vr).collect();
            d.sort_unstable();
            d
        });
        let kinds = deps.as_ref().filter(|d| !d.is_empty()).map(|d| vec!["dependent"; d.len()].join(" "));
        let _ = writeln!(
            x,
            "    <Output{}/>",
            attrs(&[
                ("valueReference", Some(v.vr.to_string())),
                ("dependencies", deps.map(|d| d.iter().map(|r| r.to_string()).collect::<Vec<_>>().join(" "))),
                ("dependenciesKind", kinds),
            ])
        );
    }
    for v in info.variables {
        let calc = matches!(effective_initial(v), Ok(Some(Initial::Approx | Initial::Calculated)));
        if (v.causality == Causality::Output && calc) || v.causality == Causality::CalculatedParameter {
            let _ = writeln!(x, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
        }
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(x)
}

/// `time` carries unit `s` only where the table defines it.
fn units_has_s(info: &ModelInfo) -> bool {
    used_units(info).iter().any(|u| u.name == "s")
}

fn variable(x: &mut String, v: &Variable) {
    let mut a: Vec<(&str, Option<String>)> = vec![
        ("name", Some(v.name.into())),
        ("valueReference", Some(v.vr.to_string())),
        ("description", text(v.description)),
        ("causality", Some(causality_name(v.causality).into())),
        ("variability", Some(variability_name(v.variability).into())),
        ("initial", v.initial.map(|i| initial_name(i).into())),
    ];
    let (element, child) = match v.kind {
        Kind::Real { unit, start, min, max } => {
            a.push(("unit", unit.map(Into::into)));
            a.push(("displayUnit", unit.and_then(units::display_unit).map(|d| d.name.into())));
            a.push(("min", min.map(format_real)));
            a.push(("max", max.map(format_real)));
            a.push(("start", start.map(format_real)));
            ("Float64", None)
        }
        Kind::Integer { start, min, max } => {
            a.push(("min", min.map(|m| m.to_string())));
            a.push(("max", max.map(|m| m.to_string())));
            a.push(("start", start.map(|s| s.to_string())));
            ("Int32", None)
        }
        Kind::Boolean { start } => {
            a.push(("start", start.map(|s| s.to_string())));
            ("Boolean", None)
        }
        Kind::String { start } => {
            ("String", start.map(|s| format!("      <Start{}/>\n", attrs(&[("value", Some(s.into()))]))))
        }
        Kind::Enumeration { type_name, start } => {
            a.insert(2, ("declaredType", Some(type_name.into())));
            a.push(("start", start.map(|s| s.to_string())));
            ("Enumeration", None)
        }
    };
    match child {
        None => {
            let _ = writeln!(x, "    <{element}{}/>", attrs(&a));
        }
        Some(c) => {
            let _ = write!(x, "    <{element}{}>\n{c}    </{element}>\n", attrs(&a));
        }
    }
}
