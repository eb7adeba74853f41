//! Compares a parsed `modelDescription.xml` with the table it should describe.
//!
//! Written against the table itself, not against the document [`super::to_xml`]
//! builds, so that a mistake in the writer shows up here rather than being
//! repeated.

use super::schema::*;
use super::{causality_name, co_simulation, initial_name, unit_xml, used_units, variability_name};
use super::{effective_initial, generation_date_and_time, GENERATION_TOOL};
use crate::table::{Causality, Initial, Kind, ModelInfo, Variable, LOG_CATEGORIES};

/// Every difference between `parsed` and the description of `info` with `guid`:
/// root attributes, capabilities, units, types, log categories, default
/// experiment, each variable (reals compared bit for bit) and the model structure.
pub fn check_matches(info: &ModelInfo, guid: &str, parsed: &ParsedDescription) -> Result<(), Vec<String>> {
    let mut d = Diffs(Vec::new());
    let p = parsed;
    d.eq("fmiVersion", &p.fmi_version.as_str(), &"2.0");
    d.eq("modelName", &p.model_name.as_str(), &info.model_name);
    d.eq("guid", &p.guid.as_str(), &guid);
    d.eq("description", &text(&p.description), &info.description);
    d.eq("author", &text(&p.author), &info.author);
    d.eq("version", &text(&p.version), &info.version);
    d.eq("generationTool", &text(&p.generation_tool), &GENERATION_TOOL);
    d.eq("generationDateAndTime", &p.generation_date_and_time.as_deref(), &generation_date_and_time());
    d.eq("variableNamingConvention", &p.variable_naming_convention.as_deref().unwrap_or("flat"), &"flat");
    d.eq("numberOfEventIndicators", &p.number_of_event_indicators.unwrap_or(0), &0);
    match &p.co_simulation {
        None => d.push("CoSimulation element missing".into()),
        Some(cs) => d.eq("CoSimulation", cs, &co_simulation(info.model_identifier)),
    }

    let units: Vec<UnitXml> = used_units(info).iter().map(|u| unit_xml(u)).collect();
    d.eq("UnitDefinitions", &p.unit_definitions.as_ref().map_or(&[][..], |u| &u.units[..]), &&units[..]);

    let types = p.type_definitions.as_ref().map_or(&[][..], |t| &t.simple_types[..]);
    d.eq("number of TypeDefinitions", &types.len(), &info.enumerations.len());
    for (t, e) in types.iter().zip(info.enumerations) {
        let ctx = format!("SimpleType {}", e.name);
        d.eq(&format!("{ctx}: name"), &t.name.as_str(), &e.name);
        d.eq(&format!("{ctx}: description"), &text(&t.description), &e.description);
        let items = t.enumeration.as_ref().map_or(&[][..], |x| &x.items[..]);
        let want: Vec<(&str, i32, &str)> = e.items.iter().map(|i| (i.name, i.value, i.description)).collect();
        let got: Vec<(&str, i32, &str)> =
            items.iter().map(|i| (i.name.as_str(), i.value, text(&i.description))).collect();
        d.eq(&format!("{ctx}: items (name, value, description)"), &got, &want);
    }

    let cats: Vec<(&str, &str)> = p
        .log_categories
        .as_ref()
        .map_or(vec![], |c| c.categories.iter().map(|c| (c.name.as_str(), text(&c.description))).collect());
    d.eq("LogCategories", &cats, &LOG_CATEGORIES.to_vec());

    let e = info.default_experiment;
    match &p.default_experiment {
        None => d.push("DefaultExperiment missing".into()),
        Some(x) => {
            d.real("DefaultExperiment startTime", x.start_time, Some(e.start_time));
            d.real("DefaultExperiment stopTime", x.stop_time, Some(e.stop_time));
            d.real("DefaultExperiment stepSize", x.step_size, Some(e.step_size));
            d.real("DefaultExperiment tolerance", x.tolerance, None);
        }
    }

    let vars = &p.model_variables.variables;
    d.eq("number of ModelVariables", &vars.len(), &info.variables.len());
    for (sv, v) in vars.iter().zip(info.variables) {
        check_variable(&mut d, sv, v);
    }
    check_structure(&mut d, info, &p.model_structure);
    if d.0.is_empty() {
        Ok(())
    } else {
        Err(d.0)
    }
}

fn check_variable(d: &mut Diffs, sv: &ScalarVariable, v: &Variable) {
    let c = v.name;
    d.eq(&format!("{c}: name"), &sv.name.as_str(), &v.name);
    d.eq(&format!("{c}: valueReference"), &sv.value_reference, &v.vr);
    d.eq(&format!("{c}: description"), &text(&sv.description), &v.description);
    // Absent attributes take the standard's defaults.
    d.eq(&format!("{c}: causality"), &sv.causality.as_deref().unwrap_or("local"), &causality_name(v.causality));
    d.eq(
        &format!("{c}: variability"),
        &sv.variability.as_deref().unwrap_or("continuous"),
        &variability_name(v.variability),
    );
    let want_initial = effective_initial(v).ok().flatten().map(initial_name);
    let default = effective_initial(&Variable { initial: None, ..*v }).ok().flatten().map(initial_name);
    let got_initial = sv.initial.as_deref().or(default);
    d.eq(&format!("{c}: initial"), &got_initial, &want_initial);
    let elements =
        [sv.real.is_some(), sv.integer.is_some(), sv.boolean.is_some(), sv.string.is_some(), sv.enumeration.is_some()];
    if elements.iter().filter(|x| **x).count() != 1 {
        d.push(format!(
            "{c}: needs exactly one type element, has {elements:?} (Real, Integer, Boolean, String, Enumeration)"
        ));
    }
    match (v.kind, sv) {
        (Kind::Real { unit, start, min, max }, ScalarVariable { real: Some(r), .. }) => {
            d.eq(&format!("{c}: declaredType"), &r.declared_type.as_deref(), &None);
            d.eq(&format!("{c}: unit"), &r.unit.as_deref(), &unit);
            let display = unit.and_then(crate::units::display_unit).map(|u| u.name);
            d.eq(&format!("{c}: displayUnit"), &r.display_unit.as_deref(), &display);
            d.real(&format!("{c}: start"), r.start, start);
            d.real(&format!("{c}: min"), r.min, min);
            d.real(&format!("{c}: max"), r.max, max);
        }
        (Kind::Integer { start, min, max }, ScalarVariable { integer: Some(i), .. }) => {
            d.eq(&format!("{c}: (start, min, max)"), &(i.start, i.min, i.max), &(start, min, max));
        }
        (Kind::Boolean { start }, ScalarVariable { boolean: Some(b), .. }) => {
            d.eq(&format!("{c}: start"), &b.start, &start)
        }
        (Kind::String { start }, ScalarVariable { string: Some(s), .. }) => {
            d.eq(&format!("{c}: start"), &s.start.as_deref(), &start)
        }
        (Kind::Enumeration { type_name, start }, ScalarVariable { enumeration: Some(e), .. }) => {
            d.eq(&format!("{c}: declaredType"), &e.declared_type.as_str(), &type_name);
            d.eq(&format!("{c}: (start, min, max)"), &(e.start, e.min, e.max), &(start, None, None));
        }
        (k, _) => d.push(format!("{c}: type element does not match the table's {:?}", k.base_type())),
    }
}

fn check_structure(d: &mut Diffs, info: &ModelInfo, ms: &ModelStructure) {
    let index_of = |n: &str| info.variables.iter().position(|v| v.name == n).map(|i| i as u32 + 1);
    let mut outputs: Vec<(u32, Option<Vec<u32>>)> = Vec::new();
    let mut initial: Vec<u32> = Vec::new();
    for (i, v) in info.variables.iter().enumerate() {
        let idx = i as u32 + 1;
        if v.causality == Causality::Output {
            let deps = v.depends_on.map(|ds| {
                let mut ds: Vec<u32> = ds.iter().filter_map(|n| index_of(n)).collect();
                ds.sort_unstable();
                ds
            });
            outputs.push((idx, deps));
        }
        let calc = matches!(effective_initial(v), Ok(Some(Initial::Approx | Initial::Calculated)));
        if (v.causality == Causality::Output && calc) || v.causality == Causality::CalculatedParameter {
            initial.push(idx);
        }
    }
    let list = |u: &Option<Unknowns>| u.as_ref().map_or(vec![], |u| u.unknowns.clone());
    let mut got_outputs: Vec<(u32, Option<Vec<u32>>)> = Vec::new();
    for u in list(&ms.outputs) {
        match u.dependency_indices() {
            Ok(deps) => got_outputs.push((u.index, deps)),
            Err(e) => d.push(e),
        }
    }
    d.eq("ModelStructure/Outputs (index, dependencies)", &got_outputs, &outputs);
    for u in list(&ms.outputs) {
        let n = u.dependency_indices().ok().flatten().map_or(0, |x| x.len());
        let kinds: Vec<String> =
            u.dependencies_kind.iter().flat_map(|k| k.split_whitespace()).map(String::from).collect();
        if u.dependencies_kind.is_some() && kinds.len() != n {
            d.push(format!("Outputs Unknown {}: {} dependencies but {} dependenciesKind", u.index, n, kinds.len()));
        }
        if let Some(k) = kinds.iter().find(|k| k.as_str() != "dependent") {
            d.push(format!(
                "Outputs Unknown {}: dependenciesKind {k:?}, the table only supports \"dependent\"",
                u.index
            ));
        }
    }
    d.eq("ModelStructure/Derivatives", &list(&ms.derivatives).len(), &0);
    let got_initial: Vec<(u32, Option<String>)> =
        list(&ms.initial_unknowns).into_iter().map(|u| (u.index, u.dependencies)).collect();
    let want_initial: Vec<(u32, Option<String>)> = initial.into_iter().map(|i| (i, None)).collect();
    d.eq("ModelStructure/InitialUnknowns (index, dependencies)", &got_initial, &want_initial);
}

fn text(s: &Option<String>) -> &str {
    s.as_deref().unwrap_or("")
}

/// The differences found so far, each a finished message.
struct Diffs(Vec<String>);

impl Diffs {
    fn push(&mut self, msg: String) {
        self.0.push(msg);
    }

    fn eq<T: PartialEq + std::fmt::Debug + ?Sized>(&mut self, what: &str, got: &T, want: &T) {
        if got != want {
            self.0.push(format!("{what}: XML has {got:?}, table has {want:?}"));
        }
    }

    /// Reals must agree bit for bit, so "0.1" written as 0.1000000000000001 is caught.
    fn real(&mut self, what: &str, got: Option<f64>, want: Option<f64>) {
        if got.map(f64::to_bits) != want.map(f64::to_bits) {
            self.0.push(format!("{what}: XML has {got:?}, table has {want:?}"));
        }
    }
}
