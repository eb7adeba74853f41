//! The cubic-Hermite weights of a varying step, without an exponential.
//!
//! A specimen with an element (Bouc–Wen, energy damage) needs, for a step h,
//! the weights h00, h10, h01, h11 of [`crate::discretise::Discretisation`]
//! besides the free response; so does each Bouc–Wen storey of the building
//! (`building/varying.rs`), with its own force input b_f. A varying step h = h_q + s has the exponential
//! of its quantum h_q ([`crate::varying`]); the weights at h are Taylor
//! polynomials in s whose coefficients depend on h_q alone, so they are
//! computed once per quantum and a step sums them.
//!
//! The weights are combinations of w_m(L) = ∫₀^L e^{A(L−τ)} b_f (τ/L)^m dτ,
//! m = 0..3 (h00 = w0 − 3w2 + 2w3, h01 = 3w2 − 2w3, h10 = L(w1 − 2w2 + w3),
//! h11 = L(w3 − w2)). Differentiating under the integral gives
//! L w_m' = (L A − m) w_m + L b_f, so with w_m(h_q + s) = Σ c_k s^k:
//!
//! ```text
//! c_(k+1) = [h_q A c_k + A c_(k−1) − (m + k) c_k + h_q b_f δ_k0 + b_f δ_k1] / (h_q (k + 1))
//! ```
//!
//! w_m is entire in L (L m! φ_(m+1)(LA) b_f), so the coefficients fall like
//! ‖A‖^k/k!, as the series of the free response over s does
//! ([`crate::varying`]): the same number of terms, plus one for the factor L
//! of h10 and h11. The recurrence amplifies rounding by about (m + k)/h_q a
//! term, which the factor s^k (|s| ≤ h_q/256) more than undoes.

use nalgebra::SVector;

/// The weights (h00, h10, h01, h11) at h_q + s as polynomials in s, for a
/// linear system of `D` states.
#[derive(Clone, Debug)]
pub(crate) struct HermiteSeries<const D: usize> {
    /// `coef[k]`: the coefficients of s^k, in the order of the weights.
    coef: Vec<[SVector<f64, D>; 4]>,
}

impl<const D: usize> HermiteSeries<D> {
    /// The series of the weights about `l0` = h_q, to `terms` coefficients
    /// after the constant one: the `weights` (h00, h10, h01, h11) at h_q
    /// themselves, `w0` = ∫₀^h_q e^{Aτ} dτ b_f, the force's input vector
    /// `b_f` and the action of A.
    pub fn new(
        weights: [SVector<f64, D>; 4],
        w0: &SVector<f64, D>,
        l0: f64,
        b_f: &SVector<f64, D>,
        a: impl Fn(&SVector<f64, D>) -> SVector<f64, D>,
        terms: usize,
    ) -> HermiteSeries<D> {
        type V<const D: usize> = SVector<f64, D>;
        let [h00, h10, h01, h11] = weights;
        // w_m(h_q) from the weights (see the module's combinations).
        let (u10, u11) = (h10 / l0, h11 / l0);
        let w_at_l0 = [*w0, u10 + h01 + u11, h01 + u11 * 2.0, h01 + u11 * 3.0];
        // Coefficients k = 0..=terms of each w_m.
        let w: [Vec<V<D>>; 4] = std::array::from_fn(|mi| {
            let mf = mi as f64;
            let mut c = vec![w_at_l0[mi]];
            let mut a_prev = V::<D>::zeros();
            for k in 0..terms {
                let a_k = a(&c[k]);
                let mut next = a_k * l0 + a_prev - c[k] * (mf + k as f64);
                match k {
                    0 => next += b_f * l0,
                    1 => next += b_f,
                    _ => {}
                }
                c.push(next / (l0 * (k + 1) as f64));
                a_prev = a_k;
            }
            c
        });
        // h10 and h11 carry a factor L = h_q + s: coefficient k is
        // h_q p_k + p_(k−1).
        let times_l = |p: &dyn Fn(usize) -> V<D>, k: usize| {
            if k == 0 {
                p(0) * l0
            } else {
                p(k) * l0 + p(k - 1)
            }
        };
        let p10 = |k: usize| w[1][k] - w[2][k] * 2.0 + w[3][k];
        let p11 = |k: usize| w[3][k] - w[2][k];
        let higher = (1..=terms).map(|k| {
            [w[0][k] - w[2][k] * 3.0 + w[3][k] * 2.0, times_l(&p10, k), w[2][k] * 3.0 - w[3][k] * 2.0, times_l(&p11, k)]
        });
        HermiteSeries { coef: std::iter::once([h00, h10, h01, h11]).chain(higher).collect() }
    }

    /// Coefficients held after the constant one.
    pub fn terms(&self) -> usize {
        self.coef.len() - 1
    }

    /// The weights (h00, h10, h01, h11) at h_q + `s`, summed by Horner over
    /// `terms` coefficients after the constant one (at most [`Self::terms`]).
    pub fn at(&self, s: f64, terms: usize) -> [SVector<f64, D>; 4] {
        let mut acc = self.coef[terms];
        for k in (0..terms).rev() {
            let c = &self.coef[k];
            for (a, c) in acc.iter_mut().zip(c) {
                *a = c + *a * s;
            }
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretise::Discretisation;
    use crate::model::{mat_vec, LinearModel};
    use crate::varying::quantized;

    /// The weights at h = h_q + s from the series equal those of the
    /// exponential of h itself, for s up to half a quantum either way, to
    /// that exponential's accuracy. Over [0.12, 0.2] ms the exponentials of
    /// neighbouring steps agree to 5e-13 in every weight; below 0.116 ms
    /// their h10 and h11 (differences of the w_m) disagree by up to 7e-11,
    /// which the plant's tests see through the state instead (substep.rs).
    #[test]
    fn the_series_gives_the_weights_of_the_exponential() {
        let six = crate::SPECIMEN_6_6HZ;
        let specimen =
            crate::Specimen::BoucWen { m_b: six.m_b, k_b: six.k_b, c_b: six.c_b, law: crate::BOUC_WEN_DEFAULT };
        let m = LinearModel::new(&crate::PlantParams::default(), &specimen);
        let mut worst: f64 = 0.0;
        for k in 0..100 {
            let h = 1.2e-4 + 0.8e-4 * k as f64 / 99.0 * 0.999;
            let hq = quantized(h, crate::varying::QUANT_BITS);
            let dq = Discretisation::new(&m, hq);
            let weights = [dq.h00, dq.h10, dq.h01, dq.h11];
            let series = HermiteSeries::new(weights, &dq.g_f, hq, &m.b_f, |y| mat_vec(&m.a, y), 10);
            let got = series.at(h - hq, 10);
            let d = Discretisation::new(&m, h);
            for (g, want) in got.iter().zip([d.h00, d.h10, d.h01, d.h11]) {
                worst = worst.max((g - want).amax() / want.amax());
            }
        }
        assert!(worst < 1e-12, "worst relative difference {worst:e}");
    }
}
