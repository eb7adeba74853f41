//! `paper --compensators`: the PSD deviation of each specimen from the bare
//! table under no compensation, the paper's DOB and each extra compensator,
//! each against the bare table under the same controller (cf. the paper's
//! Fig. 8, which shows the DOB alone), with the ±0.5 dB band the extra
//! compensators aim for.

use super::{err, fig_deviation, Line, Panel, OFF, ON, SIZE};
use crate::batch::{Outcome, Results, COMPENSATOR_SUFFIX, EXTRA_COMPENSATORS};
use crate::metrics::deviation_curve;
use crate::summary::Summary;
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// The band the compensators beyond the paper are held to, dB.
const COMPENSATOR_BAND_DB: f64 = 0.5;
/// Colours of `dob_corrected` and `load_cell`, after `OFF` (none) and `ON` (dob).
const EXTRA: [RGBColor; 2] = [RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

/// Writes `fig-compensators` when the batch has compensator copies; returns its (stem, caption).
pub(super) fn write(dir: &Path, r: &Results, sum: &Summary) -> Result<Vec<(String, String)>> {
    let base_of = |o: &'_ Outcome| o.baseline.map(|i| &r.outcomes[i]);
    let mut panels = Vec::new();
    for p in &sum.pairs {
        if p.group.contains(COMPENSATOR_SUFFIX) {
            continue;
        }
        let vs_bare = |o: &Outcome| base_of(o).map(|b| deviation_curve(&o.psd_table, &b.psd_table));
        let mut lines: Vec<Line> = Vec::new();
        for (o, col, w, name) in [(p.off, OFF, 4, "none"), (p.on, ON, 3, "dob (the paper's)")] {
            if let Some(d) = vs_bare(o) {
                lines.push((d, col, w, name));
            }
        }
        // dob_corrected wide under load_cell, so both show where they coincide.
        for ((c, col), w) in EXTRA_COMPENSATORS.iter().zip(EXTRA).zip([4, 2]) {
            let group = format!("{}{COMPENSATOR_SUFFIX}{c}", p.group);
            let copy = r.outcomes.iter().find(|o| o.scenario.group == group && o.resolved.dob);
            if let Some(d) = copy.and_then(vs_bare) {
                lines.push((d, col, w, c));
            }
        }
        if lines.len() > 2 {
            let title = p.off.scenario.specimen.map_or(p.group.to_owned(), |s| s.title());
            panels.push(Panel { title, lines });
        }
    }
    if panels.is_empty() {
        return Ok(Vec::new());
    }
    let stem = "fig-compensators";
    render!(dir, stem, |root| fig_deviation(
        &root,
        "PSD deviation from the bare table under the same compensator",
        &panels,
        COMPENSATOR_BAND_DB
    ))?;
    Ok(vec![(
        stem.into(),
        "Each specimen under no compensation, the paper's DOB, dob_corrected and load_cell, each against the bare \
         table under the same controller, with the ±0.5 dB band (cf. paper Fig. 8)"
            .into(),
    )])
}
