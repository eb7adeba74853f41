//! The built-in reference signal (docs/test-signal.md, paper Fig. 4): a random-phase multisine.
//!
//! ```text
//! N = round(duration/Ts) samples, sample k at t = k·Ts, period T_p = N·Ts
//! lines at f_k = k/T_p for every k with f_low ≤ f_k ≤ f_high
//! one-sided PSD (shape):  (f/f1)²  on [f_low, f1],  1 on [f1, f2],  (f2/f)⁸ on [f2, f_high],  0 outside
//! x(t_n) = Σ_k A_k cos(2π k n/N + φ_k),  A_k ∝ √PSD(f_k),  φ_k uniform in [0, 2π)
//! ```
//!
//! then scaled so that the RMS over the whole record is `rms`, and multiplied
//! by raised-cosine ramps `½(1 − cos(π t/ramp))` at the start and
//! `½(1 − cos(π (T_p − t)/ramp))` at the end. The ramps bring the signal to
//! exactly 0 at t = 0 and t = T_p, so the reference is continuous when it is
//! 0 after the record (see [`sample_or_zero`]). The RMS is that of the
//! unramped record, as docs/test-signal.md orders it.
//!
//! Using `T_p = N·Ts` (equal to `duration` when it is a multiple of Ts) makes
//! the record exactly periodic before the ramps, so the synthesis by one
//! inverse DFT is exact.
//!
//! **Determinism.** The same parameters give bit-identical samples on every
//! machine: the phases come from `rand_chacha::ChaCha20Rng::seed_from_u64`
//! (ChaCha20 is specified bit-exactly, and rand_core fixes seed_from_u64 as a
//! value-stable PCG32 expansion); each draw `x: u64` becomes `φ = 2π·(x >> 11)·2⁻⁵³`
//! (exact conversion); cos/sin come from the pure-Rust `libm` crate, the
//! PSD shape uses only `×`, `÷` (no `powf`), and the DFT is this crate's
//! own deterministic [`crate::fft`]. Line k always takes the k-th draw
//! (k = 1, 2, …), so moving a band edge does not change the other lines' phases.
//!
//! **Seed.** An FMU `Integer` is an `i32`; the seed is taken as `i32` and
//! mapped to the generator's `u64` by its two's-complement bit pattern,
//! `seed as u32 as u64` (so 1 → 1, −1 → 4294967295). Default seed: 1.

use crate::complex::Complex;
use crate::fft::inverse_dft;
use crate::param_error::{ParamError, Rule};
use crate::params::{non_negative, positive};
use core::f64::consts::{PI, TAU};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};

/// Largest record accepted (samples): 4000 s at 5 kHz, ~640 MB of working memory.
pub const MAX_SAMPLES: usize = 20_000_000;

/// Parameters of the built-in multisine.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignalParams {
    /// Random seed (FMU `Integer`), mapped to u64 as `seed as u32 as u64`. Default 1.
    pub seed: i32,
    /// RMS of the unramped record \[m/s²\]. Default 1.0.
    pub rms: f64,
    /// Record length \[s\]; N = round(duration/Ts) samples. Default 40.
    pub duration: f64,
    /// Lowest line \[Hz\] (PSD zero below). Default 0.5.
    pub f_low: f64,
    /// End of the (f/f1)² rise \[Hz\]. Default 2.
    pub f1: f64,
    /// Start of the (f2/f)⁸ fall \[Hz\]. Default 15.
    pub f2: f64,
    /// Highest line \[Hz\] (PSD zero above). Default 20.
    pub f_high: f64,
    /// Length of each raised-cosine ramp \[s\]. Default 2.
    pub ramp: f64,
    /// Sampling period \[s\]. Default 2e-4 (5 kHz).
    pub ts: f64,
}

/// The test signal of docs/test-signal.md.
pub const SIGNAL_DEFAULT: SignalParams = SignalParams {
    seed: 1,
    rms: 1.0,
    duration: 40.0,
    f_low: 0.5,
    f1: 2.0,
    f2: 15.0,
    f_high: 20.0,
    ramp: 2.0,
    ts: 2e-4,
};

impl Default for SignalParams {
    /// [`SIGNAL_DEFAULT`].
    fn default() -> Self {
        SIGNAL_DEFAULT
    }
}

impl SignalParams {
    /// Check the parameters; `Err` names the parameter and its value.
    ///
    /// Requires finite values, `Ts > 0`, `duration > 2·ramp`, `ramp ≥ 0`,
    /// `rms ≥ 0`, `0 < f_low < f1 ≤ f2 < f_high ≤ 1/(2 Ts)`, at least one line
    /// k/(N Ts) in [f_low, f_high], and at most [`MAX_SAMPLES`] samples.
    pub fn validate(&self) -> Result<(), ParamError> {
        let p = self;
        for (name, v, unit) in [
            ("reference_rms", p.rms, "m/s²"),
            ("reference_duration", p.duration, "s"),
            ("reference_f_low", p.f_low, "Hz"),
            ("reference_f1", p.f1, "Hz"),
            ("reference_f2", p.f2, "Hz"),
            ("reference_f_high", p.f_high, "Hz"),
            ("reference_ramp", p.ramp, "s"),
            ("Ts", p.ts, "s"),
        ] {
            if !v.is_finite() {
                return Err(ParamError::new(name, v, unit, Rule::Finite));
            }
        }
        positive("Ts", p.ts, "s")?;
        non_negative("reference_rms", p.rms, "m/s²")?;
        non_negative("reference_ramp", p.ramp, "s")?;
        if p.duration <= 2.0 * p.ramp {
            let rule = Rule::Above { what: "2·reference_ramp", value: 2.0 * p.ramp };
            return Err(ParamError::new("reference_duration", p.duration, "s", rule));
        }
        let n = p.duration / p.ts;
        if n.round() > MAX_SAMPLES as f64 {
            let rule = Rule::TooManySamples { samples: n.round(), ts: p.ts, max: MAX_SAMPLES };
            return Err(ParamError::new("reference_duration", p.duration, "s", rule));
        }
        positive("reference_f_low", p.f_low, "Hz")?;
        let order = |lo: (&'static str, f64), hi: (&'static str, f64), strict: bool| -> Result<(), ParamError> {
            if lo.1 < hi.1 || (!strict && lo.1 == hi.1) {
                Ok(())
            } else {
                let (other, value, unit) = (hi.0, hi.1, "Hz");
                let rule =
                    if strict { Rule::Below { other, value, unit } } else { Rule::AtMostOf { other, value, unit } };
                Err(ParamError::new(lo.0, lo.1, "Hz", rule))
            }
        };
        order(("reference_f_low", p.f_low), ("reference_f1", p.f1), true)?;
        order(("reference_f1", p.f1), ("reference_f2", p.f2), false)?;
        order(("reference_f2", p.f2), ("reference_f_high", p.f_high), true)?;
        let nyquist = 0.5 / p.ts;
        if p.f_high > nyquist {
            return Err(ParamError::new("reference_f_high", p.f_high, "Hz", Rule::AtMostNyquist { nyquist }));
        }
        let (lo, hi) = self.line_range();
        if lo > hi {
            let rule = Rule::NoLines { spacing: 1.0 / self.period(), f_low: p.f_low, f_high: p.f_high };
            return Err(ParamError::new("reference_duration", p.duration, "s", rule));
        }
        Ok(())
    }

    /// Number of samples N = round(duration/Ts).
    pub fn n_samples(&self) -> usize {
        (self.duration / self.ts).round() as usize
    }

    /// Period of the multisine `T_p = N·Ts` \[s\]; the line spacing is 1/T_p.
    pub fn period(&self) -> f64 {
        self.n_samples() as f64 * self.ts
    }

    /// First and last line index k (frequency k/T_p) in [f_low, f_high].
    /// Edges are matched with a 1e-12 relative tolerance, so that e.g. the
    /// 0.5 Hz line of a 40 s record is kept despite 2e-4 not being exact in
    /// binary. Empty when `first > last`.
    pub fn line_range(&self) -> (usize, usize) {
        let tp = self.period();
        let lo = libm::ceil(self.f_low * tp * (1.0 - 1e-12)).max(1.0) as usize;
        let hi = (libm::floor(self.f_high * tp * (1.0 + 1e-12)) as usize).min(self.n_samples() / 2);
        (lo, hi)
    }

    /// Relative line amplitude √PSD(f) of the trapezoid (1 on the plateau):
    /// `f/f1` below f1, 1 between f1 and f2, `(f2/f)⁴` above f2; 0 outside
    /// [f_low, f_high] (with the tolerance of [`Self::line_range`]).
    pub fn relative_amplitude(&self, f: f64) -> f64 {
        if f < self.f_low * (1.0 - 1e-12) || f > self.f_high * (1.0 + 1e-12) {
            0.0
        } else if f < self.f1 {
            f / self.f1
        } else if f <= self.f2 {
            1.0
        } else {
            let r = self.f2 / f;
            let r2 = r * r;
            r2 * r2
        }
    }

    /// Raised-cosine ramp weight of sample k (1 between the ramps).
    pub fn ramp_weight(&self, k: usize) -> f64 {
        if self.ramp <= 0.0 {
            return 1.0;
        }
        let half_cos = |tau: f64| if tau < self.ramp { 0.5 * (1.0 - libm::cos(PI * tau / self.ramp)) } else { 1.0 };
        let n = self.n_samples();
        half_cos(k as f64 * self.ts) * half_cos(n.saturating_sub(k) as f64 * self.ts)
    }
}

/// The generator's u64 seed for an FMU seed: its two's-complement bits.
pub fn seed_to_u64(seed: i32) -> u64 {
    seed as u32 as u64
}

/// The phase φ_k of every line k = 1..=k_max, in order of k (index 0 is line 1).
pub fn line_phases(seed: i32, k_max: usize) -> Vec<f64> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed_to_u64(seed));
    (0..k_max).map(|_| TAU * ((rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64))).collect()
}

/// The multisine scaled to `rms`, **before** the ramps (length N).
pub fn generate_unramped(p: &SignalParams) -> Result<Vec<f64>, String> {
    p.validate()?;
    let n = p.n_samples();
    let (lo, hi) = p.line_range();
    let tp = p.period();
    let phases = line_phases(p.seed, hi);
    let mut spectrum = vec![Complex::ZERO; n];
    for k in lo..=hi {
        let amp = p.relative_amplitude(k as f64 / tp);
        spectrum[k] = Complex::cis(phases[k - 1]).scale(amp);
    }
    let mut x: Vec<f64> = inverse_dft(&spectrum).into_iter().map(|c| c.re).collect();
    let raw_rms = (compensated_sum(x.iter().map(|v| v * v)) / n as f64).sqrt();
    if raw_rms <= 0.0 {
        return Err("the multisine has no energy (no line in [f_low, f_high])".to_string());
    }
    let scale = p.rms / raw_rms;
    for v in &mut x {
        *v *= scale;
    }
    Ok(x)
}

/// The built-in reference: N = round(duration/Ts) samples, sample k at t = k·Ts.
pub fn generate(p: &SignalParams) -> Result<Vec<f64>, String> {
    let mut x = generate_unramped(p)?;
    for (k, v) in x.iter_mut().enumerate() {
        *v *= p.ramp_weight(k);
    }
    Ok(x)
}

/// `samples[k]`, or 0 after the record (and for an empty record).
pub fn sample_or_zero(samples: &[f64], k: usize) -> f64 {
    samples.get(k).copied().unwrap_or(0.0)
}

/// Neumaier-compensated sum: the RMS is then exact to ~1 ulp, whatever N.
pub fn compensated_sum(values: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for v in values {
        let t = s + v;
        c += if s.abs() >= v.abs() { (s - t) + v } else { (v - t) + s };
        s = t;
    }
    s + c
}
