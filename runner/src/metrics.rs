//! How a run is judged (docs/metrics.md): PSD deviation in dB over 0.5–20 Hz, and the
//! time-domain NRMSE, each against the reference and against the bare table.

use crate::spectra::{welch, Psd, NPERSEG};
use serde::Serialize;

/// The band the deviation is evaluated over, Hz (the test signal's band).
pub const BAND: (f64, f64) = (0.5, 20.0);

/// The usual control tolerance for random shaker tests, dB.
pub const TOLERANCE_DB: f64 = 3.0;

/// The PSD deviation of one signal from another over [`BAND`].
#[derive(Debug, Clone, Serialize)]
pub struct Deviation {
    /// max over the band of |10 log10(P / P_ref)|, dB.
    pub max_abs_db: f64,
    /// The bin frequency where that maximum is, Hz.
    pub max_abs_at_hz: f64,
    /// The signed deviation there, dB (negative: the table falls short).
    pub max_signed_db: f64,
    /// RMS of the deviation over the band's bins, dB.
    pub rms_db: f64,
    /// Whether every bin is within ±[`TOLERANCE_DB`].
    pub within_tolerance: bool,
    /// Number of bins in the band.
    pub bins: usize,
}

/// The per-bin deviation 10 log10(P/P_ref) over [`BAND`], as (frequency, dB).
pub fn deviation_curve(p: &Psd, p_ref: &Psd) -> Vec<(f64, f64)> {
    p.bins_in(BAND.0, BAND.1).map(|k| (p.freq(k), 10.0 * (p.psd[k] / p_ref.psd[k]).log10())).collect()
}

/// Summarises [`deviation_curve`].
pub fn deviation(p: &Psd, p_ref: &Psd) -> Deviation {
    let curve = deviation_curve(p, p_ref);
    // total_cmp puts NaN (a 0/0 bin) above every number, so it is reported, not hidden.
    let (at, signed) =
        curve.iter().copied().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())).unwrap_or((f64::NAN, f64::NAN));
    let max = signed.abs();
    let rms = (curve.iter().map(|(_, d)| d * d).sum::<f64>() / curve.len().max(1) as f64).sqrt();
    Deviation {
        max_abs_db: max,
        max_abs_at_hz: at,
        max_signed_db: signed,
        rms_db: rms,
        within_tolerance: max <= TOLERANCE_DB,
        bins: curve.len(),
    }
}

/// ‖a − b‖ / ‖b‖ over the common length.
pub fn nrmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let num: f64 = a[..n].iter().zip(&b[..n]).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b[..n].iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

/// One scenario's metrics against the reference and, when there is one, the bare table.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    pub vs_reference: Deviation,
    pub nrmse_vs_reference: f64,
    pub vs_bare: Option<Deviation>,
    pub nrmse_vs_bare: Option<f64>,
    /// RMS of the table acceleration and of the reference, m/s².
    pub rms_table_acceleration: f64,
    pub rms_reference: f64,
}

/// The PSD every metric uses: Welch with `nperseg`-point segments at `fs`.
pub fn psd(x: &[f64], fs: f64, nperseg: usize) -> Psd {
    welch(x, fs, nperseg)
}

/// Segment length for a record sampled every `h` when the controller samples
/// every `ts`: the 32768 points at T_s of docs/metrics.md, i.e. the same segment duration
/// and so the same Δf ≈ 0.153 Hz whatever the communication step.
pub fn nperseg(h: f64, ts: f64) -> usize {
    ((NPERSEG as f64 * ts / h).round() as usize).max(16)
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// Metrics of the table acceleration `a_t` against the reference `a_ref` and
/// optionally the bare table's acceleration `a_bare` (same signal), each given
/// with its PSD (made once per run by the batch, for the reports too).
pub fn compute(table: (&[f64], &Psd), reference: (&[f64], &Psd), bare: Option<(&[f64], &Psd)>) -> Metrics {
    let ((a_t, p_t), (a_ref, p_ref)) = (table, reference);
    Metrics {
        vs_reference: deviation(p_t, p_ref),
        nrmse_vs_reference: nrmse(a_t, a_ref),
        vs_bare: bare.map(|(_, p_b)| deviation(p_t, p_b)),
        nrmse_vs_bare: bare.map(|(b, _)| nrmse(a_t, b)),
        rms_table_acceleration: rms(a_t),
        rms_reference: rms(a_ref),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A multisine with lines across the band, like the test signal.
    fn multisine(n: usize, fs: f64, gain: impl Fn(f64) -> f64) -> Vec<f64> {
        let lines: Vec<f64> = (1..=40).map(|i| 0.5 * i as f64).collect();
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                lines.iter().enumerate().map(|(j, &f)| gain(f) * (2.0 * PI * f * t + j as f64).sin()).sum()
            })
            .collect()
    }

    #[test]
    fn a_constant_gain_shows_as_a_flat_deviation() {
        let fs = 5000.0;
        let a_ref = multisine(100_000, fs, |_| 1.0);
        let half: Vec<f64> = a_ref.iter().map(|v| 0.5 * v).collect();
        let (p_half, p_ref) = (psd(&half, fs, NPERSEG), psd(&a_ref, fs, NPERSEG));
        let m = compute((&half, &p_half), (&a_ref, &p_ref), Some((&a_ref, &p_ref)));
        let want = 20.0 * 0.5f64.log10(); // −6.02 dB at every bin
        assert!((m.vs_reference.max_abs_db - want.abs()).abs() < 1e-9);
        assert!((m.vs_reference.rms_db - want.abs()).abs() < 1e-9);
        assert!((m.vs_reference.max_signed_db - want).abs() < 1e-9);
        assert!(!m.vs_reference.within_tolerance);
        assert!((m.nrmse_vs_reference - 0.5).abs() < 1e-12);
        assert!((m.nrmse_vs_bare.unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn identical_signals_deviate_by_zero() {
        let fs = 5000.0;
        let a = multisine(50_000, fs, |_| 1.0);
        let p = psd(&a, fs, NPERSEG);
        let m = compute((&a, &p), (&a, &p), None);
        assert_eq!(m.vs_reference.max_abs_db, 0.0);
        assert_eq!(m.nrmse_vs_reference, 0.0);
        assert!(m.vs_bare.is_none());
        assert!(m.vs_reference.within_tolerance);
        assert_eq!(m.vs_reference.bins, 128);
    }

    #[test]
    fn a_resonance_is_found_at_its_frequency() {
        // +6 dB (×2 amplitude) only at the 6.5 Hz line: the maximum is there.
        let fs = 5000.0;
        let a_ref = multisine(200_000, fs, |_| 1.0);
        let a_t = multisine(200_000, fs, |f| if (f - 6.5).abs() < 1e-9 { 2.0 } else { 1.0 });
        let d = compute((&a_t, &psd(&a_t, fs, NPERSEG)), (&a_ref, &psd(&a_ref, fs, NPERSEG)), None).vs_reference;
        assert!((d.max_abs_at_hz - 6.5).abs() < 0.1, "at {}", d.max_abs_at_hz);
        // The window spreads the line over a few bins; the bin on the line sees ≈ +6 dB.
        assert!((d.max_signed_db - 6.02).abs() < 0.3, "{}", d.max_signed_db);
        assert!(d.rms_db < 1.5);
    }

    #[test]
    fn segments_keep_their_duration_when_the_step_changes() {
        assert_eq!(nperseg(2e-4, 2e-4), NPERSEG);
        assert_eq!(nperseg(1e-3, 2e-4), 6554);
        assert_eq!(nperseg(1e-4, 2e-4), 2 * NPERSEG);
    }

    #[test]
    fn nrmse_of_a_delayed_sine() {
        // ‖sin(x) − sin(x − φ)‖/‖sin x‖ = 2 |sin(φ/2)| over whole periods.
        let n = 10_000;
        let phi = 0.1;
        let a: Vec<f64> = (0..n).map(|i| (2.0 * PI * i as f64 / 100.0 - phi).sin()).collect();
        let b: Vec<f64> = (0..n).map(|i| (2.0 * PI * i as f64 / 100.0).sin()).collect();
        assert!((nrmse(&a, &b) - 2.0 * (phi / 2.0).sin()).abs() < 1e-12);
    }
}
