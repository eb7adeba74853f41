//! Short pieces of the linear model without a matrix exponential.
//!
//! A Bouc–Wen specimen cuts sub-steps where u̇ or z changes sign, at lengths
//! that never recur, so they cannot use the cached discretisation. A piece
//! needs only the actions of e^{AL} and its φ-functions on a few vectors,
//! and over the sub-step of Table 1 (0.2 ms) ‖B‖₁ L ≤ 0.77 for the balanced
//! B = D⁻¹ A D. There the Taylor series converge fast, and two chains of
//! matrix-vector products give everything, at about a tenth of the cost of
//! the 14×14 exponential of [`crate::discretise::Discretisation::new`]:
//!
//! - x̃(L) = Σ_k L^k/k! x̃^(k)(0) for ẋ̃ = B x̃ + b̃_v V (the free response
//!   with the held command);
//! - w_m = ∫₀^L e^{A(L−τ)} b_f (τ/L)^m dτ = L m! φ_{m+1}(LA) b_f,
//!   φ_{m+1}(Z) = Σ_j Z^j/(j+m+1)!, m = 0..3, from one chain (LB)^j b̃_f.
//!
//! The series are cut where the next term is below 2⁻⁵⁶ of the first (the
//! remainder of e^ν with ν = ‖B‖₁ L ≤ 1 is below the next term times 1.06),
//! which is the accuracy of the scaling-and-squaring exponential.
//! Longer or stiffer pieces (ν > 1) are left to the exponential.

use crate::linalg::balance;
use crate::model::{mat_vec, LinearModel, Mat, Vec9};
use nalgebra::SVector;

/// Largest ‖B‖₁ L for which the series are used.
const MAX_NORM: f64 = 1.0;
/// Relative size of the first term left out.
const CUT: f64 = 1.0 / (1u64 << 56) as f64;

/// The model in balanced coordinates x = D x̃ (D diagonal, powers of two, so
/// the change of coordinates is exact).
#[derive(Clone, Debug)]
pub(crate) struct Balanced {
    b: Mat,
    d: Vec9,
    b_v: Vec9,
    b_f: Vec9,
    norm1: f64,
}

/// A piece of length L from x0 with the command V held, for the cubic
/// Hermite force F: x(L) = y + h00 F(0) + h10 Ḟ(0) + h01 F(L) + h11 Ḟ(L),
/// the weights as in [`crate::discretise::Discretisation`].
#[derive(Clone, Debug)]
pub(crate) struct ShortPiece {
    /// e^{AL} x0 + ∫₀^L e^{Aτ} dτ b_v V.
    pub y: Vec9,
    pub h00: Vec9,
    pub h10: Vec9,
    pub h01: Vec9,
    pub h11: Vec9,
}

impl Balanced {
    pub fn new(m: &LinearModel) -> Balanced {
        let (b, d) = balance(&m.a);
        let norm1 = b.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
        Balanced { b, d, b_v: m.b_v.component_div(&d), b_f: m.b_f.component_div(&d), norm1 }
    }

    /// ‖B‖₁, a bound of A's spectral radius.
    pub fn norm1(&self) -> f64 {
        self.norm1
    }

    /// Number of series terms after the first for a piece of length `len`, or
    /// `None` when ‖B‖₁ len > 1 (or not finite).
    fn terms(&self, len: f64) -> Option<usize> {
        chain_terms(self.norm1 * len)
    }

    /// The piece of length `len` (> 0) from `x0` with command `v`, or `None`
    /// when it is too long for the series.
    pub fn piece(&self, x0: &Vec9, v: f64, len: f64) -> Option<ShortPiece> {
        let k_max = self.terms(len)?;
        let b = |t: &Vec9| mat_vec(&self.b, t);
        let y = free_chain(b, x0.component_div(&self.d), self.b_v * v, len, k_max);
        let [h00, h10, h01, h11] = weight_chain(b, self.b_f, &self.d, len, k_max);
        Some(ShortPiece { y: y.component_mul(&self.d), h00, h10, h01, h11 })
    }
}

/// Number of series terms after the first for ν = ‖B‖₁ L, or `None` when
/// ν > 1 (or not a number).
pub(crate) fn chain_terms(nu: f64) -> Option<usize> {
    // Also refuses NaN.
    if nu.is_nan() || nu > MAX_NORM {
        return None;
    }
    let (mut k, mut term) = (0, 1.0);
    while term > CUT {
        k += 1;
        term *= nu / k as f64;
    }
    Some(k)
}

/// The free response x̃(L) = Σ_k L^k/k! x̃^(k)(0) of ẋ̃ = B x̃ + `input` from
/// `t0`, balanced coordinates, over `k_max` terms after the first; `b` is
/// the action of B: t_0 = x̃0, t_1 = L x̃'(0), t_k = (L/k) B t_(k−1).
pub(crate) fn free_chain<const D: usize>(
    b: impl Fn(&SVector<f64, D>) -> SVector<f64, D>,
    t0: SVector<f64, D>,
    input: SVector<f64, D>,
    len: f64,
    k_max: usize,
) -> SVector<f64, D> {
    let mut t = t0;
    let mut y = t;
    t = (b(&t) + input) * len;
    y += t;
    for k in 2..=k_max {
        t = b(&t) * (len / k as f64);
        y += t;
    }
    y
}

/// The Hermite weights (h00, h10, h01, h11) of a force whose balanced input
/// vector is `b_f` over a piece of length `len`, in the original
/// coordinates (`d` the balancing), from the chain (LB)^j b̃_f.
pub(crate) fn weight_chain<const D: usize>(
    b: impl Fn(&SVector<f64, D>) -> SVector<f64, D>,
    b_f: SVector<f64, D>,
    d: &SVector<f64, D>,
    len: f64,
    k_max: usize,
) -> [SVector<f64, D>; 4] {
    // w̃_m = L m! Σ_j c_(m,j) (LB)^j b̃_f with c_(m,j) = 1/(j+m+1)! · m!,
    // c_(m,0) = 1/(m+1), c_(m,j) = c_(m,j−1)/(j+m+1).
    let mut r = b_f;
    let mut c = [1.0, 0.5, 1.0 / 3.0, 0.25];
    let mut w = [r * c[0], r * c[1], r * c[2], r * c[3]];
    for j in 1..=k_max {
        r = b(&r) * len;
        for m in 0..4 {
            c[m] /= (j + m + 1) as f64;
            w[m].axpy(c[m], &r, 1.0);
        }
    }
    let [w0, w1, w2, w3] = w.map(|w| w.component_mul(d) * len);
    [w0 - w2 * 3.0 + w3 * 2.0, (w1 - w2 * 2.0 + w3) * len, w2 * 3.0 - w3 * 2.0, (w3 - w2) * len]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretise::Discretisation;

    fn model() -> LinearModel {
        LinearModel::new(&crate::PlantParams::default(), &crate::SPECIMEN_6_6HZ.specimen())
    }

    /// Largest |a − b| relative to max |b|, in balanced coordinates (where
    /// the components are of comparable size).
    fn rel(bal: &Balanced, a: &Vec9, b: &Vec9) -> f64 {
        (a - b).component_div(&bal.d).amax() / b.component_div(&bal.d).amax()
    }

    fn x0() -> Vec9 {
        let mag = [1e-5, 2e-3, 3e6, 1e-2, 0.3, 4e-6, 2e-3, 5e-3, 0.1];
        Vec9::from_fn(|i, _| if i % 2 == 0 { mag[i] } else { -mag[i] })
    }

    /// x(L) of ẋ = A x + b_v V + b_f F(τ) by classical RK4 with `n` steps.
    fn rk4(m: &LinearModel, x0: &Vec9, v: f64, f: impl Fn(f64) -> f64, len: f64, n: usize) -> Vec9 {
        let rhs = |t: f64, x: &Vec9| m.a * x + m.b_v * v + m.b_f * f(t);
        let dt = len / n as f64;
        let mut x = *x0;
        for i in 0..n {
            let t = i as f64 * dt;
            let k1 = rhs(t, &x);
            let k2 = rhs(t + dt / 2.0, &(x + k1 * (dt / 2.0)));
            let k3 = rhs(t + dt / 2.0, &(x + k2 * (dt / 2.0)));
            let k4 = rhs(t + dt, &(x + k3 * dt));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        x
    }

    /// The piece against classical RK4 with 2000 steps, from 1 ns to the
    /// whole 0.2 ms sub-step: the free response, and each Hermite weight
    /// alone as the response from rest to its basis force. (RK4's own error
    /// is below 1e-15 here: 2.8e-13 with 400 steps at 0.2 ms, fourth order.
    /// The exponential of `Discretisation::new` fails this test between
    /// about 1 µs and 10 µs, by up to 4e-11 at 4 µs, in the Hermite weights:
    /// the chain entries of its augmented matrix stay 1 while A L shrinks.)
    #[test]
    fn matches_a_fine_runge_kutta() {
        let m = model();
        let bal = Balanced::new(&m);
        let (x0, v) = (x0(), 0.7);
        let mut worst: f64 = 0.0;
        for len in [1e-9, 3.7e-8, 1e-6, 4e-6, 1.234e-5, 6.1e-5, 1.3e-4, 2e-4] {
            let p = bal.piece(&x0, v, len).expect("short enough");
            worst = worst.max(rel(&bal, &p.y, &rk4(&m, &x0, v, |_| 0.0, len, 2000)));
            // Hermite basis on s = τ/L: 1−3s²+2s³, L(s−2s²+s³), 3s²−2s³, L(s³−s²).
            type Basis<'a> = (&'a Vec9, fn(f64) -> f64, f64);
            let basis: [Basis; 4] = [
                (&p.h00, |s| 1.0 - 3.0 * s * s + 2.0 * s * s * s, 1.0),
                (&p.h10, |s| s - 2.0 * s * s + s * s * s, len),
                (&p.h01, |s| 3.0 * s * s - 2.0 * s * s * s, 1.0),
                (&p.h11, |s| s * s * s - s * s, len),
            ];
            for (w, f, scale) in basis {
                let r = rk4(&m, &Vec9::zeros(), 0.0, |t| scale * f(t / len), len, 2000);
                worst = worst.max(rel(&bal, w, &r));
            }
        }
        // Rounding of 2000 RK4 steps: about √2000 × 1e-16.
        assert!(worst < 2e-14, "largest relative difference {worst:e}");
    }

    /// The series against the exponential for pieces from 12 µs to the whole
    /// sub-step (where the exponential is accurate, see above): the same to
    /// rounding.
    #[test]
    fn matches_the_exponential() {
        let m = model();
        let bal = Balanced::new(&m);
        let (x0, v) = (x0(), 0.7);
        let mut worst: f64 = 0.0;
        for len in [1.234e-5, 6.1e-5, 1.3e-4, 1.999e-4, 2e-4] {
            let p = bal.piece(&x0, v, len).expect("short enough");
            let d = Discretisation::new(&m, len);
            let y = d.phi * x0 + d.g_v * v;
            for (a, b) in [(&p.y, &y), (&p.h00, &d.h00), (&p.h10, &d.h10), (&p.h01, &d.h01), (&p.h11, &d.h11)] {
                worst = worst.max(rel(&bal, a, b));
            }
        }
        assert!(worst < 1e-14, "largest relative difference {worst:e}");
    }

    /// Pieces with ‖B‖₁ L > 1 are refused, so the exponential takes them.
    #[test]
    fn refuses_long_pieces() {
        let bal = Balanced::new(&model());
        let limit = 1.0 / bal.norm1;
        assert!(bal.piece(&Vec9::zeros(), 0.0, 0.99 * limit).is_some());
        assert!(bal.piece(&Vec9::zeros(), 0.0, 1.01 * limit).is_none());
        assert!(bal.piece(&Vec9::zeros(), 0.0, f64::NAN).is_none());
    }
}
