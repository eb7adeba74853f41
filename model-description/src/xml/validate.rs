//! The FMI 2.0 rules a variable table must satisfy before it is written out.
//!
//! Every violation is reported, each naming the variable, so one run shows all
//! that is wrong with a table.

use crate::table::{Causality, Initial, Kind, ModelInfo, Variability, Variable};
use crate::units;
use std::collections::HashMap;

/// The `initial` a variable has once the standard's default is applied
/// (FMI 2.0 §2.2.7, table of causality × variability), or an error if the
/// combination is not allowed. `None` only for the independent variable.
pub fn effective_initial(v: &Variable) -> Result<Option<Initial>, String> {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    // (default, allowed) for each legal combination.
    let (default, allowed): (Option<I>, &[I]) = match (v.causality, v.variability) {
        (C::Parameter, V::Fixed | V::Tunable) => (Some(I::Exact), &[I::Exact]),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => (Some(I::Calculated), &[I::Calculated, I::Approx]),
        (C::Input, V::Discrete | V::Continuous) => (Some(I::Exact), &[I::Exact]),
        (C::Output, V::Constant) => (Some(I::Exact), &[I::Exact]),
        (C::Output, V::Discrete | V::Continuous) => (Some(I::Calculated), &[I::Calculated, I::Exact, I::Approx]),
        (C::Local, V::Constant) => (Some(I::Exact), &[I::Exact]),
        (C::Local, V::Fixed | V::Tunable) => (Some(I::Calculated), &[I::Calculated, I::Approx]),
        (C::Local, V::Discrete | V::Continuous) => (Some(I::Calculated), &[I::Calculated, I::Exact, I::Approx]),
        (C::Independent, V::Continuous) => (None, &[]),
        (c, var) => return Err(format!("{}: causality {c:?} with variability {var:?} is not allowed", v.name)),
    };
    match v.initial {
        None => Ok(default),
        Some(i) if allowed.contains(&i) => Ok(Some(i)),
        Some(i) => Err(format!(
            "{}: initial {i:?} is not allowed for causality {:?}, variability {:?} (allowed: {allowed:?})",
            v.name, v.causality, v.variability
        )),
    }
}

/// Checks `info` against the FMI 2.0 rules; `Err` lists every violation, one a line.
pub fn validate(info: &ModelInfo) -> Result<(), String> {
    let mut errors = Vec::new();
    check_model(info, &mut errors);
    let mut by_name: HashMap<&str, &Variable> = HashMap::new();
    let mut by_vr: HashMap<u32, &str> = HashMap::new();
    for v in info.variables {
        if let Some(first) = by_name.insert(v.name, v) {
            errors.push(format!("{}: name used twice (value references {} and {})", v.name, first.vr, v.vr));
        }
        if let Some(first) = by_vr.insert(v.vr, v.name) {
            errors.push(format!("{}: value reference {} is already used by {first}", v.name, v.vr));
        }
        if info.enumeration(v.name).is_some() {
            errors.push(format!("{}: a variable may not have the name of a type (TypeDefinitions)", v.name));
        }
        check_variable(info, v, &mut errors);
    }
    for v in info.variables {
        check_dependencies(v, &by_name, &mut errors);
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("\n"))
    }
}

fn check_model(info: &ModelInfo, errors: &mut Vec<String>) {
    let id = info.model_identifier;
    let valid_id = id.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid_id {
        // It names the shared library and prefixes C functions.
        errors.push(format!("modelIdentifier {id:?} is not a C identifier"));
    }
    if info.model_name.is_empty() {
        errors.push("modelName is empty".into());
    }
    for (what, s) in [
        ("modelName", info.model_name),
        ("description", info.description),
        ("author", info.author),
        ("version", info.version),
    ] {
        check_text(what, s, errors);
    }
    let e = info.default_experiment;
    if !(e.start_time.is_finite() && e.stop_time.is_finite() && e.step_size.is_finite()) {
        errors.push(format!("DefaultExperiment: values must be finite, got {e:?}"));
    } else if e.stop_time <= e.start_time || e.step_size <= 0.0 {
        errors.push(format!(
            "DefaultExperiment: need startTime < stopTime and stepSize > 0, got {} .. {} step {}",
            e.start_time, e.stop_time, e.step_size
        ));
    }
    for (i, t) in info.enumerations.iter().enumerate() {
        if info.enumerations[..i].iter().any(|u| u.name == t.name) {
            errors.push(format!("enumeration type {}: declared twice", t.name));
        }
        if t.items.is_empty() {
            errors.push(format!("enumeration type {}: has no items", t.name));
        }
        check_text(t.name, t.description, errors);
        for (j, item) in t.items.iter().enumerate() {
            let earlier = &t.items[..j];
            if earlier.iter().any(|o| o.name == item.name) {
                errors.push(format!("enumeration type {}: item name {} used twice", t.name, item.name));
            }
            if earlier.iter().any(|o| o.value == item.value) {
                errors.push(format!("enumeration type {}: item value {} used twice", t.name, item.value));
            }
            check_text(t.name, item.description, errors);
        }
    }
}

fn check_variable(info: &ModelInfo, v: &Variable, errors: &mut Vec<String>) {
    let n = v.name;
    if n.is_empty() {
        errors.push(format!("variable with value reference {}: empty name", v.vr));
    }
    check_text(n, v.name, errors);
    check_text(n, v.description, errors);
    let initial = match effective_initial(v) {
        Ok(i) => i,
        Err(e) => {
            errors.push(e);
            return;
        }
    };
    let has_start = match v.kind {
        Kind::Real { start, .. } => start.is_some(),
        Kind::Integer { start, .. } | Kind::Enumeration { start, .. } => start.is_some(),
        Kind::Boolean { start } => start.is_some(),
        Kind::String { start } => start.is_some(),
    };
    let needs_start = v.causality == Causality::Input || matches!(initial, Some(Initial::Exact | Initial::Approx));
    let forbids_start = v.causality == Causality::Independent || initial == Some(Initial::Calculated);
    if needs_start && !has_start {
        errors.push(format!("{n}: needs a start value (causality {:?}, initial {initial:?})", v.causality));
    }
    if forbids_start && has_start {
        errors.push(format!("{n}: must not have a start value (causality {:?}, initial {initial:?})", v.causality));
    }
    if v.variability == Variability::Continuous && !matches!(v.kind, Kind::Real { .. }) {
        errors.push(format!("{n}: only Real variables can be continuous"));
    }
    if v.causality == Causality::Independent && !matches!(v.kind, Kind::Real { .. }) {
        errors.push(format!("{n}: the independent variable must be Real"));
    }
    match v.kind {
        Kind::Real { unit, start, min, max } => {
            if let Some(u) = unit {
                if units::unit(u).is_none() {
                    errors.push(format!("{n}: unit {u:?} is not defined in model_description::units::UNITS"));
                }
            }
            for (what, x) in [("start", start), ("min", min), ("max", max)] {
                if x.is_some_and(|x| !x.is_finite()) {
                    errors.push(format!("{n}: {what} = {} must be finite", x.unwrap_or_default()));
                }
            }
            check_range(n, start, min, max, errors);
        }
        Kind::Integer { start, min, max } => check_range(n, start, min, max, errors),
        Kind::Boolean { .. } => {}
        Kind::String { start } => check_text(n, start.unwrap_or(""), errors),
        Kind::Enumeration { type_name, start } => match info.enumeration(type_name) {
            None => errors.push(format!("{n}: enumeration type {type_name:?} is not declared")),
            Some(t) => {
                if let Some(s) = start.filter(|s| t.item(*s).is_none()) {
                    let values: Vec<i32> = t.items.iter().map(|i| i.value).collect();
                    errors.push(format!("{n}: start {s} is not an item of {type_name} (values {values:?})"));
                }
            }
        },
    }
}

/// `min <= start <= max` wherever both sides are given.
fn check_range<T: PartialOrd + std::fmt::Display + Copy>(
    n: &str,
    start: Option<T>,
    min: Option<T>,
    max: Option<T>,
    errors: &mut Vec<String>,
) {
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            errors.push(format!("{n}: min = {lo} > max = {hi}"));
        }
    }
    if let Some(s) = start {
        if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
            let show = |x: Option<T>| x.map_or("-".to_string(), |x| x.to_string());
            errors.push(format!("{n}: start = {s} outside [min, max] = [{}, {}]", show(min), show(max)));
        }
    }
}

/// Outputs may name inputs of the same FMU they depend on directly, each once.
fn check_dependencies(v: &Variable, by_name: &HashMap<&str, &Variable>, errors: &mut Vec<String>) {
    let Some(deps) = v.depends_on else { return };
    if v.causality != Causality::Output {
        errors.push(format!("{}: depends_on is only for outputs, not causality {:?}", v.name, v.causality));
    }
    for (i, d) in deps.iter().enumerate() {
        match by_name.get(d) {
            None => errors.push(format!("{}: depends on {d:?}, which is not a variable", v.name)),
            Some(u) if u.causality != Causality::Input => {
                errors.push(format!("{}: depends on {d}, which is a {:?}, not an input", v.name, u.causality))
            }
            Some(_) => {}
        }
        if deps[..i].contains(d) {
            errors.push(format!("{}: depends on {d} twice", v.name));
        }
    }
}

/// XML 1.0 cannot carry most control characters, not even escaped.
fn check_text(owner: &str, s: &str, errors: &mut Vec<String>) {
    if let Some(c) = s.chars().find(|c| c.is_control() && !matches!(c, '\t' | '\n' | '\r')) {
        errors.push(format!("{owner}: text {s:?} holds control character {c:?}, which XML cannot carry"));
    }
}
