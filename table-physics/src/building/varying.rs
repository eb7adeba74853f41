//! The building's sub-steps whose length differs from the last one's (a
//! variable-step master), as the plant's ([`crate::varying`]).
//!
//! A sub-step h is split as h = h_q + dh, h_q = h rounded to 6 mantissa
//! bits, |dh| ≤ 2⁻⁷ h. Each h_q has its own exact discretisation (the
//! augmented exponential of [`Disc::new`], up to 61×61), made once; the
//! free response goes over h_q exactly and then over dh by the Taylor
//! series of the flow with the table acceleration held,
//!
//! ```text
//! X(h) = X1 + Σ_{k≥1} dh^k/k! A^(k−1) (A X1 + b_a Ÿ_t),   X1 = Φ(h_q) X0 + g_a(h_q) Ÿ_t,
//! ```
//!
//! and each hysteretic storey's Hermite weights at h are their Taylor
//! polynomials in dh about h_q ([`HermiteSeries`], coefficients once per
//! quantum). The projections on the storeys' kinematics are taken from
//! the step's weights h01, h11 (kin is linear in them): two products with
//! A's nonzeros per storey, against the sixty coefficients a term their
//! own series would sum. The series converge like ν^k/k!, ν = ‖B‖₁ |dh|
//! (B the balanced A), and are cut at rounding. Pieces cut from such a
//! sub-step (at sign changes) take the Taylor chains of `short.rs`.
//!
//! Memory: a quantum holds its [`Disc`] (14.6 kB) and, with hysteretic
//! storeys, 4 weights × (terms + 1) coefficients of 160 bytes per storey
//! (ten Bouc–Wen 6.6 Hz storeys: 7 coefficients, 45 kB). Steps in
//! [0.1, 0.2] ms fill two binades, at most 128 quanta (7.6 MB for that
//! building, 1.9 MB for a linear one); at most [`MAX_BINADES`] are held.

use super::disc::{Disc, Ends};
use super::step::{BVec, BuildingModel, BuildingPiece, EndsOf, M, NS};
use crate::hermite_series::HermiteSeries;
use crate::varying::{extend, quantized, series_terms, terms, Quanta};
use std::sync::OnceLock;

/// Binades of h kept (each up to 64 quanta); emptied when full.
const MAX_BINADES: usize = 4;
/// Mantissa bits kept in h_q: one fewer than the plant's, whose quanta are
/// a hundred times smaller (the series then needs about a fifth of a term
/// more, against half the memory).
const QUANT_BITS: u32 = 6;

/// The quanta of one building.
#[derive(Clone, Debug, Default)]
pub(crate) struct Varying {
    quanta: Quanta<Quantum, MAX_BINADES, QUANT_BITS>,
}

/// The exact discretisation at a quantized step h_q and, for a building
/// with hysteretic storeys, their weights' series about h_q (in the order
/// of [`BuildingModel::active`]).
#[derive(Debug)]
struct Quantum {
    d: Disc,
    /// Made at the first step that asks for it (`None`: the series cannot
    /// serve this quantum).
    series: OnceLock<Option<Vec<HermiteSeries<NS>>>>,
}

/// The piece from its free response `y` and each storey's weights
/// (h00, h10, h01, h11): their start forces added, the end weights and
/// their projections on the storeys' kinematics.
pub(super) fn assemble(
    m: &BuildingModel,
    mut y: BVec,
    acc: f64,
    f0: &[f64; M],
    fd0: &[f64; M],
    weights: impl Iterator<Item = (usize, [BVec; 4])>,
) -> BuildingPiece {
    let mut ends = Box::<Ends>::default();
    for (j, [h00, h10, h01, h11]) in weights {
        y.axpy(f0[j], &h00, 1.0);
        y.axpy(fd0[j], &h10, 1.0);
        ends.p01[j] = m.kin(&h01, &(m.flow(&h01) + m.b_f[j]));
        ends.p11[j] = m.kin(&h11, &m.flow(&h11));
        (ends.h01[j], ends.h11[j]) = (h01, h11);
    }
    let base = m.kin(&y, &(m.flow(&y) + m.b_a * acc));
    BuildingPiece { ends: EndsOf::Own(ends), dh: 0.0, y, base }
}

impl Varying {
    /// The quantum of `h`, its dh and the terms the series over dh needs;
    /// `None` when dh is too long for the series (a step far above the
    /// 0.2 ms internal step). `series`: the quantum holds the weights'
    /// series too (`None` when they cannot serve it).
    fn split(&mut self, m: &BuildingModel, h: f64, series: bool) -> Option<(&Quantum, f64, usize)> {
        let hq = quantized(h, QUANT_BITS);
        let dh = h - hq;
        let k = terms(m.norm1 * dh.abs())?;
        let q = self.quanta.slot(hq).get_or_init(|| Quantum { d: Disc::new(m, hq), series: OnceLock::new() });
        let make = || {
            let d = &q.d;
            let e = &d.ends;
            let most = series_terms(m.norm1, hq, QUANT_BITS)?;
            // w0 = h00 + h01 (the Hermite basis sums to 1).
            let of = |j: usize| {
                let w = [d.h00[j], d.h10[j], e.h01[j], e.h11[j]];
                HermiteSeries::new(w, &(d.h00[j] + e.h01[j]), hq, &m.b_f[j], |y| m.flow(y), most)
            };
            Some(m.active().map(of).collect())
        };
        let serves = !series || q.series.get_or_init(make).as_ref().is_some_and(|s| s.iter().all(|s| k < s.terms()));
        serves.then_some((q, dh, k))
    }

    /// The state after a linear building's sub-step `h` from `u` with the
    /// table acceleration `acc` held, or `None` when dh is too long.
    pub fn linear_step(&mut self, m: &BuildingModel, h: f64, u: &BVec, acc: f64) -> Option<BVec> {
        let (q, dh, k) = self.split(m, h, false)?;
        let u1 = q.d.phi * u + q.d.g_a * acc;
        if dh == 0.0 {
            return Some(u1);
        }
        Some(extend(&u1, dh, k, |y| m.flow(y), |y| m.flow(y) + m.b_a * acc))
    }

    /// The piece of a whole sub-step `h` from `u0` with the storeys'
    /// forces `f0` and rates `fd0` at its start (the weights at h itself,
    /// so no residual), or `None` when the series cannot serve it.
    pub fn piece(
        &mut self,
        m: &BuildingModel,
        h: f64,
        u0: &BVec,
        acc: f64,
        f0: &[f64; M],
        fd0: &[f64; M],
    ) -> Option<BuildingPiece> {
        let (q, dh, k) = self.split(m, h, true)?;
        let d = &q.d;
        let mut y = d.phi * u0 + d.g_a * acc;
        if dh != 0.0 {
            y = extend(&y, dh, k, |y| m.flow(y), |y| m.flow(y) + m.b_a * acc);
        }
        // One term more than the free response's, for the factor L of h10, h11.
        let weights = m.active().zip(q.series.get().into_iter().flatten().flatten()).map(|(j, s)| (j, s.at(dh, k + 1)));
        Some(assemble(m, y, acc, f0, fd0, weights))
    }

    /// The exponentials held.
    #[cfg(test)]
    pub fn entries(&self) -> usize {
        self.quanta.entries()
    }
}

#[cfg(test)]
mod tests {
    use super::super::short::cut_piece;
    use super::super::step::{BuildingSystem, StepCache};
    use super::*;
    use crate::element::{self, ElementState, Kin};
    use crate::{Building, Storey, BOUC_WEN_DEFAULT, STOREY_6_6HZ};

    /// Ten 6.6 Hz storeys (the Specimen FMU's defaults), Bouc–Wen or linear.
    fn model(bouc_wen: bool) -> BuildingModel {
        let storey = Storey { hysteresis: bouc_wen.then_some(BOUC_WEN_DEFAULT), ..STOREY_6_6HZ };
        BuildingModel::new(&Building::uniform(10, storey)).expect("a valid building")
    }

    /// A deformed, moving state of the magnitudes of a run (mm, cm/s), not
    /// on a trajectory, so that every mode is excited.
    fn state() -> BVec {
        BVec::from_fn(|i, _| {
            let s = if i % 3 == 0 { -1.0 } else { 1.0 };
            s * if i < M { 1e-3 * (i as f64 + 1.0) } else { 2e-2 * (i - M + 1) as f64 }
        })
    }

    /// `h` from xorshift `x`, uniform in [0.1, 0.2] ms.
    fn next_h(x: &mut u64) -> f64 {
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        1e-4 * (1.0 + (*x >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// Largest difference, component by component, relative to the larger
    /// of the component and the start state's.
    fn worst(got: &BVec, want: &BVec, x: &BVec) -> f64 {
        (0..NS).map(|i| (got[i] - want[i]).abs() / want[i].abs().max(x[i].abs()).max(1e-300)).fold(0.0, f64::max)
    }

    /// The sparse flow is the dense product to rounding (they sum in
    /// different orders).
    #[test]
    fn the_sparse_flow_is_the_dense_product() {
        for n in [1, 2, 3, 10] {
            let storey = Storey { hysteresis: Some(BOUC_WEN_DEFAULT), ..STOREY_6_6HZ };
            let m = BuildingModel::new(&Building::uniform(n, storey)).expect("a valid building");
            let x = BVec::from_fn(|i, _| if i % M < n { state()[i] } else { 0.0 });
            let (sparse, dense) = (m.flow(&x), m.a * x);
            for i in 0..NS {
                let scale: f64 = (0..NS).map(|j| (m.a[(i, j)] * x[j]).abs()).sum();
                assert!((sparse[i] - dense[i]).abs() <= 4.0 * f64::EPSILON * scale, "{n} storeys, row {i}");
            }
        }
    }

    /// A linear building's varying sub-step equals the exponential of h
    /// itself to rounding: the exponential's own rounding is about 1e-14
    /// relative (1.3e-15 measured, as with the series cut at 2⁻⁵⁶ instead of
    /// 2⁻⁴⁰; 2.3e-13 cut at 2⁻²⁴); two binades of quanta at most.
    #[test]
    fn a_varying_linear_step_is_the_exponential_of_h() {
        let m = model(false);
        let (x, acc) = (state(), 0.7);
        let mut cache = StepCache::default();
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut diff: f64 = 0.0;
        for _ in 0..200 {
            let h = next_h(&mut seed);
            let got = BuildingSystem::new(&m, &mut cache, h, acc, true).linear_step(&x);
            let d = Disc::new(&m, h);
            diff = diff.max(worst(&got, &(d.phi * x + d.g_a * acc), &x));
        }
        assert!(diff < 1e-14, "worst relative difference {diff:e}");
        let entries = cache.varying.entries();
        assert!(entries <= 2 << 6, "{entries} exponentials for steps in two binades");
    }

    /// Each storey's weights and kinematic projections at h from the series
    /// equal those of the exponential of h itself, over [0.1, 0.2] ms, to
    /// that exponential's rounding (6.6e-15 of each vector's largest entry
    /// measured, 3.0e-15 for the projections; the same with the series cut
    /// at 2⁻⁵⁶ instead of 2⁻⁴⁰).
    #[test]
    fn the_series_gives_the_weights_of_the_exponential() {
        let m = model(true);
        let mut v = Varying::default();
        let rel = |a: &BVec, b: &BVec| (a - b).amax() / b.amax();
        let rel_kin = |a: &[Kin; M], b: &[Kin; M]| {
            let big = b.iter().fold(0.0_f64, |x, k| x.max(k.d.abs()).max(k.v.abs()).max(k.a.abs()));
            a.iter()
                .zip(b)
                .fold(0.0_f64, |x, (a, b)| x.max((a.d - b.d).abs()).max((a.v - b.v).abs()).max((a.a - b.a).abs()))
                / big
        };
        let (mut worst, mut worst_kin): (f64, f64) = (0.0, 0.0);
        for k in 0..100 {
            let h = 1.0e-4 + 1.0e-4 * k as f64 / 99.0 * 0.999;
            let p = v.piece(&m, h, &BVec::zeros(), 0.0, &[0.0; M], &[0.0; M]).expect("short step");
            let (q, dh, terms) = v.split(&m, h, true).expect("short step");
            let d = Disc::new(&m, h);
            let e = p.ends.get();
            for (j, series) in m.active().zip(q.series.get().into_iter().flatten().flatten()) {
                let [h00, h10, _, _] = series.at(dh, terms + 1);
                for (g, want) in
                    [(&h00, &d.h00[j]), (&h10, &d.h10[j]), (&e.h01[j], &d.ends.h01[j]), (&e.h11[j], &d.ends.h11[j])]
                {
                    worst = worst.max(rel(g, want));
                }
                worst_kin = worst_kin.max(rel_kin(&e.p01[j], &d.ends.p01[j])).max(rel_kin(&e.p11[j], &d.ends.p11[j]));
            }
        }
        assert!(worst < 1e-13, "worst relative difference {worst:e}");
        assert!(worst_kin < 1e-13, "worst relative difference of the projections {worst_kin:e}");
    }

    /// A Bouc–Wen building's varying sub-step (its whole-length pieces from
    /// the quantum and the series, its cut pieces from the Taylor chains)
    /// ends where the fixed-step path (the exponential of h's canonical
    /// step, extended; a new exponential per cut piece) ends: state and e
    /// to rounding (1.3e-15 and 7.1e-16 measured over 300 steps with 1,700
    /// branch changes; the weights themselves agree to 7e-15, see above).
    #[test]
    fn a_varying_bouc_wen_step_is_the_fixed_step_one() {
        let m = model(true);
        let acc = 0.7;
        // Storey 6's drift rate ±0.1 mm/s: it reverses inside the step, which
        // is cut there (floor velocities of cm/s otherwise).
        let states = [-1e-4, 0.0, 1e-4].map(|r| {
            let mut x = state();
            if r != 0.0 {
                x[M + 5] = x[M + 4] + r;
            }
            x
        });
        let mut cache = StepCache::default();
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let (mut diff, mut e_diff, mut events): (f64, f64, usize) = (0.0, 0.0, 0);
        for k in 0..300 {
            let (h, x) = (next_h(&mut seed), states[k % 3]);
            let el0: [ElementState; M] = std::array::from_fn(|j| ElementState {
                e: 1e-4 * (j as f64 - 4.5),
                up: [x[M + j] >= 0.0, j % 2 == 0],
                damage: None,
            });
            let (mut want, mut el_want) = (x, el0);
            let mut fresh = StepCache::default();
            let mut sys = BuildingSystem::new(&m, &mut fresh, h, acc, false);
            element::advance(&mut sys, &m.laws, &mut want, &mut el_want, h).unwrap();
            let (mut got, mut el_got) = (x, el0);
            let mut sys = BuildingSystem::new(&m, &mut cache, h, acc, true);
            events += element::advance(&mut sys, &m.laws, &mut got, &mut el_got, h).unwrap();
            diff = diff.max(worst(&got, &want, &x));
            for j in 0..M {
                e_diff = e_diff.max((el_got[j].e - el_want[j].e).abs() / el_want[j].e.abs());
            }
        }
        assert!(events > 300, "the steps must be cut: {events} branch changes");
        assert!(diff < 1e-13, "worst relative difference {diff:e}");
        assert!(e_diff < 1e-13, "worst relative difference of e {e_diff:e}");
        let entries = cache.varying.entries();
        assert!(entries <= 2 << 6, "{entries} exponentials for steps in two binades");
    }

    /// A cut piece from the Taylor chains against the exponential's piece of
    /// the same length, from 12 µs to the whole sub-step (below, the
    /// exponential's Hermite weights lose digits, see taylor.rs): the end
    /// state for given end forces and the end kinematics (δ, L δ̇, L² δ̈),
    /// to the exponential's rounding (8.7e-16 and 5.3e-15 measured).
    #[test]
    fn a_cut_piece_is_the_exponentials_piece() {
        use crate::element::{Piece, System};
        let m = model(true);
        let (x, acc) = (state(), 0.7);
        let f0: [f64; M] = std::array::from_fn(|j| 300.0 * (j as f64 - 4.0));
        let fd0: [f64; M] = std::array::from_fn(|j| 2e4 * (j as f64 - 6.0));
        let (f1, fd1) = (f0.map(|f| 0.9 * f + 50.0), fd0.map(|f| -0.8 * f));
        let (mut diff, mut kin): (f64, f64) = (0.0, 0.0);
        for len in [1.234e-5, 3e-5, 6.1e-5, 1.3e-4, 1.999e-4, 2e-4] {
            let got = cut_piece(&m, len, &x, acc, &f0, &fd0).expect("short enough");
            let mut cache = StepCache::default();
            let mut sys = BuildingSystem::new(&m, &mut cache, 1.0, acc, false);
            let want = sys.piece(&x, len, &f0, &fd0);
            diff = diff.max(worst(&sys.finish(&got, &f1, &fd1), &sys.finish(&want, &f1, &fd1), &x));
            let (a, b) = (got.end(&f1, &fd1), want.end(&f1, &fd1));
            for (a, b) in a.iter().zip(&b) {
                let big = b.d.abs().max(b.v.abs() * len).max(b.a.abs() * len * len).max(1e-300);
                kin = kin.max((a.d - b.d).abs().max((a.v - b.v).abs() * len).max((a.a - b.a).abs() * len * len) / big);
            }
        }
        assert!(diff < 1e-13, "worst relative difference {diff:e}");
        assert!(kin < 1e-13, "worst relative difference of the kinematics {kin:e}");
    }
}
