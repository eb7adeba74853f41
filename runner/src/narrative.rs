//! Explanations of one specimen's results for report.md: the text is the
//! scenario file's (`[[narrative]]`, e.g. the 13.2 Hz specimen's in
//! `scenarios/paper.toml`), the numbers are the batch's [`Summary`]. A
//! paragraph's `{name}` is one of [`FIELDS`]; its `when` one of [`CONDITIONS`].

use crate::metrics::Deviation;
use crate::report::{f2, RunInfo};
use crate::summary::{Estimate, Summary};
use anyhow::{bail, Result};
use serde::Deserialize;

/// One `[[narrative]]` of a scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Narrative {
    /// The group (DOB off/on pair) it explains.
    pub group: String,
    /// The heading of its report.md section.
    pub title: String,
    pub paragraph: Vec<Paragraph>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paragraph {
    /// Written only when this condition holds.
    pub when: Option<String>,
    pub text: String,
}

/// The numbers a paragraph may quote, formatted as report.md shows them.
/// `off`/`on`: without/with the DOB; `others_*`: the other specimens' values.
pub const FIELDS: [&str; 39] = [
    "shape_off",
    "signed_off",
    "at_off",
    "place_off",
    "rms_off",
    "nrmse_off",
    "others_worst_off",
    "sens_off",
    "others_sens_off",
    "shape_on",
    "signed_on",
    "at_on",
    "place_on",
    "verb",
    "drop",
    "worst_off",
    "worst_on",
    "rms_on",
    "nrmse_on",
    "band",
    "f_n",
    "f_n_1",
    "sens_on",
    "left_pct",
    "left_db",
    "others_left_pct",
    "force_off",
    "force_on",
    "force_ratio",
    "others_force_ratio",
    "gain",
    "phase",
    "miss_pct",
    "others_miss_pct",
    "lag_deg",
    "lag_left_pct",
    "ref_at_off",
    "ref_at_on",
    "ref_at_20",
];

/// `dip_without_dob`: the worst deviation without the DOB is negative;
/// `built_in_reference`: the run used the built-in test signal.
pub const CONDITIONS: [&str; 2] = ["dip_without_dob", "built_in_reference"];

/// Refuses a narrative whose placeholders or conditions are unknown, naming them.
pub fn check(n: &Narrative, origin: &str) -> Result<()> {
    for p in &n.paragraph {
        if let Some(w) = p.when.as_deref().filter(|w| !CONDITIONS.contains(w)) {
            bail!("{origin}: narrative {:?}: when = {w:?} is none of {CONDITIONS:?}", n.group);
        }
        for name in placeholders(&p.text) {
            if !FIELDS.contains(&name) {
                bail!("{origin}: narrative {:?}: {{{name}}} is none of the fields of docs/scenarios.md", n.group);
            }
        }
    }
    Ok(())
}

fn placeholders(text: &str) -> impl Iterator<Item = &str> {
    text.split('{').skip(1).filter_map(|s| s.split_once('}').map(|(name, _)| name))
}

fn fill(text: &str, values: &[(&str, String)]) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find('{') {
        out.push_str(&rest[..i]);
        let (name, after) = rest[i + 1..].split_once('}').unwrap_or((&rest[i + 1..], ""));
        out.push_str(values.iter().find(|(n, _)| *n == name).map_or("?", |(_, v)| v.as_str()));
        rest = after;
    }
    out + rest
}

/// The section's text, or None when the batch has no pair with an estimate for the group.
/// Paragraphs are separated by a blank line, except consecutive list items.
pub fn render(n: &Narrative, sum: &Summary, info: &RunInfo) -> Option<String> {
    let values = values(&n.group, sum, info)?;
    let holds = |w: &str| match w {
        "dip_without_dob" => {
            sum.group(&n.group).0.and_then(|p| p.off.metrics.vs_bare.as_ref()).is_some_and(|d| d.max_signed_db < 0.0)
        }
        _ => info.reference.starts_with("built-in"),
    };
    let mut s = String::new();
    let mut last_item = false;
    for p in n.paragraph.iter().filter(|p| p.when.as_deref().is_none_or(holds)) {
        let item = p.text.starts_with("- ");
        // A blank line between paragraphs, none inside a list.
        let joined = s.is_empty() || (item && last_item);
        if !joined {
            s.push('\n');
        }
        s += &fill(&p.text, &values);
        s.push('\n');
        last_item = item;
    }
    Some(s)
}

fn values(group: &str, sum: &Summary, info: &RunInfo) -> Option<Vec<(&'static str, String)>> {
    let (Some(p), Some(e)) = sum.group(group) else { return None };
    let (off, on) = (p.off.metrics.vs_bare.as_ref()?, p.on.metrics.vs_bare.as_ref()?);
    let es = &sum.estimates;
    let shape = |d: &Deviation| if d.max_signed_db < 0.0 { "dip" } else { "peak" }.to_owned();
    let omega_l = crate::report::controller_real(info, p.on, "omega_l");
    let lag = 3.0 * (2.0 * std::f64::consts::PI * e.f_n / omega_l).atan();
    let df = p.off.psd_table.df;
    let place = |f: f64| {
        let bins = ((f - e.f_n) / df).round();
        match bins {
            0.0 => format!("the PSD bin nearest the specimen's fixed-base frequency {:.2} Hz", e.f_n),
            b => format!(
                "{} bin{} (Δf = {df:.3} Hz) {} the specimen's fixed-base frequency {:.2} Hz",
                b.abs(),
                if b.abs() > 1.0 { "s" } else { "" },
                if b < 0.0 { "below" } else { "above" },
                e.f_n
            ),
        }
    };
    let others = |f: &dyn Fn(&Estimate) -> String| -> String {
        let v: Vec<String> = es.iter().filter(|x| x.group != group).map(|x| format!("{} {}", x.group, f(x))).collect();
        if v.is_empty() {
            "–".into()
        } else {
            v.join(", ")
        }
    };
    let worst_off: Vec<String> = sum
        .pairs
        .iter()
        .filter(|q| q.group != group)
        .filter_map(|q| Some(format!("{} {:.2} dB", q.group, q.off.metrics.vs_bare.as_ref()?.max_abs_db)))
        .collect();
    let nrmse = |o: &crate::batch::Outcome| format!("{:.3}", o.metrics.nrmse_vs_bare.unwrap_or(f64::NAN));
    let ref_db = |f: f64| format!("{:+.1}", crate::report::ref_level_db(p.off, f));
    Some(vec![
        ("shape_off", shape(off)),
        ("signed_off", f2(off.max_signed_db)),
        ("at_off", format!("{:.2}", off.max_abs_at_hz)),
        ("place_off", place(off.max_abs_at_hz)),
        ("rms_off", format!("{:.2}", off.rms_db)),
        ("nrmse_off", nrmse(p.off)),
        ("others_worst_off", worst_off.join(", ")),
        ("sens_off", format!("{:.3}", e.sensitivity_off)),
        ("others_sens_off", others(&|x| format!("{:.3}", x.sensitivity_off))),
        ("shape_on", shape(on)),
        ("signed_on", f2(on.max_signed_db)),
        ("at_on", format!("{:.2}", on.max_abs_at_hz)),
        ("place_on", place(on.max_abs_at_hz)),
        ("verb", if on.max_abs_db + 0.05 < off.max_abs_db { "falls" } else { "does not fall" }.into()),
        ("drop", format!("{:.2}", off.max_abs_db - on.max_abs_db)),
        ("worst_off", format!("{:.2}", off.max_abs_db)),
        ("worst_on", format!("{:.2}", on.max_abs_db)),
        ("rms_on", format!("{:.2}", on.rms_db)),
        ("nrmse_on", nrmse(p.on)),
        ("band", if on.within_tolerance { "stays within" } else { "still leaves" }.into()),
        ("f_n", format!("{:.2}", e.f_n)),
        ("f_n_1", format!("{:.1}", e.f_n)),
        ("sens_on", format!("{:.3}", e.sensitivity_on)),
        ("left_pct", format!("{:.0}", 100.0 * e.left())),
        ("left_db", format!("{:+.1}", 20.0 * e.left().log10())),
        ("others_left_pct", others(&|x| format!("{:.0} %", 100.0 * x.left()))),
        ("force_off", format!("{:.0}", e.force_rms_off)),
        ("force_on", format!("{:.0}", e.force_rms_on)),
        ("force_ratio", format!("{:.1}", e.force_rms_on / e.force_rms_off)),
        ("others_force_ratio", others(&|x| format!("×{:.1}", x.force_rms_on / x.force_rms_off))),
        ("gain", format!("{:.3}", e.gain)),
        ("phase", format!("{:+.1}", e.phase_deg)),
        ("miss_pct", format!("{:.0}", 100.0 * e.estimate_error)),
        ("others_miss_pct", others(&|x| format!("{:.0} %", 100.0 * x.estimate_error))),
        ("lag_deg", format!("{:.1}", lag.to_degrees())),
        ("lag_left_pct", format!("{:.0}", 100.0 * 2.0 * (lag / 2.0).sin())),
        ("ref_at_off", ref_db(off.max_abs_at_hz)),
        ("ref_at_on", ref_db(on.max_abs_at_hz)),
        ("ref_at_20", ref_db(19.99)),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{ScenarioFile, PAPER_TOML};

    fn file(narrative: &str) -> anyhow::Result<ScenarioFile> {
        let text = format!("[[scenario]]\nname = \"a\"\ngroup = \"g\"\n\n[[narrative]]\n{narrative}");
        ScenarioFile::parse(&text, "test.toml")
    }

    #[test]
    fn the_paper_narrative_quotes_only_known_fields() {
        let f = ScenarioFile::parse(PAPER_TOML, "paper.toml").unwrap();
        let n = f.narratives.iter().find(|n| n.group == "13.2Hz").unwrap();
        assert_eq!(n.title, "The 13.2 Hz specimen");
        // 9 paragraphs, 2 of them conditional; parse() has checked every {field} against FIELDS.
        assert_eq!((n.paragraph.len(), n.paragraph.iter().filter(|p| p.when.is_some()).count()), (9, 2));
    }

    #[test]
    fn unknown_fields_conditions_and_groups_are_refused_by_name() {
        let e = file("group = \"g\"\ntitle = \"t\"\n[[narrative.paragraph]]\ntext = \"x {nope} y\"").unwrap_err();
        assert!(format!("{e:#}").contains("{nope} is none of the fields"), "{e:#}");
        let e =
            file("group = \"g\"\ntitle = \"t\"\n[[narrative.paragraph]]\nwhen = \"rainy\"\ntext = \"x\"").unwrap_err();
        assert!(format!("{e:#}").contains("when = \"rainy\""), "{e:#}");
        let e = file("group = \"h\"\ntitle = \"t\"\n[[narrative.paragraph]]\ntext = \"x\"").unwrap_err();
        assert!(format!("{e:#}").contains("narrative \"h\" is about no group"), "{e:#}");
    }

    #[test]
    fn fields_are_filled_in_place() {
        let v = [("a", "1".to_owned()), ("bb", "-2.50".to_owned())];
        assert_eq!(fill("x {a} y {bb}{a}.", &v), "x 1 y -2.501.");
        assert_eq!(placeholders("{a} and {bb}").collect::<Vec<_>>(), ["a", "bb"]);
    }
}
