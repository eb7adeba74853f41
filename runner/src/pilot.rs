//! The low-level pilot: before a full-amplitude run, drive every scenario at a
//! small fraction of the reference for a few seconds and refuse the run if the
//! valve command or the specimen force grows in 30–1000 Hz.
//!
//! A compensator that cancels the specimen's force well can feed energy into a
//! specimen mode far above the test band; such a mode grows slowly (a few
//! tenths per second). The loop is linear, so the growth rate does not depend
//! on the amplitude: the pilot sees it at 1 % as at 100 %, without the forces.
//! Growth is the slope of ln|X(f)| of the band-passed signal's short-time
//! spectra, fitted from the end of the reference's ramp-in to the end of the
//! pilot, at every frequency of the band.

use crate::batch::{self, Batch, Results};
use crate::scenario::{Assignment, Side};
use anyhow::{bail, Result};
use rustfft::{num_complex::Complex, FftPlanner};

/// Band watched for growing oscillation \[Hz\].
pub const BAND_HZ: (f64, f64) = (30.0, 1000.0);
/// Growth rate above which the run is refused \[1/s\]. A stable loop's band
/// content is stationary once the ramp-in is over (measured: |rate| < 0.05/s
/// for the paper's specimens); an unstable 50 Hz mode grows at about 0.5/s.
pub const GROWTH_LIMIT: f64 = 0.2;
/// Smallest coefficient of determination of a bin's ln|X| line for its slope
/// to count as growth.
const MIN_R2: f64 = 0.9;
/// Signals watched, by recorded column.
const WATCHED: [&str; 2] = ["controller.valve_command", "plant.specimen_force"];
/// ShakingTable.fmu's default `valve_command_max` \[V\], where the servo amplifier saturates.
const VALVE_LIMIT_DEFAULT: f64 = 10.0;
/// Length of the record before saturation in which an early saturation's growth is fitted \[s\].
const EARLY_FIT_S: f64 = 0.5;

/// A growing oscillation the pilot found.
#[derive(Debug, Clone, PartialEq)]
pub struct Growth {
    pub signal: String,
    /// Growth rate of the band's RMS \[1/s\].
    pub rate: f64,
    /// Frequency of its largest component \[Hz\].
    pub frequency: f64,
    /// The compensator the scenario ran with.
    pub compensator: String,
}

/// Tustin biquad `(b2 s² + b1 s + b0)/(s² + (ω/Q) s + ω²)`, prewarped at ω,
/// run over `x` in place (direct form I, from rest).
fn biquad(x: &mut [f64], num: [f64; 3], w: f64, q: f64, fs: f64) {
    let k = w / (w / (2.0 * fs)).tan();
    let (a0, a1, a2) = (k * k + k * w / q + w * w, 2.0 * (w * w - k * k), k * k - k * w / q + w * w);
    let [b2, b1, b0] = num;
    let (n0, n1, n2) = (b2 * k * k + b1 * k + b0, 2.0 * (b0 - b2 * k * k), b2 * k * k - b1 * k + b0);
    let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
    for v in x.iter_mut() {
        let y = (n0 * *v + n1 * x1 + n2 * x2 - a1 * y1 - a2 * y2) / a0;
        (x2, x1, y2, y1) = (x1, *v, y1, y);
        *v = y;
    }
}

/// `x` through an 8th-order Butterworth high-pass at the band's lower edge
/// (20 Hz test content attenuated 1.5e-3) and a 2nd-order low-pass at its upper edge.
/// Causal, so the fit sees no edge ringing of the record's ends.
pub fn band_pass(x: &[f64], fs: f64) -> Vec<f64> {
    let mut y = x.to_vec();
    let wh = 2.0 * std::f64::consts::PI * BAND_HZ.0;
    for k in 1..=4 {
        let q = 1.0 / (2.0 * ((2 * k - 1) as f64 * std::f64::consts::PI / 16.0).cos());
        biquad(&mut y, [1.0, 0.0, 0.0], wh, q, fs);
    }
    let wl = 2.0 * std::f64::consts::PI * BAND_HZ.1;
    biquad(&mut y, [0.0, 0.0, wl * wl], wl, std::f64::consts::FRAC_1_SQRT_2, fs);
    y
}

/// Fastest growth rate \[1/s\] among the band's frequencies in `x` (sampled at
/// `fs`), fitted from `t0` on, and its frequency \[Hz\].
///
/// Short-time spectra (1 s Hann frames, hop 0.5 s) of the band-passed signal;
/// for each bin, the slope of ln|X| over the frames. A growing mode stands out
/// even while it is far below the stationary content of the test signal that
/// leaks into the band. Bins below 1e-6 of the largest are left out (rounding).
pub fn growth(x: &[f64], fs: f64, t0: f64) -> Option<(f64, f64)> {
    let y = band_pass(x, fs);
    let len = fs as usize; // 1 s frames: 1 Hz bins
    let hop = len / 2;
    let first = (t0 * fs) as usize;
    let window: Vec<f64> =
        (0..len).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / len as f64).cos()).collect();
    let fft = FftPlanner::new().plan_fft_forward(len);
    let mut frames: Vec<(f64, Vec<f64>)> = vec![];
    let mut i = first;
    while i + len <= y.len() {
        let mut spec: Vec<Complex<f64>> = (0..len).map(|j| Complex::new(y[i + j] * window[j], 0.0)).collect();
        fft.process(&mut spec);
        frames.push(((i + len / 2) as f64 / fs, spec[..=len / 2].iter().map(|c| c.norm()).collect()));
        i += hop;
    }
    if frames.len() < 4 {
        return None;
    }
    let df = fs / len as f64;
    let biggest = frames.iter().flat_map(|f| f.1.iter().copied()).fold(0.0, f64::max);
    let m = frames.len() as f64;
    let tm = frames.iter().map(|f| f.0).sum::<f64>() / m;
    let sxx: f64 = frames.iter().map(|f| (f.0 - tm).powi(2)).sum();
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=len / 2 {
        let f = k as f64 * df;
        if f < BAND_HZ.0 || f > BAND_HZ.1 || frames.last().unwrap().1[k] < 1e-6 * biggest {
            continue;
        }
        let ys: Vec<f64> = frames.iter().map(|fr| fr.1[k].max(1e-300).ln()).collect();
        let ym = ys.iter().sum::<f64>() / m;
        let rate = frames.iter().zip(&ys).map(|(fr, y)| (fr.0 - tm) * (y - ym)).sum::<f64>() / sxx;
        // Exponential growth is a straight line in ln|X|; a fluctuating bin is not.
        let syy: f64 = ys.iter().map(|y| (y - ym).powi(2)).sum();
        let r2 = if syy > 0.0 { rate * rate * sxx / syy } else { 0.0 };
        if r2 < MIN_R2 {
            continue;
        }
        if best.is_none_or(|b| rate > b.0) {
            best = Some((rate, f));
        }
    }
    best
}

/// A pilot's valve command reaching the valve's limit: at a small fraction of
/// the reference a stable loop stays far below it (the full test signal needs
/// about 2.5 V of 10 V), so it means an oscillation so fast that it saturated
/// before the fit window of [`growth`] began (found: a 50 Hz storey under
/// `dob_corrected`, about 10 1/s). Returns the growth rate \[1/s\] of the
/// band-passed command's RMS in 50 ms blocks over the last [`EARLY_FIT_S`]
/// before saturation, and its frequency from the zero crossings of the last
/// 0.2 s \[Hz\].
pub fn early_saturation(v: &[f64], fs: f64, limit: f64) -> Option<(f64, f64)> {
    let n_sat = v.iter().position(|x| !(x.abs() < limit))?;
    let y = band_pass(&v[..n_sat], fs);
    let block = (0.05 * fs) as usize;
    let start = n_sat.saturating_sub((EARLY_FIT_S * fs) as usize);
    let pts: Vec<(f64, f64)> = (start..n_sat.saturating_sub(block - 1))
        .step_by(block)
        .map(|i| {
            let ms = y[i..i + block].iter().map(|x| x * x).sum::<f64>() / block as f64;
            ((i + block / 2) as f64 / fs, 0.5 * ms.max(1e-300).ln())
        })
        .collect();
    let rate = if pts.len() >= 3 {
        let m = pts.len() as f64;
        let (tm, lm) = (pts.iter().map(|p| p.0).sum::<f64>() / m, pts.iter().map(|p| p.1).sum::<f64>() / m);
        let sxy: f64 = pts.iter().map(|p| (p.0 - tm) * (p.1 - lm)).sum();
        sxy / pts.iter().map(|p| (p.0 - tm).powi(2)).sum::<f64>()
    } else {
        f64::NAN
    };
    let tail = &y[n_sat.saturating_sub((0.2 * fs) as usize)..];
    let crossings = tail.windows(2).filter(|w| (w[0] < 0.0) != (w[1] < 0.0)).count();
    Some((rate, crossings as f64 / (2.0 * tail.len() as f64 / fs)))
}

/// Growing oscillations in each scenario of a pilot's results.
pub fn findings(r: &Results, t0: f64) -> Vec<(String, Growth)> {
    let fs = 1.0 / r.h;
    let mut out = vec![];
    for o in &r.outcomes {
        let compensator = if !o.resolved.dob {
            "none (dob_enabled = false)".to_owned()
        } else {
            o.resolved
                .applied
                .iter()
                .rev()
                .find_map(|a| a.strip_prefix("controller.compensator = "))
                .unwrap_or("dob")
                .to_owned()
        };
        let limit = o
            .resolved
            .applied
            .iter()
            .rev()
            .find_map(|a| a.strip_prefix("plant.valve_command_max = ")?.split(' ').next()?.parse::<f64>().ok())
            .unwrap_or(VALVE_LIMIT_DEFAULT);
        let early = o.rec.column(WATCHED[0]).and_then(|v| early_saturation(v, fs, limit));
        if let Some((rate, frequency)) = early {
            let signal = format!("{} reaches the valve limit {limit} V and", WATCHED[0]);
            out.push((o.scenario.name.clone(), Growth { signal, rate, frequency, compensator: compensator.clone() }));
            continue;
        }
        for name in WATCHED {
            let Some(x) = o.rec.column(name) else { continue };
            if let Some((rate, frequency)) = growth(x, fs, t0) {
                if rate > GROWTH_LIMIT {
                    let g = Growth { signal: name.into(), rate, frequency, compensator: compensator.clone() };
                    out.push((o.scenario.name.clone(), g));
                }
            }
        }
    }
    out
}

/// Runs the pilot for the scenarios of `b` at `amplitude` (fraction of the
/// reference) for `seconds`; `Err` names each growing oscillation. `Ok(Some)`
/// is a warning for the caller to print once the full run has been accepted
/// (a run too short for a pilot).
pub fn check(b: &Batch, amplitude: f64, seconds: f64) -> Result<Option<String>> {
    if !(amplitude > 0.0 && amplitude <= 1.0) {
        bail!("--pilot-amplitude {amplitude} must be in (0, 1]");
    }
    let mut settings = b.settings.clone();
    // The full run's signal, only scaled and cut short: the ramp-in stays, the
    // ramp-out is not reached.
    let full = settings.duration;
    let ramp = 2.0f64.min(full / 4.0);
    // Never into the ramp-out: a signal fading out is not a steady level, and
    // a nonlinear specimen's harmonics then change in ways that read as growth.
    let seconds = seconds.min(full - ramp);
    settings.duration = seconds;
    let c = |n: &str, v: String| Assignment::new(Side::Controller, n, v);
    let rms = b
        .settings
        .sets
        .iter()
        .rev()
        .find(|a| a.side == Side::Controller && a.name == "reference_rms")
        .map_or(Ok(1.0), |a| a.value.parse::<f64>())
        .map_err(|e| anyhow::anyhow!("controller.reference_rms: {e}"))?;
    settings.sets.push(c("reference_duration", format!("{full:?}")));
    settings.sets.push(c("reference_ramp", format!("{ramp:?}")));
    settings.sets.push(c("reference_rms", format!("{:?}", rms * amplitude)));
    let reference = b.reference.clone().map(|mut r| {
        r.accel.iter_mut().for_each(|a| *a *= amplitude);
        r
    });
    let pilot = Batch {
        settings,
        reference,
        scenarios: b.scenarios.clone(),
        baselines: crate::batch::Baselines::None,
        out_dir: b.out_dir.join("pilot"),
        write_csv: false,
        ..*b
    };
    let t0 = ramp + 0.5;
    if seconds < t0 + 2.5 {
        return Ok(Some(format!(
            "the pilot needs at least {} s before the signal's ramp-out (ramp-in, then four 1 s frames); \
             this run gives {seconds} s, so no pilot was run",
            t0 + 2.5
        )));
    }
    let r = batch::run(&pilot)?;
    let found = findings(&r, t0);
    if found.is_empty() {
        eprintln!(
            "shaketable: pilot at {:.3} % amplitude for {seconds} s: no growing oscillation in {}–{} Hz",
            100.0 * amplitude,
            BAND_HZ.0,
            BAND_HZ.1
        );
        return Ok(None);
    }
    let lines: Vec<String> = found
        .iter()
        .map(|(s, g)| {
            format!(
                "scenario {s}: {} grows at {:.2} 1/s at {:.1} Hz (compensator {})",
                g.signal, g.rate, g.frequency, g.compensator
            )
        })
        .collect();
    bail!(
        "the low-level pilot ({:.3} % amplitude, {seconds} s) found growing oscillation; the full-amplitude run is refused:\n  {}\n(--no-pilot skips this check)",
        100.0 * amplitude,
        lines.join("\n  ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn early_saturation_measures_the_growth_it_cuts_short() {
        // 1 mV at 50 Hz growing at 10 1/s reaches 10 V at t = ln(1e4)/10 = 0.92 s.
        // The 50 ms block RMS of e^{σt} sin(ωt) is exactly exponential in t but
        // for the ripple of 2.5 cycles per block (a few %), so the fitted rate is
        // within 5 %; 0.2 s of zero crossings is 10 cycles ± one crossing, 50 ± 2.5 Hz.
        let fs = 5000.0;
        let v: Vec<f64> = (0..10000)
            .map(|i| {
                let t = i as f64 / fs;
                1e-3 * (10.0 * t).exp() * (2.0 * std::f64::consts::PI * 50.0 * t).sin()
            })
            .collect();
        let (rate, hz) = early_saturation(&v, fs, 10.0).unwrap();
        assert!((rate - 10.0).abs() < 0.5, "rate {rate}");
        assert!((hz - 50.0).abs() <= 2.5, "frequency {hz}");
        // A pilot that stays below the limit (here 0.03 V of 20 Hz) is not flagged.
        let calm: Vec<f64> = (0..40000).map(|i| 0.03 * (0.025 * i as f64).sin()).collect();
        assert_eq!(early_saturation(&calm, fs, 10.0), None);
    }
}
