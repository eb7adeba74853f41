//! `to_xml` → `parse` → `check_matches` on the sample table, and the XML's shape.

mod common;
use common::*;
use model_description::guid::guid;
use model_description::xml::{self, check_matches, format_real, parse, to_xml};

fn sample_xml() -> String {
    to_xml(&SAMPLE, &guid(&SAMPLE)).expect("sample is valid")
}

#[test]
fn round_trip_matches_the_table() {
    let text = sample_xml();
    let parsed = parse(&text).expect("parses");
    assert_eq!(check_matches(&SAMPLE, &guid(&SAMPLE), &parsed), Ok(()));
    assert_eq!(parsed.model_identifier(), Some("Sample"));
    assert_eq!(parsed.model_variables.variables.len(), SAMPLE.variables.len());
}

#[test]
fn output_is_deterministic() {
    assert_eq!(sample_xml(), sample_xml());
    // The date is the commit's, fixed at build time, not the clock's.
    match model_description::xml::generation_date_and_time() {
        Some(d) => assert!(sample_xml().contains(&format!("generationDateAndTime=\"{d}\""))),
        None => assert!(!sample_xml().contains("generationDateAndTime")),
    }
}

#[test]
fn reals_parse_back_bit_exactly() {
    let parsed = parse(&sample_xml()).unwrap();
    for (sv, v) in parsed.model_variables.variables.iter().zip(SAMPLE.variables) {
        if let model_description::Kind::Real { start, .. } = v.kind {
            let got = sv.real.as_ref().unwrap().start;
            assert_eq!(got.map(f64::to_bits), start.map(f64::to_bits), "{}", v.name);
        }
    }
    for x in [0.0, -0.0, 2e-4, 1e-300, 4.06e6, 0.1 + 0.2, 1.0 / 3.0, f64::MAX, f64::MIN_POSITIVE, 5e-324, -123.456e-7] {
        let s = format_real(x);
        assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x:e} written as {s}");
    }
    assert_eq!(format_real(2e-4), "0.0002");
    assert_eq!(format_real(590.0), "590");
    assert_eq!(format_real(1e-300), "1e-300");
}

/// The root's children in the order the FMI 2.0 schema prescribes.
#[test]
fn root_elements_in_schema_order() {
    let text = sample_xml();
    assert!(text.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription "));
    let order = [
        "<CoSimulation ",
        "<UnitDefinitions>",
        "<TypeDefinitions>",
        "<LogCategories>",
        "<DefaultExperiment ",
        "<ModelVariables>",
        "<ModelStructure>",
    ];
    let pos: Vec<usize> = order.iter().map(|t| text.find(t).unwrap_or_else(|| panic!("no {t}"))).collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "order {pos:?}");
    for inner in ["<Outputs>", "<InitialUnknowns>"] {
        assert!(text.find(inner).unwrap() > pos[6]);
    }
    assert!(text.find("<Outputs>").unwrap() < text.find("<InitialUnknowns>").unwrap());
}

#[test]
fn root_and_cosimulation_attributes() {
    let text = sample_xml();
    for attr in [
        r#"fmiVersion="2.0""#,
        r#"modelName="Sample table""#,
        r#"variableNamingConvention="flat""#,
        r#"numberOfEventIndicators="0""#,
        r#"modelIdentifier="Sample""#,
        r#"canHandleVariableCommunicationStepSize="true""#,
        r#"canGetAndSetFMUstate="true""#,
        r#"canSerializeFMUstate="true""#,
        r#"canNotUseMemoryManagementFunctions="true""#,
        r#"providesDirectionalDerivative="false""#,
        r#"canRunAsynchronuously="false""#,
        r#"<DefaultExperiment startTime="0" stopTime="40" stepSize="0.0002"/>"#,
    ] {
        assert!(text.contains(attr), "missing {attr}");
    }
    let gen = format!(r#"generationTool="{}""#, xml::GENERATION_TOOL);
    assert!(text.contains(&gen));
    assert!(text.contains(&format!(r#"guid="{}""#, guid(&SAMPLE))));
}

#[test]
fn units_types_and_variables_written_as_fmi_wants() {
    let text = sample_xml();
    // Only used units, each with its BaseUnit; volt is kg·m²·s⁻³·A⁻¹.
    assert!(text.contains(r#"<Unit name="V">"#));
    assert!(text.contains(r#"<BaseUnit kg="1" m="2" s="-3" A="-1"/>"#));
    assert!(!text.contains(r#"<Unit name="m/s3">"#));
    assert!(text.contains(r#"<SimpleType name="SpecimenModel" description="Which specimen sits on the table">"#));
    assert!(text.contains(r#"<Item name="linear" value="2" description="mass-spring-damper, eq. (2)"/>"#));
    assert!(text.contains(r#"<Enumeration declaredType="SpecimenModel" start="2"/>"#));
    assert!(text.contains(r#"<Boolean start="true"/>"#));
    assert!(text.contains(r#"<String start="tuned"/>"#));
    assert!(text.contains(r#"<Real unit="kg" start="590" min="0" max="10000"/>"#));
    // Special characters are escaped and come back unchanged.
    assert!(text.contains("&lt;test&gt;"));
    assert!(text.contains(r#"<Category name="logStatusError""#));
}

#[test]
fn model_structure_indices_and_dependencies() {
    let p = parse(&sample_xml()).unwrap();
    let outs = &p.model_structure.outputs.as_ref().unwrap().unknowns;
    // Outputs: every output in ModelVariables order, 1-based.
    let idx: Vec<u32> = outs.iter().map(|u| u.index).collect();
    assert_eq!(idx, [4, 5, 6, 7, 19]);
    assert_eq!(outs[0].dependencies, None);
    assert_eq!(outs[1].dependencies.as_deref(), Some(""));
    assert_eq!(outs[1].dependencies_kind, None);
    // Sorted by index although the table lists them the other way round.
    assert_eq!(outs[2].dependencies.as_deref(), Some("2 3"));
    assert_eq!(outs[2].dependencies_kind.as_deref(), Some("dependent dependent"));
    // InitialUnknowns: calculated outputs and calculated parameters; not the exact output.
    let init: Vec<u32> =
        p.model_structure.initial_unknowns.as_ref().unwrap().unknowns.iter().map(|u| u.index).collect();
    assert_eq!(init, [4, 5, 6, 14, 19]);
    assert!(p.model_structure.derivatives.is_none());
    let v = p.variable_by_index(outs[2].index).unwrap();
    assert_eq!(v.name, "valve_feedthrough");
    assert_eq!(v.description.as_deref(), Some("feedthrough V_e = E + ..., eq. (19) & <test> \"quoted\""));
}

#[test]
fn changed_table_is_reported() {
    let parsed = parse(&sample_xml()).unwrap();
    let changed = with_changed("Ts", |v| {
        v.kind = model_description::Kind::Real { unit: Some("s"), start: Some(1e-4), min: None, max: None }
    });
    let diffs = check_matches(&changed, &guid(&changed), &parsed).unwrap_err();
    assert!(diffs.iter().any(|d| d.starts_with("guid:")), "{diffs:?}");
    assert!(diffs.iter().any(|d| d.starts_with("Ts: start")), "{diffs:?}");

    let renamed = with_changed("valve_command", |v| v.name = "valve_cmd");
    let diffs = check_matches(&renamed, &guid(&SAMPLE), &parsed).unwrap_err();
    assert!(diffs.iter().any(|d| d.contains("valve_cmd: name")), "{diffs:?}");

    let wrong_guid = check_matches(&SAMPLE, "{00000000-0000-0000-0000-000000000000}", &parsed).unwrap_err();
    assert_eq!(wrong_guid.len(), 1, "{wrong_guid:?}");
}

#[test]
fn edited_xml_is_reported() {
    let g = guid(&SAMPLE);
    let text = sample_xml();
    let edited = text.replace(r#"start="0.0002""#, r#"start="0.00020000000000000001""#);
    // Same double: this is not a difference.
    assert_eq!(check_matches(&SAMPLE, &g, &parse(&edited).unwrap()), Ok(()));
    let edited = text.replace(r#"start="0.0002""#, r#"start="0.0002000000000000001""#);
    let diffs = check_matches(&SAMPLE, &g, &parse(&edited).unwrap()).unwrap_err();
    assert!(diffs.iter().any(|d| d.starts_with("Ts: start")), "{diffs:?}");
    let edited = text.replace(r#"modelIdentifier="Sample""#, r#"modelIdentifier="Other""#);
    let diffs = check_matches(&SAMPLE, &g, &parse(&edited).unwrap()).unwrap_err();
    assert!(diffs.iter().any(|d| d.starts_with("CoSimulation")), "{diffs:?}");
    let edited = text.replace(r#"dependencies="2 3""#, r#"dependencies="2""#);
    let diffs = check_matches(&SAMPLE, &g, &parse(&edited).unwrap()).unwrap_err();
    assert!(diffs.iter().any(|d| d.starts_with("ModelStructure/Outputs")), "{diffs:?}");
}

#[test]
fn garbage_does_not_parse() {
    assert!(parse("<fmiModelDescription").is_err());
    assert!(parse("<other/>").is_err());
}
