//! What a batch tells its reader: `metrics.json`, the terminal summary and
//! `report.md`, all from the same numbers.

use crate::batch::{Baselines, Outcome, Results};
use crate::fmu::Fmu;
use crate::metrics::{Deviation, BAND, TOLERANCE_DB};
use crate::narrative::{self, Narrative};
use crate::scenario::Settings;
use crate::summary::{Estimate, Summary};
use serde_json::{json, Value as Json};
use std::fmt::Write as _;
use std::time::Duration;

/// The run's context, for the files' settings sections.
pub struct RunInfo<'a> {
    pub command: String,
    pub settings: &'a Settings,
    pub plant: &'a Fmu,
    pub controller: &'a Fmu,
    /// Specimen.fmu, with `run --specimen-fmu`.
    pub specimen: Option<&'a Fmu>,
    /// "built-in test signal (docs/test-signal.md)" or the record's file name.
    pub reference: String,
    pub wall: Duration,
    /// The scenario file's explanations, each a section of report.md.
    pub narratives: &'a [Narrative],
}

fn dev_json(d: &Deviation) -> Json {
    json!({
        "max_abs_db": d.max_abs_db,
        "max_abs_at_hz": d.max_abs_at_hz,
        "max_signed_db": d.max_signed_db,
        "rms_db": d.rms_db,
        "within_3db": d.within_tolerance,
        "bins": d.bins,
    })
}

fn fmu_json(f: &Fmu) -> Json {
    json!({
        "file": f.path.display().to_string(),
        "model_identifier": f.model_identifier,
        "guid": f.guid(),
        "generation_tool": f.description.generation_tool,
        "fmi_version": f.description.fmi_version.major(),
    })
}

/// The FMI version(s) of `fmus`: "FMI 3.0", or "FMI 2.0 and FMI 3.0" for a mix.
pub fn fmi_versions(fmus: &[&Fmu]) -> String {
    let mut v: Vec<String> = fmus.iter().map(|f| f.fmi_version().to_string()).collect();
    v.sort();
    v.dedup();
    v.join(" and ")
}

impl RunInfo<'_> {
    /// The FMI version(s) of the FMUs that ran.
    pub fn fmi_versions(&self) -> String {
        let all: Vec<&Fmu> = [Some(self.plant), Some(self.controller), self.specimen].into_iter().flatten().collect();
        fmi_versions(&all)
    }
}

/// The contents of `metrics.json`.
pub fn metrics_json(r: &Results, sum: &Summary, info: &RunInfo) -> Json {
    let seed = r.outcomes.first().map(|o| o.resolved.seed);
    let scenarios: Vec<Json> = r
        .outcomes
        .iter()
        .map(|o| {
            let m = &o.metrics;
            json!({
                "name": o.scenario.name,
                "title": o.scenario.title,
                "group": o.scenario.group,
                "dob_enabled": o.resolved.dob,
                "baseline": o.baseline.map(|i| r.outcomes[i].scenario.name.clone()),
                "parameters": o.resolved.applied,
                "vs_reference": dev_json(&m.vs_reference),
                "nrmse_vs_reference": m.nrmse_vs_reference,
                "vs_bare": m.vs_bare.as_ref().map(dev_json),
                "nrmse_vs_bare": m.nrmse_vs_bare,
                "rms_table_acceleration": m.rms_table_acceleration,
                "rms_reference": m.rms_reference,
                "csv": o.csv.as_ref().map(|p| p.display().to_string()),
                "simulation_wall_s": o.rec.wall.as_secs_f64(),
                "fmu_warnings": o.rec.warnings,
            })
        })
        .collect();
    let reductions: Vec<Json> = sum
        .pairs
        .iter()
        .map(|p| {
            json!({
                "group": p.group,
                "without_dob": p.off.scenario.name,
                "with_dob": p.on.scenario.name,
                "max_abs_dev_vs_bare_without_db": p.off.metrics.vs_bare.as_ref().map(|d| d.max_abs_db),
                "max_abs_dev_vs_bare_with_db": p.on.metrics.vs_bare.as_ref().map(|d| d.max_abs_db),
                "reduction_db": p.reduction_db(),
            })
        })
        .collect();
    json!({
        "command": info.command,
        "settings": {
            "preset": info.settings.preset.name(),
            "master": info.settings.master.name(),
            "fmi": info.fmi_versions(),
            "step_s": r.h,
            "steps": r.steps,
            "duration_s": r.steps as f64 * r.h,
            "seed": seed,
            "reference": info.reference,
            "extra_parameters": info.settings.sets.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
            "plant_fmu": fmu_json(info.plant),
            "controller_fmu": fmu_json(info.controller),
            "specimen_fmu": info.specimen.map(fmu_json),
        },
        "method": {
            "psd": format!("Welch, Hann window, {}-point segments (the segment used: 32768 points at Ts, or the whole record when shorter), 50 % overlap, constant detrend, density scaling, fs = 1/step", r.nperseg),
            "nperseg": r.nperseg,
            "df_hz": 1.0 / (r.nperseg as f64 * r.h),
            "band_hz": [BAND.0, BAND.1],
            "tolerance_db": TOLERANCE_DB,
            "deviation": "10 log10(P_table / P_ref) per bin in the band; P_ref = PSD of the reference (vs_reference) or of the bare table's acceleration (vs_bare)",
            "nrmse": "||a_table - a_ref|| / ||a_ref|| over the samples t_n = n h, n < steps",
            "signals": "a_table = plant.table_acceleration (true), a_ref = controller.acceleration_reference_used",
        },
        "baseline": baseline_rule(r),
        "scenarios": scenarios,
        "dob_reduction": reductions,
        "at_specimen_frequency": sum.estimates.iter().map(|e| json!({
            "group": e.group,
            "specimen_frequency_hz": e.f_n,
            "bin_hz": e.bin_hz,
            "estimate_gain": e.gain,
            "estimate_phase_deg": e.phase_deg,
            "estimate_error": e.estimate_error,
            "sensitivity_times_m_t_without_dob": e.sensitivity_off,
            "sensitivity_times_m_t_with_dob": e.sensitivity_on,
            "specimen_force_rms_without_dob_n": e.force_rms_off,
            "specimen_force_rms_with_dob_n": e.force_rms_on,
        })).collect::<Vec<_>>(),
        "wall_s": info.wall.as_secs_f64(),
    })
}

pub(crate) fn f2(x: f64) -> String {
    format!("{x:+.2}")
}

fn dev_cells(d: Option<&Deviation>) -> [String; 3] {
    match d {
        Some(d) => [f2(d.max_signed_db), format!("{:.2}", d.max_abs_at_hz), format!("{:.2}", d.rms_db)],
        None => ["–".into(), "–".into(), "–".into()],
    }
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("–".into(), |v| format!("{v:.digits$}"))
}

/// Rows of the per-scenario table: scenario, DOB, then vs-reference and vs-bare columns.
fn rows(r: &Results) -> Vec<Vec<String>> {
    r.outcomes
        .iter()
        .map(|o| {
            let m = &o.metrics;
            let [rd, rf, rr] = dev_cells(Some(&m.vs_reference));
            let [bd, bf, br] = dev_cells(m.vs_bare.as_ref());
            let ok = |d: Option<&Deviation>| {
                d.map_or("–".into(), |d| if d.within_tolerance { "yes".into() } else { "no".into() })
            };
            vec![
                o.scenario.name.clone(),
                if o.resolved.dob { "on".into() } else { "off".into() },
                rd,
                rf,
                rr,
                format!("{:.4}", m.nrmse_vs_reference),
                ok(Some(&m.vs_reference)),
                bd,
                bf,
                br,
                opt(m.nrmse_vs_bare, 4),
                ok(m.vs_bare.as_ref()),
            ]
        })
        .collect()
}

const HEADER: [&str; 12] = [
    "scenario",
    "DOB",
    "ref: worst dB",
    "at Hz",
    "RMS dB",
    "NRMSE",
    "±3 dB",
    "bare: worst dB",
    "at Hz",
    "RMS dB",
    "NRMSE",
    "±3 dB",
];

/// A plain-text table, columns padded to their widest cell.
fn text_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let w: Vec<usize> = (0..header.len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).chain([header[c].chars().count()]).max().unwrap_or(0))
        .collect();
    let line = |cells: Vec<&str>| {
        let padded: Vec<String> = cells.iter().zip(&w).map(|(c, w)| format!("{c:>w$}")).collect();
        padded.join("  ") + "\n"
    };
    let mut s = line(header.to_vec());
    for r in rows {
        s += &line(r.iter().map(String::as_str).collect());
    }
    s
}

fn md_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!("| {} |\n|{}\n", header.join(" | "), "---:|".repeat(header.len()));
    for r in rows {
        s += &format!("| {} |\n", r.join(" | "));
    }
    s
}

fn pair_rows(sum: &Summary) -> Vec<Vec<String>> {
    sum.pairs
        .iter()
        .map(|p| {
            let off = p.off.metrics.vs_bare.as_ref();
            let on = p.on.metrics.vs_bare.as_ref();
            vec![
                p.group.to_owned(),
                opt(off.map(|d| d.max_abs_db), 2),
                opt(on.map(|d| d.max_abs_db), 2),
                opt(p.reduction_db(), 2),
                opt(off.map(|d| d.rms_db), 2),
                opt(on.map(|d| d.rms_db), 2),
                opt(p.off.metrics.nrmse_vs_bare, 4),
                opt(p.on.metrics.nrmse_vs_bare, 4),
            ]
        })
        .collect()
}

const PAIR_HEADER: [&str; 8] =
    ["specimen", "max abs dev off", "max abs dev on", "DOB reduction dB", "RMS off", "RMS on", "NRMSE off", "NRMSE on"];

/// The summary printed to the terminal.
pub fn summary(r: &Results, sum: &Summary) -> String {
    let mut s = String::from("PSD deviation over 0.5–20 Hz (dB; worst is signed, + = table above) and NRMSE, vs reference and vs bare table:\n");
    s += &text_table(&HEADER, &rows(r));
    let pr = pair_rows(sum);
    if !pr.is_empty() {
        s += "\nDOB benefit per specimen (deviation vs bare table, dB):\n";
        s += &text_table(&PAIR_HEADER, &pr);
    }
    s
}

/// 10 log10 of the reference PSD at `f` relative to its mean over the flat 2–15 Hz part.
pub(crate) fn ref_level_db(o: &Outcome, f: f64) -> f64 {
    let p = &o.psd_ref;
    let flat: Vec<f64> = p.bins_in(2.0, 15.0).map(|k| p.psd[k]).collect();
    let mean = flat.iter().sum::<f64>() / flat.len().max(1) as f64;
    let k = ((f / p.df).round() as usize).min(p.psd.len() - 1);
    10.0 * (p.psd[k] / mean).log10()
}

/// The value a scenario gave a controller Real, or its start value.
pub(crate) fn controller_real(info: &RunInfo, o: &Outcome, name: &str) -> f64 {
    use crate::fmu::Value;
    let vr = info.controller.vr(name).ok();
    let set = o.resolved.controller.iter().find(|(v, _)| Some(*v) == vr).map(|&(_, v)| v);
    match set.map(Ok).unwrap_or_else(|| info.controller.start_value(name)) {
        Ok(Value::Real(x)) => x,
        _ => f64::NAN,
    }
}

const ESTIMATE_HEADER: [&str; 10] = [
    "specimen",
    "f_n Hz",
    "estimate gain",
    "estimate phase °",
    "estimate error",
    "abs S·M_t off",
    "abs S·M_t on",
    "DOB leaves",
    "RMS D off N",
    "RMS D on N",
];

fn estimate_rows(es: &[Estimate]) -> Vec<Vec<String>> {
    es.iter()
        .map(|e| {
            vec![
                e.group.to_owned(),
                format!("{:.2}", e.f_n),
                format!("{:.3}", e.gain),
                format!("{:+.1}", e.phase_deg),
                format!("{:.3}", e.estimate_error),
                format!("{:.3}", e.sensitivity_off),
                format!("{:.3}", e.sensitivity_on),
                format!("{:.2} ({:+.1} dB)", e.left(), 20.0 * e.left().log10()),
                format!("{:.0}", e.force_rms_off),
                format!("{:.0}", e.force_rms_on),
            ]
        })
        .collect()
}

/// How the baselines were chosen, for metrics.json.
fn baseline_rule(r: &Results) -> String {
    match &r.baselines {
        Baselines::None => "none (--no-baseline)".into(),
        Baselines::Named(n) => format!("the scenario {n:?}, for every scenario (the scenario file's baseline)"),
        Baselines::Derived => "its own baseline: the same configuration with the specimen removed (plant.specimen_model = none, every specimen setting dropped, controller settings unchanged)".into(),
    }
}

/// The Baselines section of report.md: the rule, and each scenario's baseline with its settings.
fn baselines_md(r: &Results) -> String {
    let mut s = format!("\n## Baselines\n\n\"vs bare\" compares each scenario with {}.\n\n", baseline_rule(r));
    if r.baselines == Baselines::None {
        return s;
    }
    s += "| scenario | baseline |\n|---|---|\n";
    for o in &r.outcomes {
        let b = o.baseline.map_or("–".into(), |i| format!("`{}`", r.outcomes[i].scenario.name));
        let _ = writeln!(s, "| `{}` | {b} |", o.scenario.name);
    }
    let mut bases: Vec<usize> = r.outcomes.iter().filter_map(|o| o.baseline).collect();
    bases.sort_unstable();
    bases.dedup();
    s += "\nThe baselines ran with these settings (besides the FMUs' start values):\n\n";
    for i in bases {
        let o = &r.outcomes[i];
        let _ = writeln!(s, "- `{}`: {}", o.scenario.name, o.resolved.applied.join(", "));
    }
    s
}

/// The contents of `report.md`. `figures` are (file stem, caption) pairs.
pub fn report_md(r: &Results, sum: &Summary, info: &RunInfo, figures: &[(String, String)]) -> String {
    let mut s = String::from("# Shaking table with disturbance observer: co-simulation results\n\n");
    let _ = writeln!(s, "Generated by `{}`.\n", info.command);
    s += "## Settings\n\n";
    let seed = r.outcomes.first().map_or("–".into(), |o| o.resolved.seed.to_string());
    let rows = [
        (
            "feedforward preset",
            format!("`{}` (A_I, V_I, B = {})", info.settings.preset.name(), {
                let g = info.settings.preset.gains();
                format!("{}, {}, {}", g[0].1, g[1].1, g[2].1)
            }),
        ),
        ("master algorithm", info.settings.master.name().to_owned()),
        ("FMI version", info.fmi_versions()),
        ("communication step h", format!("{} s ({} steps)", r.h, r.steps)),
        ("duration", format!("{} s", r.steps as f64 * r.h)),
        ("reference", info.reference.clone()),
        ("reference seed", seed),
        (
            "extra --set",
            if info.settings.sets.is_empty() {
                "none".into()
            } else {
                info.settings.sets.iter().map(|a| format!("`{a}`")).collect::<Vec<_>>().join(", ")
            },
        ),
        ("plant FMU", format!("`{}`, GUID `{}`", info.plant.path.display(), info.plant.guid())),
        ("controller FMU", format!("`{}`, GUID `{}`", info.controller.path.display(), info.controller.guid())),
        ("wall time", format!("{:.1} s for the whole batch", info.wall.as_secs_f64())),
    ];
    for (k, v) in rows {
        let _ = writeln!(s, "- **{k}**: {v}");
    }
    s += &baselines_md(r);
    s += "\n## Metrics\n\n";
    let _ = writeln!(
        s,
        "- **PSD**: Welch's method, Hann window, {}-point segments (Δf = {:.4} Hz; {}), 50 % overlap, each segment's mean \
         removed, averaged over the whole record.",
        r.nperseg,
        1.0 / (r.nperseg as f64 * r.h),
        if r.nperseg == r.steps {
            "one segment, the whole record: it is shorter than the 6.55 s segment of docs/metrics.md"
        } else {
            "the 32768 points at T_s of docs/metrics.md, the same 6.55 s segment at any other step"
        },
    );
    s += "- **deviation(f)** = 10 log10(P_table(f) / P_ref(f)) for every bin between 0.5 and 20 Hz. \
          *worst dB* is the deviation of largest magnitude, with its sign (+: the table has more power than P_ref) \
          and its frequency; *RMS dB* is the root-mean-square deviation over the band's bins; *±3 dB* says whether \
          every bin is within the usual random-vibration control tolerance.\n";
    s += "- **vs reference**: P_ref is the PSD of the acceleration reference the controller used. \
          **vs bare**: P_ref is the PSD of the baseline's acceleration under the same signal (the paper's own comparison; see Baselines).\n";
    s += "- **NRMSE** = ‖a_table − a_ref‖ / ‖a_ref‖ over the record, in the time domain, against the reference or the bare table's acceleration.\n";
    s += "- **DOB reduction** = worst |deviation vs bare| without the DOB minus with it; positive means the DOB brings the table closer to the bare table.\n";
    s += "- a_table is the plant's true `table_acceleration`; the reference is the controller output `acceleration_reference_used`.\n\n";
    s += "## Results per scenario\n\n";
    s += &md_table(&HEADER, &self::rows(r));
    let pr = pair_rows(sum);
    if !pr.is_empty() {
        s += "\n## DOB benefit per specimen\n\nDeviation from the bare table's PSD, dB.\n\n";
        s += &md_table(&PAIR_HEADER, &pr);
    }
    let es = &sum.estimates;
    if !es.is_empty() {
        s += "\n## What the DOB does at each specimen's frequency\n\n\
              At the PSD bin nearest each specimen's natural frequency f_n: *estimate gain/phase* is the H1 transfer \
              H = P(D, G_B·D̂)/P(D, D) from the true specimen force D (`plant.specimen_force`) to the DOB's estimate \
              (`controller.disturbance_estimate`), DOB on; *estimate error* = abs(1 − H). *abs S·M_t* is the closed \
              loop's force-to-table-acceleration sensitivity S = −P(D, a − a_bare)/P(D, D), times the table mass, without \
              and with the DOB: exact here, since the runs are linear and share the reference, so a − a_bare is caused by D \
              alone. 1 would be a free table of mass M_t. *DOB leaves* = abs(S_on/S_off). RMS D is the specimen force's RMS.\n\n";
        s += &md_table(&ESTIMATE_HEADER, &estimate_rows(es));
    }
    for n in info.narratives {
        if let Some(text) = narrative::render(n, sum, info) {
            let _ = write!(s, "\n## {}\n\n{text}", n.title);
        }
    }
    let warned: Vec<&Outcome> = r.outcomes.iter().filter(|o| !o.rec.warnings.is_empty()).collect();
    if !warned.is_empty() {
        s += "\n## FMU warnings\n\n";
        for o in warned {
            for w in &o.rec.warnings {
                let _ = writeln!(s, "- {}: {w}", o.scenario.name);
            }
        }
    }
    if !figures.is_empty() {
        s += "\n## Figures\n\n";
        for (stem, caption) in figures {
            let _ = writeln!(s, "### {caption}\n\n![{caption}]({stem}.png)\n\n(SVG: [{stem}.svg]({stem}.svg))\n");
        }
    }
    s
}
