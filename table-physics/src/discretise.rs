//! Exact discretisation of the linear model over a step h, and its cache.
//!
//! One matrix exponential of a 14×14 augmented matrix (Van Loan's trick) gives
//! Φ = e^{Ah}, the valve-command input vector, and the weights
//! w_m = ∫₀ʰ e^{A(h−τ)} b_f (τ/h)^m dτ, m = 0..3, with which a force input that
//! is a cubic polynomial over the step is integrated exactly. They are combined
//! into the Hermite weights used by the degrading specimen (see `plant`).

use crate::linalg::expm;
use crate::model::{LinearModel, Mat, Vec9, N};
use nalgebra::SMatrix;

/// Size of the augmented matrix: states, the held command, 4 polynomial states.
const NA: usize = N + 5;

/// Everything needed to advance the model exactly over one step `h`.
#[derive(Clone, Debug)]
pub(crate) struct Discretisation {
    /// Step size this was computed for \[s\].
    pub h: f64,
    /// e^{Ah}.
    pub phi: Mat,
    /// ∫₀ʰ e^{Aτ} dτ b_v: response to the held valve command.
    pub g_v: Vec9,
    /// ∫₀ʰ e^{Aτ} dτ b_f: response to a held extra force (w_0).
    pub g_f: Vec9,
    /// Cubic-Hermite weights of the extra force F(τ) on \[0, h\]:
    /// x(h) = Φx + g_v V + h00·F(0) + h10·F'(0) + h01·F(h) + h11·F'(h).
    pub h00: Vec9,
    /// See `h00` (multiplies F'(0); includes the factor h).
    pub h10: Vec9,
    /// See `h00` (multiplies F(h)).
    pub h01: Vec9,
    /// See `h00` (multiplies F'(h); includes the factor h).
    pub h11: Vec9,
}

impl Discretisation {
    /// Computes the discretisation of `m` for step `h` (> 0).
    pub fn new(m: &LinearModel, h: f64) -> Discretisation {
        // z' = Ah z + h b_v η + h b_f ξ3 with ξ3' = ξ2, ξ2' = ξ1, ξ1' = ξ0
        // (derivatives w.r.t. s = τ/h), so starting from ξ_j = 1 the force
        // input is s^(3−j)/(3−j)!.
        let mut aug = SMatrix::<f64, NA, NA>::zeros();
        aug.fixed_view_mut::<N, N>(0, 0).copy_from(&(m.a * h));
        aug.fixed_view_mut::<N, 1>(0, N).copy_from(&(m.b_v * h));
        aug.fixed_view_mut::<N, 1>(0, N + 4).copy_from(&(m.b_f * h));
        aug[(N + 4, N + 3)] = 1.0;
        aug[(N + 3, N + 2)] = 1.0;
        aug[(N + 2, N + 1)] = 1.0;
        let e = expm(&aug);
        let col = |j: usize| -> Vec9 { e.fixed_view::<N, 1>(0, j).into_owned() };
        // w_m = m! × column of ξ_(3−m).
        let w0 = col(N + 4);
        let w1 = col(N + 3);
        let w2 = col(N + 2) * 2.0;
        let w3 = col(N + 1) * 6.0;
        Discretisation {
            h,
            phi: e.fixed_view::<N, N>(0, 0).into_owned(),
            g_v: col(N),
            g_f: w0,
            // Hermite basis on s ∈ [0,1]: 1−3s²+2s³, s−2s²+s³, 3s²−2s³, s³−s².
            h00: w0 - w2 * 3.0 + w3 * 2.0,
            h10: (w1 - w2 * 2.0 + w3) * h,
            h01: w2 * 3.0 - w3 * 2.0,
            h11: (w3 - w2) * h,
        }
    }
}

/// Low mantissa bits dropped from h to find its canonical step: masters that
/// compute h as a difference of times produce jitter of a few ulps, and all
/// those steps share one matrix exponential, computed at the canonical h,
/// with a first-order correction for the rest (at most 2⁻³¹ h; the neglected
/// second-order term is below (2⁻³¹·h·|λ|_max)² ≈ 10⁻¹⁸ relative; see
/// [`crate::cache`]). The canonical h depends on h alone, never on what the
/// cache held, so a restored or deserialized plant continues bit for bit.
const DROPPED_BITS: u32 = 22;

/// h rounded to the nearest value with its low [`DROPPED_BITS`] mantissa bits clear.
pub(crate) fn canonical(h: f64) -> f64 {
    let half = 1u64 << (DROPPED_BITS - 1);
    f64::from_bits(((h.to_bits() + half) >> DROPPED_BITS) << DROPPED_BITS)
}
