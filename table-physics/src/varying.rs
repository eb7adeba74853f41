//! Steps whose size changes from one to the next (a variable-step master).
//!
//! The exact entries of [`crate::cache`] serve a step size that recurs; a
//! step size seen once would cost a fresh matrix exponential (about 10 µs).
//! Here a step h is split as h = h_q + dh, where h_q is h rounded to the
//! nearest value with [`QUANT_BITS`] mantissa bits (so a few hundred h_q
//! cover any range of steps, each exponentiated once) and |dh| ≤ 2⁻⁸ h. The
//! state goes over h_q exactly, then over dh (forward or back) by the Taylor
//! series of the held-input flow, ẋ = A x + b_v V + b_f F:
//!
//! ```text
//! x(h) = x1 + Σ_{k≥1} dh^k/k! A^(k−1) w,   w = A x1 + b_v V + b_f F,   x1 = x(h_q)
//! ```
//!
//! summed by Horner, with A applied through its 21 possible nonzeros only
//! ([`crate::model::flow`]). The series converges like ν^k/k! with
//! ν = ‖B‖₁ |dh| ≤ 0.0019 at 0.2 ms (B the balanced A, whose 1-norm bounds
//! A's spectral radius). It stops at the fewest k with ν^k/k! ≤ 2⁻⁴⁰: the
//! first term dropped is then below 2⁻⁴⁰/(k+1) of dh·w, and dh·w is at most
//! about dh/h ≤ 2⁻⁸ of the step's change, so the cut errs by less than 2⁻⁵⁰
//! of that change, under the exponential's own rounding (1.4e-15 of the
//! state in the test below, the same with the cut at 2⁻⁵⁶; a cut at 2⁻³²
//! shows, 7.6e-14). That is at most four terms (3.9 on average for steps
//! uniform in [0.1, 0.2] ms).
//! A binade's 128 quanta cost 128 exponentials once (about 1.3 ms).

use crate::discretise::Discretisation;
use crate::hermite_series::HermiteSeries;
use crate::model::{fits_pattern, flow, mat_vec, mat_vec_in_order, LinearModel, Vec9, N};
use nalgebra::SVector;
use std::sync::{Arc, OnceLock};

/// Mantissa bits kept in the plant's h_q (the building keeps fewer: its
/// quanta are a hundred times larger).
pub(crate) const QUANT_BITS: u32 = 7;
/// Series terms allowed before the exact exponential of h is used instead.
const MAX_TERMS: usize = 24;
/// Bound on ν^k/k! for the last term kept (see the module's text).
const CUT: f64 = 1.0 / (1u64 << 40) as f64;
/// Binades of h kept (each up to 128 entries of 800 bytes, 3 kB with the
/// Hermite series of a specimen with an element); emptied when full.
const MAX_BINADES: usize = 16;

/// h rounded to the nearest value with `bits` mantissa bits (ties up; a
/// carry moves it to the next binade's first slot).
pub(crate) fn quantized(h: f64, bits: u32) -> f64 {
    let low = 52 - bits;
    f64::from_bits(((h.to_bits() + (1u64 << (low - 1))) >> low) << low)
}

/// What is held per quantized step h_q, by binade (exponent bits) and the
/// `BITS` mantissa bits, so a look-up is a short scan and an index.
/// At most `MAX` binades are held; a new one past them empties the table
/// (what an entry holds depends on h_q alone, so emptying changes no bits).
/// A clone shares the binades, entries made later included: an FMU state
/// costs a pointer per binade instead of a copy of every quantum (up to
/// megabytes).
#[derive(Debug)]
pub(crate) struct Quanta<T, const MAX: usize, const BITS: u32> {
    binades: Vec<(u64, Arc<[OnceLock<T>]>)>,
    /// The binade of the last look-up, tried first.
    last: usize,
}

impl<T, const MAX: usize, const BITS: u32> Clone for Quanta<T, MAX, BITS> {
    fn clone(&self) -> Self {
        Quanta { binades: self.binades.clone(), last: self.last }
    }
}

impl<T, const MAX: usize, const BITS: u32> Default for Quanta<T, MAX, BITS> {
    fn default() -> Self {
        Quanta { binades: Vec::new(), last: 0 }
    }
}

impl<T, const MAX: usize, const BITS: u32> Quanta<T, MAX, BITS> {
    /// The slot of the quantized step `hq` (empty when not yet made).
    #[inline]
    pub fn slot(&mut self, hq: f64) -> &OnceLock<T> {
        let (binade, slot) = (hq.to_bits() >> 52, ((hq.to_bits() >> (52 - BITS)) & ((1 << BITS) - 1)) as usize);
        let last = self.binades.get(self.last).filter(|(k, _)| *k == binade).map(|_| self.last);
        let b = match last.or_else(|| self.binades.iter().position(|(k, _)| *k == binade)) {
            Some(b) => b,
            None => {
                if self.binades.len() >= MAX {
                    self.binades.clear();
                }
                self.binades.push((binade, (0..1 << BITS).map(|_| OnceLock::new()).collect()));
                self.binades.len() - 1
            }
        };
        self.last = b;
        &self.binades[b].1[slot]
    }

    /// The entries held.
    #[cfg(test)]
    pub fn entries(&self) -> usize {
        self.binades.iter().map(|(_, e)| e.iter().filter(|q| q.get().is_some()).count()).sum()
    }
}

/// The exponentials at quantized steps, and A's nonzeros.
#[derive(Clone, Debug, Default)]
pub(crate) struct Varying {
    /// The quanta held.
    quanta: Quanta<Quantum, MAX_BINADES, QUANT_BITS>,
    /// A's nonzeros fit [`crate::model::flow`]'s pattern (checked once).
    sparse: Option<bool>,
}

/// The discretisation at a quantized step h_q, Hermite weights included
/// (the degrading specimen's force needs them), and for a specimen with an
/// element the weights' series about h_q.
#[derive(Debug)]
struct Quantum {
    d: Discretisation,
    /// Made at the first step that asks for it (`None`: the series cannot
    /// serve this quantum).
    hermite: OnceLock<Option<HermiteSeries<N>>>,
}

/// A step h split as h_q + dh: the exact discretisation at h_q, dh, and how
/// many terms the series over dh needs.
pub(crate) struct Split<'a> {
    pub d: &'a Discretisation,
    pub dh: f64,
    pub terms: usize,
    /// The Hermite weights' series about h_q, when asked for and the step
    /// is short enough for it.
    hermite: Option<&'a HermiteSeries<N>>,
    /// A's nonzeros fit [`flow`]'s pattern.
    sparse: bool,
}

impl Split<'_> {
    /// A y, through A's nonzeros where they fit the pattern. Inlined into
    /// the series' loop: a call returns its vector through memory, and the
    /// next term's packed loads of it wait on the scalar stores (a varying
    /// plant step took 124 ns with the call, 111 ns without).
    #[inline(always)]
    pub fn a(&self, m: &LinearModel, y: &Vec9) -> Vec9 {
        if self.sparse {
            flow(&m.a, y)
        } else {
            mat_vec_in_order(&m.a, y)
        }
    }

    /// The Hermite weights (h00, h10, h01, h11) at h, when the split holds
    /// their series: one term more than the free response's series, for the
    /// factor L of h10 and h11.
    pub fn hermite(&self) -> Option<[Vec9; 4]> {
        let series = self.hermite?;
        (self.terms < series.terms()).then(|| series.at(self.dh, self.terms + 1))
    }
}

impl Varying {
    /// The split of `h`; `norm1` bounds the spectral radius of the flow the
    /// series will follow. `None` when dh is too long for the series (a step
    /// far above the 0.2 ms internal step). `hermite`: the split carries the
    /// series of the Hermite weights too.
    #[inline]
    pub fn split(&mut self, m: &LinearModel, norm1: f64, h: f64, hermite: bool) -> Option<Split<'_>> {
        let hq = quantized(h, QUANT_BITS);
        let dh = h - hq;
        let terms = terms(norm1 * dh.abs())?;
        let sparse = *self.sparse.get_or_insert_with(|| fits_pattern(&m.a));
        let q =
            self.quanta.slot(hq).get_or_init(|| Quantum { d: Discretisation::new(m, hq), hermite: OnceLock::new() });
        let series = || {
            let d = &q.d;
            series_terms(norm1, hq, QUANT_BITS).map(|k| {
                let weights = [d.h00, d.h10, d.h01, d.h11];
                HermiteSeries::new(weights, &d.g_f, d.h, &m.b_f, |y| mat_vec(&m.a, y), k)
            })
        };
        let hermite = if hermite { q.hermite.get_or_init(series).as_ref() } else { None };
        Some(Split { d: &q.d, dh, terms, hermite, sparse })
    }

    /// The exponentials held.
    #[cfg(test)]
    pub fn entries(&self) -> usize {
        self.quanta.entries()
    }

    /// The state after a step `h` from `x` with the command `v` and the extra
    /// force `f` held; `norm1` is ‖B‖₁ of the balanced model. `None` when dh
    /// is too long for the series.
    pub fn step(&mut self, m: &LinearModel, norm1: f64, h: f64, x: &Vec9, v: f64, f: f64) -> Option<Vec9> {
        let s = self.split(m, norm1, h, false)?;
        let e = s.d;
        // Without an extra force (every specimen but an external one) its
        // terms are left out: adding zeros would change nothing but the cost.
        let mut x1 = mat_vec_in_order(&e.phi, x) + e.g_v * v;
        if f != 0.0 {
            x1.axpy(f, &e.g_f, 1.0);
        }
        if s.dh == 0.0 {
            return Some(x1);
        }
        let rate = |y: &Vec9| {
            let mut r = s.a(m, y) + m.b_v * v;
            if f != 0.0 {
                r.axpy(f, &m.b_f, 1.0);
            }
            r
        };
        Some(extend(&x1, s.dh, s.terms, |y| s.a(m, y), rate))
    }
}

/// `x1` carried over `dh` along ẏ = rate(y), whose linear part is `a`:
/// x1 + Σ_{k≥1} dh^k/k! a^(k−1)(rate(x1)), summed by Horner over `terms` terms.
#[inline(always)]
pub(crate) fn extend<const D: usize>(
    x1: &SVector<f64, D>,
    dh: f64,
    terms: usize,
    a: impl Fn(&SVector<f64, D>) -> SVector<f64, D>,
    rate: impl Fn(&SVector<f64, D>) -> SVector<f64, D>,
) -> SVector<f64, D> {
    let w = rate(x1);
    let mut y = w;
    for k in (2..=terms).rev() {
        y = w + a(&y) * (dh / k as f64);
    }
    x1 + y * dh
}

/// Coefficients of the Hermite weights' series about a quantum `hq`
/// ([`HermiteSeries`]): enough terms for any dh of it (at most half a
/// quantum of `bits` mantissa bits, 2^-(bits+1) h_q), and one for the
/// factor L; `norm1` bounds
/// the spectral radius of A.
pub(crate) fn series_terms(norm1: f64, hq: f64, bits: u32) -> Option<usize> {
    terms(norm1 * hq / f64::from(1u32 << (bits + 1))).map(|k| k + 2)
}

/// Terms of the series for ν = ‖B‖₁ dh, or `None` past [`MAX_TERMS`]: the
/// fewest k with ν^k/k! ≤ [`CUT`], from the largest ν each k serves.
#[inline]
pub(crate) fn terms(nu: f64) -> Option<usize> {
    static MOST: std::sync::OnceLock<[f64; MAX_TERMS + 1]> = std::sync::OnceLock::new();
    let most = MOST.get_or_init(|| {
        let mut factorial = 1.0;
        std::array::from_fn(|k| {
            factorial *= k.max(1) as f64;
            if k == 0 {
                0.0
            } else {
                (CUT * factorial).powf(1.0 / k as f64)
            }
        })
    });
    if nu.is_nan() || nu < 0.0 {
        return None;
    }
    (1..=MAX_TERMS).find(|&k| nu <= most[k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LinearModel;

    /// A step of h by the split equals the exponential of h itself to
    /// rounding: 1.4e-15 measured, the exponential's own rounding; the
    /// series cut at 2⁻³² instead of 2⁻⁴⁰ would differ by 7.6e-14.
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
        assert!(worst < 1e-14, "worst relative difference {worst:e}");
        let entries = v.entries();
        assert!(entries <= 2 << QUANT_BITS, "{entries} entries for steps in two binades");
    }

    /// A clone (what an FMU state holds) shares the quanta instead of
    /// copying them, and sees the entries made after it.
    #[test]
    fn a_clone_shares_the_quanta() {
        let m = LinearModel::new(&crate::PlantParams::default(), &crate::SPECIMEN_6_6HZ.specimen());
        let norm1 = crate::taylor::Balanced::new(&m).norm1();
        let x = Vec9::from_fn(|i, _| 1e-3 * (i as f64 + 1.0));
        let mut v = Varying::default();
        let first = v.step(&m, norm1, 1.5e-4, &x, 0.3, 0.0).expect("short step");
        let mut copy = v.clone();
        assert!(Arc::ptr_eq(&v.quanta.binades[0].1, &copy.quanta.binades[0].1));
        v.step(&m, norm1, 1.7e-4, &x, 0.3, 0.0).expect("short step");
        assert_eq!((v.entries(), copy.entries()), (2, 2));
        assert_eq!(copy.step(&m, norm1, 1.5e-4, &x, 0.3, 0.0), Some(first));
    }

    /// Every specimen's A fits the pattern of the sparse product, which then
    /// equals the dense one to rounding (they sum in different orders).
    #[test]
    fn the_sparse_flow_is_the_dense_product() {
        let six = crate::SPECIMEN_6_6HZ;
        let specimens = [
            crate::Specimen::None,
            crate::Specimen::External,
            six.specimen(),
            crate::DEGRADING_SCENARIO,
            crate::Specimen::BoucWen { m_b: six.m_b, k_b: six.k_b, c_b: six.c_b, law: crate::BOUC_WEN_DEFAULT },
            crate::Specimen::EnergyDegrading {
                m_b: six.m_b,
                k_b: six.k_b,
                c_b: six.c_b,
                damage: crate::ENERGY_DAMAGE_DEFAULT,
            },
        ];
        let x: Vec9 = Vec9::from_fn(|i, _| (-1.0f64).powi(i as i32) * 1e-3 * (i as f64 + 1.0));
        for s in specimens {
            let m = LinearModel::new(&crate::PlantParams::default(), &s);
            assert!(fits_pattern(&m.a), "{s:?}");
            let (sparse, dense) = (flow(&m.a, &x), mat_vec(&m.a, &x));
            for i in 0..N {
                let scale: f64 = (0..N).map(|j| (m.a[(i, j)] * x[j]).abs()).sum();
                assert!((sparse[i] - dense[i]).abs() <= 4.0 * f64::EPSILON * scale, "{s:?} row {i}");
            }
        }
    }

    /// `terms` is the fewest k with ν^k/k! ≤ CUT (to the rounding of the
    /// k-th root that sets each bound), over the range the steps need.
    #[test]
    fn terms_are_the_fewest_that_reach_the_cut() {
        let term = |nu: f64, k: usize| (1..=k).fold(1.0, |t, j| t * nu / j as f64);
        for e in 0..400 {
            let nu = 1e-9 * 1.05f64.powi(e);
            match terms(nu) {
                Some(k) => {
                    assert!(term(nu, k) <= CUT * (1.0 + 1e-12), "ν = {nu:e}: {k} terms are too few");
                    assert!(
                        k == 1 || term(nu, k - 1) > CUT * (1.0 - 1e-12),
                        "ν = {nu:e}: {k} terms are more than needed"
                    );
                }
                None => assert!(term(nu, MAX_TERMS) > CUT * (1.0 - 1e-12), "ν = {nu:e} refused"),
            }
        }
        assert_eq!((terms(f64::NAN), terms(-1e-3), terms(f64::INFINITY)), (None, None, None));
    }

    /// The nearest quantum is within half a quantum, 2^-(QUANT_BITS+1) of h.
    #[test]
    fn quantized_steps_are_the_nearest() {
        for h in [1e-4, 1.2e-4, 1.99e-4, 2e-4, 2.4414e-4] {
            let q = quantized(h, QUANT_BITS);
            let half = h / f64::from(1u32 << (QUANT_BITS + 1));
            assert!((h - q).abs() <= half, "{h:e} -> {q:e}");
            assert_eq!(quantized(q, QUANT_BITS), q);
        }
    }
}
