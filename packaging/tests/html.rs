//! The documentation page, generated for a sample table.

use model_description::*;
use packaging::html::{esc, index_html};

static ITEMS: &[EnumItem] = &[
    EnumItem { name: "external", value: 1, description: "from input acceleration_reference" },
    EnumItem { name: "builtin", value: 2, description: "the multisine of section 4" },
];

static VARS: &[Variable] = &[
    Variable {
        vr: 1,
        name: "acceleration_reference",
        kind: Kind::Real { unit: Some("m/s2"), start: Some(0.0), min: None, max: None },
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        description: "a_ref, Fig. 4",
        depends_on: None,
    },
    Variable {
        vr: 2,
        name: "valve_command",
        kind: Kind::Real { unit: Some("V"), start: None, min: None, max: None },
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: None,
        description: "V_e, eq. (19) <direct>",
        depends_on: Some(&["acceleration_reference"]),
    },
    Variable {
        vr: 3,
        name: "K_ad",
        kind: Kind::Real { unit: Some("V/m"), start: Some(160.0), min: Some(0.0), max: None },
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        description: "K_ad, Table 2 (read as 1.60e2, docs/paper-reading.md#k_ad)",
        depends_on: None,
    },
    Variable {
        vr: 4,
        name: "Ts",
        kind: Kind::Real { unit: Some("s"), start: Some(2e-4), min: None, max: None },
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        description: "sample time T_s",
        depends_on: None,
    },
    Variable {
        vr: 5,
        name: "reference_source",
        kind: Kind::Enumeration { type_name: "ReferenceSource", start: Some(2) },
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        description: "where a_ref comes from",
        depends_on: None,
    },
    Variable {
        vr: 6,
        name: "dob_enabled",
        kind: Kind::Boolean { start: Some(true) },
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        initial: None,
        description: "DOB on",
        depends_on: None,
    },
];

static INFO: ModelInfo = ModelInfo {
    model_name: "DOB controller",
    model_identifier: "DobController",
    description: "Controller & DOB of Iwasaki et al.",
    author: "tests",
    version: "0.1.0",
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 40.0, step_size: 2e-4 },
    enumerations: &[EnumType { name: "ReferenceSource", description: "source of a_ref", items: ITEMS }],
    variables: VARS,
};

fn page(fragment: Option<&str>) -> String {
    let g = guid::guid(&INFO);
    let md = xml::parse(&xml::to_xml(&INFO, &g).unwrap()).unwrap();
    index_html(&md, fragment, &["linux64 (x86-64 Linux with glibc 2.17 or newer)".into()])
}

#[test]
fn standalone_page_with_title_and_metadata() {
    let h = page(None);
    assert!(h.starts_with("<!DOCTYPE html>"));
    assert!(h.contains("<title>DOB controller</title>"));
    assert!(h.contains("<dt>platforms</dt><dd>linux64 (x86-64 Linux with glibc 2.17 or newer)</dd>"));
    assert!(h.contains("<p>Controller &amp; DOB of Iwasaki et al.</p>"));
    assert!(h.contains(&guid::guid(&INFO)));
    assert!(h.contains("<style>"));
    assert!(!h.contains("http://") && !h.contains("https://") && !h.contains("<link") && !h.contains("<script"));
    assert!(h.contains("No model documentation"));
    assert!(h.trim_end().ends_with("</html>"));
}

#[test]
fn fragment_is_inserted_before_the_tables() {
    let h = page(Some("<p>Eq. (1): <i>m ÿ = f</i></p>\n"));
    let f = h.find("<p>Eq. (1): <i>m ÿ = f</i></p>").unwrap();
    assert!(f < h.find("<h2>Variables</h2>").unwrap());
    assert!(!h.contains("No model documentation"));
}

#[test]
fn every_variable_has_a_row_with_its_attributes() {
    let h = page(None);
    for v in VARS {
        assert!(
            h.contains(&format!("<tr><td><code>{}</code></td><td class=\"num\">{}</td>", v.name, v.vr)),
            "{}",
            v.name
        );
        assert!(h.contains(&esc(v.description)), "{}", v.name);
    }
    for heading in ["<h3>Inputs</h3>", "<h3>Outputs</h3>", "<h3>Parameters</h3>"] {
        assert!(h.contains(heading));
    }
    assert!(!h.contains("<h3>Local variables</h3>"));
    assert!(h.contains("<td>V/m</td><td class=\"num\">160</td><td class=\"num\">0</td>"));
    assert!(h.contains("<td class=\"num\">0.0002</td>"));
    assert!(h.contains(
        "V_e, eq. (19) &lt;direct&gt; <em>Direct feedthrough from <code>acceleration_reference</code>.</em>"
    ));
    assert!(h.contains("Enumeration <a href=\"#type-ReferenceSource\">ReferenceSource</a>"));
    assert!(h.contains("<td class=\"num\">2 (builtin)</td>"));
    assert!(h.contains("<h3 id=\"type-ReferenceSource\">ReferenceSource</h3>"));
    assert!(h.contains("<td><code>builtin</code></td><td>the multisine of section 4</td>"));
}

#[test]
fn fmpy_example_uses_real_names() {
    let h = page(None);
    let ex = &h[h.find("<h2>Using it from fmpy</h2>").unwrap()..];
    assert!(ex.contains("filename = &#39;DobController.fmu&#39;"));
    assert!(ex.contains("simulate_fmu(filename"));
    assert!(ex.contains("start_values={&#39;K_ad&#39;: 160.0, &#39;Ts&#39;: 0.0002}"));
    assert!(ex.contains("output=[&#39;valve_command&#39;]"));
    assert!(ex.contains("FMU2Slave(guid=md.guid"));
    assert!(ex.contains("fmu.setReal([vr[&#39;acceleration_reference&#39;]], [0.0])"));
    assert!(ex.contains("fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)"));
    assert!(ex.contains("for n in range(5000):"));
}

#[test]
fn page_is_deterministic() {
    assert_eq!(page(None), page(None));
}
