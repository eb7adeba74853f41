//! Accelerometer model: a_sensor = a_true + noise + drift.

use crate::param_error::{check, ParamError, Requirement};
use crate::params::{finite, non_negative, positive};
use rand::RngCore;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Accelerometer on the table: a_sensor(t) = a_true(t) + σ·n_k + a_0 + ȧ_0·t.
///
/// n_k is a standard normal sample, held over the sample period T_s, with
/// k = ⌊t/T_s + 10⁻⁶⌋. It is a pure function of (`seed`, k), so the signal does
/// not depend on how the simulation was stepped, saved, restored or reset.
/// The 10⁻⁶ (of a sample period) makes t = k·T_s computed in floating point
/// (e.g. 3 × 0.0002 = 0.00059999…) fall in sample k.
///
/// Everything is off by default, in which case the sensor equals the true
/// acceleration exactly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Accelerometer {
    /// `noise_std` \[m/s²\]: standard deviation σ of the white noise (0 = off).
    pub noise_std: f64,
    /// `noise_sample_period` \[s\]: period T_s at which a new noise sample is
    /// drawn (default 2e-4 s, the controller's sampling period).
    pub noise_sample_period: f64,
    /// `noise_seed`: seed of the noise sequence.
    pub seed: u64,
    /// `drift_offset` \[m/s²\]: constant offset a_0.
    pub drift_offset: f64,
    /// `drift_rate` \[m/s³\]: drift rate ȧ_0, multiplied by the time t since the start.
    pub drift_rate: f64,
}

/// A silent accelerometer: no noise, no drift, a noise period of 2e-4 s.
pub const ACCELEROMETER_DEFAULT: Accelerometer =
    Accelerometer { noise_std: 0.0, noise_sample_period: 2e-4, seed: 0, drift_offset: 0.0, drift_rate: 0.0 };

impl Default for Accelerometer {
    /// [`ACCELEROMETER_DEFAULT`].
    fn default() -> Self {
        ACCELEROMETER_DEFAULT
    }
}

impl Accelerometer {
    /// Checks the parameters; the error names the FMU variable and value.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("noise_std", self.noise_std, "m/s2")?;
        positive("noise_sample_period", self.noise_sample_period, "s")?;
        finite("drift_offset", self.drift_offset, "m/s2")?;
        finite("drift_rate", self.drift_rate, "m/s3")
    }

    /// Index k of the noise sample that holds at time `t`.
    pub fn sample_index(&self, t: f64) -> i64 {
        // `as` saturates for absurd t; the noise stays well defined.
        (t / self.noise_sample_period + 1e-6).floor() as i64
    }

    /// Noise plus drift at time `t` \[m/s²\] (exactly 0 when everything is off).
    pub fn error_at(&self, t: f64) -> f64 {
        let drift = self.drift_offset + self.drift_rate * t;
        if self.noise_std == 0.0 {
            drift
        } else {
            drift + self.noise_std * standard_normal(self.seed, self.sample_index(t))
        }
    }

    /// The sensor reading at time `t` for true acceleration `a_true`.
    pub fn measure(&self, t: f64, a_true: f64) -> f64 {
        if self.noise_std == 0.0 && self.drift_offset == 0.0 && self.drift_rate == 0.0 {
            return a_true;
        }
        a_true + self.error_at(t)
    }
}

/// Standard normal sample number `k` of the sequence `seed`.
///
/// Counter-based, so O(1) for any k and independent of the order of calls:
/// a SplitMix64 generator started at the hashed pair (seed, k) feeds
/// rand_distr's ziggurat `StandardNormal` (which almost always takes one
/// 64-bit draw). About 10 ns per sample; a ChaCha8 stream per sample (the
/// other obvious choice) costs about 250 ns, more than a whole plant step.
pub fn standard_normal(seed: u64, k: i64) -> f64 {
    let key = mix64(seed ^ 0x5851_F42D_4C95_7F2D);
    // mix64 is a bijection: distinct k start at distinct, scattered states,
    // so the short streams of neighbouring samples do not overlap.
    let mut rng = SplitMix64(mix64(key.wrapping_add((k as u64).wrapping_mul(GOLDEN))));
    StandardNormal.sample(&mut rng)
}

/// 2⁶⁴ / golden ratio, the SplitMix64 increment.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective mixer.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// SplitMix64 generator.
struct SplitMix64(u64);

impl RngCore for SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        mix64(self.0)
    }
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }
    fn fill_bytes(&mut self, dst: &mut [u8]) {
        for chunk in dst.chunks_mut(8) {
            let bytes = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
    }
}

/// Load cell under the specimen: D_sensor(t) = (1 + ε)·D(t) + σ·n_k.
///
/// ε is a relative scale (calibration) error, n_k a standard normal sample
/// held over the accelerometer's `noise_sample_period` and drawn, like the
/// accelerometer's, as a pure function of (`seed`, k), from a stream of its own
/// (so equal seeds do not give correlated noises). Off by default, in which
/// case the reading equals D exactly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoadCell {
    /// `load_cell_gain_error` \[-\]: relative scale error ε (0 = exact).
    pub gain_error: f64,
    /// `load_cell_noise_std` \[N\]: standard deviation σ of the white noise (0 = off).
    pub noise_std: f64,
    /// `load_cell_seed`: seed of the noise sequence.
    pub seed: u64,
}

/// An exact load cell: no scale error, no noise.
pub const LOAD_CELL_DEFAULT: LoadCell = LoadCell { gain_error: 0.0, noise_std: 0.0, seed: 0 };

impl Default for LoadCell {
    /// [`LOAD_CELL_DEFAULT`].
    fn default() -> Self {
        LOAD_CELL_DEFAULT
    }
}

/// Separates the load cell's noise stream from the accelerometer's.
const LOAD_CELL_STREAM: u64 = 0x4C4F_4144_4345_4C4C;

impl LoadCell {
    /// Checks the parameters; the error names the FMU variable and value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let scale = Requirement::Above { bound: -1.0, why: " (a scale of 1 + it)" };
        check("load_cell_gain_error", self.gain_error, "", scale)?;
        non_negative("load_cell_noise_std", self.noise_std, "N")
    }

    /// The reading at time `t` for true base force `d`; `period` is the
    /// noise sample period \[s\].
    pub fn measure(&self, t: f64, d: f64, period: f64) -> f64 {
        let scaled = if self.gain_error == 0.0 { d } else { (1.0 + self.gain_error) * d };
        if self.noise_std == 0.0 {
            return scaled;
        }
        let k = (t / period + 1e-6).floor() as i64;
        scaled + self.noise_std * standard_normal(self.seed ^ LOAD_CELL_STREAM, k)
    }
}
