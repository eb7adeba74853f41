//! Steps whose size changes from one to the next (a variable-step master).
//!
//! The exact entries of [`crate::cache`] serve a step size that recurs; a
//! step size seen once would cost a fresh matrix exponential (about 10 µs).
//! Here a step h is split as h = h_q + dh, where h_q keeps the top
//! [`QUANT_BITS`] bits of h's mantissa (so a few hundred h_q cover any
//! range of steps, each exponentiated once) and 0 ≤ dh < 2⁻⁶ h. The state
//! goes over h_q exactly, then over dh by the Taylor series of the held-input
//! flow, ẋ = A x + b_v V + b_f F:
//!
//! ```text
//! x(h) = x1 + Σ_{k≥1} dh^k/k! A^(k−1) w,   w = A x1 + b_v V + b_f F,   x1 = x(h_q)
//! ```
//!
//! summed by Horner until the next term is below 2⁻⁵⁶ of the first, with A
//! applied through its nonzeros only. The series converges like ν^k/k!
//! with ν = ‖B‖₁ dh ≤ 0.012 at 0.2 ms (B the balanced A, whose 1-norm
//! bounds A's spectral radius), so six terms reach rounding.

use crate::discretise::Discretisation;
use crate::model::{mat_vec, LinearModel, Mat, Vec9, N};

/// Mantissa bits kept in h_q.
const QUANT_BITS: u32 = 6;
/// Series terms allowed before the exact exponential of h is used instead.
const MAX_TERMS: usize = 24;
/// Relative size of the last term kept.
const CUT: f64 = 1.0 / (1u64 << 56) as f64;
/// Binades of h kept (each up to 64 entries of 800 bytes); emptied when full.
const MAX_BINADES: usize = 16;

/// h with all but its top [`QUANT_BITS`] mantissa bits cleared (≤ h).
pub(crate) fn quantized(h: f64) -> f64 {
    f64::from_bits(h.to_bits() & !((1u64 << (52 - QUANT_BITS)) - 1))
}

/// The exact weights at one h_q.
#[derive(Clone, Debug)]
struct Entry {
    phi: Mat,
    g_v: Vec9,
    g_f: Vec9,
}

/// The exponentials at quantized steps, by binade (exponent bits) and the
/// 6 mantissa bits, so a look-up is a short scan and an index; and A's
/// nonzeros.
#[derive(Clone, Debug, Default)]
pub(crate) struct Varying {
    binades: Vec<(u64, Vec<Option<Entry>>)>,
    nonzeros: Vec<(usize, usize, f64)>,
}

impl Varying {
    /// The state after a step `h` from `x` with the command `v` and the extra
    /// force `f` held; `norm1` is ‖B‖₁ of the balanced model. `None` when dh
    /// is too long for the series (a step far above the 0.2 ms internal step).
    pub fn step(&mut self, m: &LinearModel, norm1: f64, h: f64, x: &Vec9, v: f64, f: f64) -> Option<Vec9> {
        let hq = quantized(h);
        let dh = h - hq;
        let terms = terms(norm1 * dh)?;
        let (binade, slot) = (hq.to_bits() >> 52, ((hq.to_bits() >> (52 - QUANT_BITS)) & 63) as usize);
        let b = match self.binades.iter().position(|(k, _)| *k == binade) {
            Some(b) => b,
            None => {
                if self.binades.len() >= MAX_BINADES {
                    self.binades.clear();
                }
                self.binades.push((binade, vec![None; 1 << QUANT_BITS]));
                self.binades.len() - 1
            }
        };
        let e = self.binades[b].1[slot].get_or_insert_with(|| {
            let d = Discretisation::new(m, hq);
            Entry { phi: d.phi, g_v: d.g_v, g_f: d.g_f }
        });
        let x1 = mat_vec(&e.phi, x) + e.g_v * v + e.g_f * f;
        if dh == 0.0 {
            return Some(x1);
        }
        if self.nonzeros.is_empty() {
            self.nonzeros = (0..N)
                .flat_map(|i| (0..N).map(move |j| (i, j)))
                .filter(|&(i, j)| m.a[(i, j)] != 0.0)
                .map(|(i, j)| (i, j, m.a[(i, j)]))
                .collect();
        }
        let a = |y: &Vec9| mat_vec(&m.a, y);
        let w = a(&x1) + m.b_v * v + m.b_f * f;
        let mut y = w;
        for k in (2..=terms).rev() {
            y = w + a(&y) * (dh / k as f64);
        }
        Some(x1 + y * dh)
    }
}

/// Terms of the series for ν = ‖B‖₁ dh, or `None` past [`MAX_TERMS`].
fn terms(nu: f64) -> Option<usize> {
    if !(nu.is_finite() && nu >= 0.0) {
        return None;
    }
    let (mut k, mut term) = (1, nu);
    while term > CUT {
        k += 1;
        term *= nu / k as f64;
        if k > MAX_TERMS {
            return None;
        }
    }
    Some(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LinearModel;

    /// A step of h by the split equals the exponential of h itself to
    /// rounding: the series is cut at 2⁻⁵⁶ of its first term, and the
    /// exponential's own rounding is about 1e-14 relative (see cache.rs).
    #[test]
    fn a_split_step_is_the_exact_step() {
        let m = LinearModel::new(&crate::PlantParams::default(), &crate::SPECIMEN_6_6HZ.specimen());
        let norm1 = crate::taylor::Balanced::new(&m).norm1();
        let x: Vec9 = Vec9::from_fn(|i, _| 1e-3 * (i as f64 + 1.0));
        let mut v = Varying::default();
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let h = 1e-4 * (1.0 + k as f64 / 199.0 * 0.987654321);
            let got = v.step(&m, norm1, h, &x, 0.3, 50.0).expect("short step");
            let d = Discretisation::new(&m, h);
            let want = mat_vec(&d.phi, &x) + d.g_v * 0.3 + d.g_f * 50.0;
            for i in 0..N {
                let scale = want[i].abs().max(x[i].abs()).max(1e-300);
                worst = worst.max((got[i] - want[i]).abs() / scale);
            }
        }
        assert!(worst < 1e-13, "worst relative difference {worst:e}");
        let entries: usize = v.binades.iter().map(|(_, e)| e.iter().flatten().count()).sum();
        assert!(entries <= 128, "{entries} entries for steps in two binades");
    }

    #[test]
    fn quantized_steps_keep_six_bits() {
        let h = 2e-4;
        let q = quantized(h);
        assert!(q <= h && h - q < h / 64.0, "{q:e}");
        assert_eq!(quantized(q), q);
    }
}
