//! The analysis of a batch, made once: the DOB off/on pairs and what the DOB
//! does at each specimen's frequency (from whole-record cross-spectra).
//! `report` and `plots` only format it; the per-run PSDs and metrics are made
//! once in `batch`.

use crate::batch::{pairs, Outcome, Pair, Results};
use crate::fmu::Fmu;
use crate::metrics::psd;
use crate::scenario::{Specimen, M_B};
use crate::spectra::csd;

/// Everything the reports and figures show beyond each run's own metrics.
pub struct Summary<'a> {
    pub pairs: Vec<Pair<'a>>,
    pub estimates: Vec<Estimate<'a>>,
}

impl<'a> Summary<'a> {
    /// Analyses `r`; `plant` gives the table mass M_t the sensitivities are scaled by.
    pub fn new(r: &'a Results, plant: &Fmu) -> Summary<'a> {
        let pairs = pairs(r);
        let estimates = estimates(r, &pairs, plant);
        Summary { pairs, estimates }
    }

    /// The pair of group `group`, with its estimate when it has one.
    pub fn group(&self, group: &str) -> (Option<&Pair<'a>>, Option<&Estimate<'a>>) {
        (self.pairs.iter().find(|p| p.group == group), self.estimates.iter().find(|e| e.group == group))
    }
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// What the DOB does at a specimen's natural frequency f_n, measured from the runs.
///
/// The plant and the controller are linear and every run sees the same
/// reference, so a specimen run differs from the bare run only through the
/// specimen force D: a − a_bare = −S·D, where S is the closed loop's
/// force-to-table-acceleration sensitivity. S = −P(D, a − a_bare)/P(D, D)
/// (Welch cross-spectra) is therefore exact, with and without the DOB.
pub struct Estimate<'a> {
    pub group: &'a str,
    /// The specimen's fixed-base natural frequency sqrt(K_b/M_b)/2π, Hz.
    pub f_n: f64,
    /// The PSD bin nearest f_n, Hz.
    pub bin_hz: f64,
    /// H1 = P(D, G_B·D̂)/P(D, D) at that bin (DOB on): gain and phase (degrees).
    pub gain: f64,
    pub phase_deg: f64,
    /// |1 − H|: the fraction of D the estimate misses.
    pub estimate_error: f64,
    /// |S|·M_t without and with the DOB: the force's effect on the table
    /// relative to a free table of mass M_t.
    pub sensitivity_off: f64,
    pub sensitivity_on: f64,
    /// RMS specimen force without and with the DOB, N.
    pub force_rms_off: f64,
    pub force_rms_on: f64,
}

impl Estimate<'_> {
    /// |S_on/S_off|: the fraction of the force's effect the DOB leaves.
    pub fn left(&self) -> f64 {
        self.sensitivity_on / self.sensitivity_off
    }
}

fn m_t(plant: &Fmu) -> f64 {
    match plant.start_value("M_t") {
        Ok(crate::fmu::Value::Real(m)) => m,
        _ => f64::NAN,
    }
}

/// [`Estimate`] for every pair whose specimen has one natural frequency.
fn estimates<'a>(r: &'a Results, pairs: &[Pair<'a>], plant: &Fmu) -> Vec<Estimate<'a>> {
    let fs = 1.0 / r.h;
    let n = r.steps;
    let at = |bin: usize, x: &[f64], y: &[f64]| -> rustfft::num_complex::Complex<f64> {
        let (_, pxy) = csd(x, y, fs, r.nperseg);
        pxy[bin] / psd(x, fs, r.nperseg).psd[bin]
    };
    let sensitivity = |o: &Outcome, bin: usize| -> Option<f64> {
        let bare = &r.outcomes[o.baseline?];
        let d = &o.rec.column("plant.specimen_force")?[..n];
        let diff: Vec<f64> = o.a_table.iter().zip(&bare.a_table).map(|(a, b)| a - b).collect();
        Some(at(bin, d, &diff).norm() * m_t(plant))
    };
    pairs
        .iter()
        .filter_map(|p| {
            let Some(Specimen::Table1(_, k, _)) = p.on.scenario.specimen else { return None };
            let f_n = (k / M_B).sqrt() / (2.0 * std::f64::consts::PI);
            let df = p.on.psd_table.df;
            let bin = ((f_n / df).round() as usize).min(p.on.psd_table.psd.len() - 1);
            let d_on = &p.on.rec.column("plant.specimen_force")?[..n];
            let h = at(bin, d_on, &p.on.rec.column("controller.disturbance_estimate")?[..n]);
            Some(Estimate {
                group: p.group,
                f_n,
                bin_hz: bin as f64 * df,
                gain: h.norm(),
                phase_deg: h.arg().to_degrees(),
                estimate_error: (rustfft::num_complex::Complex::new(1.0, 0.0) - h).norm(),
                sensitivity_off: sensitivity(p.off, bin)?,
                sensitivity_on: sensitivity(p.on, bin)?,
                force_rms_off: rms(&p.off.rec.column("plant.specimen_force")?[..n]),
                force_rms_on: rms(d_on),
            })
        })
        .collect()
}
