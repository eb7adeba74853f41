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
//! (B the balanced A), and are cut at rounding.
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

/// Binades of h kept (each up to 64 quanta); emptied when full.
const MAX_BINADES: usize = 4;

/// The quanta of one building.
#[derive(Debug, Default)]
pub(crate) struct Varying {
    quanta: Quanta<Quantum, MAX_BINADES>,
}

/// The exact discretisation at a quantized step h_q and, for a building
/// with hysteretic storeys, their weights' series about h_q (in the order
/// of [`BuildingModel::active`]).
#[derive(Debug)]
struct Quantum {
    d: Disc,
    series: Option<Vec<HermiteSeries<NS>>>,
}

impl BuildingModel {
    /// A y through A's nonzeros: u̇ in the first rows, each floor's
    /// acceleration from its own and its neighbours' u and u̇ (the rows of
    /// [`BuildingModel::tridiagonal`]).
    pub(super) fn flow(&self, y: &BVec) -> BVec {
        let (u, v) = (&y.as_slice()[..M], &y.as_slice()[M..]);
        let mut r = BVec::zeros();
        for (i, t) in self.tri.iter().enumerate() {
            let mut acc = t[1] * u[i] + t[4] * v[i];
            if i > 0 {
                acc += t[0] * u[i - 1] + t[3] * v[i - 1];
            }
            if i + 1 < M {
                acc += t[2] * u[i + 1] + t[5] * v[i + 1];
            }
            r[i] = v[i];
            r[M + i] = acc;
        }
        r
    }
}

/// Row M + i of A as (k below, k on, k above, c below, c on, c above).
pub(super) fn tridiagonal(a: &super::step::BMat) -> [[f64; 6]; M] {
    std::array::from_fn(|i| {
        let at = |j: Option<usize>| j.filter(|&j| j < M).map_or(0.0, |j| a[(M + i, j)]);
        let at_v = |j: Option<usize>| j.filter(|&j| j < M).map_or(0.0, |j| a[(M + i, M + j)]);
        let (lo, up) = (i.checked_sub(1), Some(i + 1));
        [at(lo), at(Some(i)), at(up), at_v(lo), at_v(Some(i)), at_v(up)]
    })
}

impl Varying {
    /// The quantum of `h`, its dh and the terms the series over dh needs;
    /// `None` when dh is too long for the series (a step far above the
    /// 0.2 ms internal step). `series`: the quantum holds the weights'
    /// series too (`None` when they cannot serve it).
    fn split(&mut self, m: &BuildingModel, h: f64, series: bool) -> Option<(&Quantum, f64, usize)> {
        let hq = quantized(h);
        let dh = h - hq;
        let k = terms(m.norm1 * dh.abs())?;
        let q = self.quanta.slot(hq).get_or_insert_with(|| Quantum { d: Disc::new(m, hq), series: None });
        if series && q.series.is_none() {
            let d = &q.d;
            let e = &d.ends;
            let most = series_terms(m.norm1, hq)?;
            // w0 = h00 + h01 (the Hermite basis sums to 1).
            let of = |j: usize| {
                let w = [d.h00[j], d.h10[j], e.h01[j], e.h11[j]];
                HermiteSeries::new(w, &(d.h00[j] + e.h01[j]), hq, &m.b_f[j], |y| m.flow(y), most)
            };
            q.series = Some(m.active().map(of).collect());
        }
        (!series || q.series.as_ref().is_some_and(|s| s.iter().all(|s| k < s.terms()))).then_some((&*q, dh, k))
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
        let mut ends = Box::<Ends>::default();
        for (j, series) in m.active().zip(q.series.iter().flatten()) {
            // One term more than the free response's, for the factor L of h10, h11.
            let [h00, h10, h01, h11] = series.at(dh, k + 1);
            y.axpy(f0[j], &h00, 1.0);
            y.axpy(fd0[j], &h10, 1.0);
            ends.p01[j] = m.kin(&h01, &(m.flow(&h01) + m.b_f[j]));
            ends.p11[j] = m.kin(&h11, &m.flow(&h11));
            (ends.h01[j], ends.h11[j]) = (h01, h11);
        }
        let base = m.kin(&y, &(m.flow(&y) + m.b_a * acc));
        Some(BuildingPiece { ends: EndsOf::Own(ends), dh: 0.0, y, base })
    }

    /// The exponentials held.
    #[cfg(test)]
    pub fn entries(&self) -> usize {
        self.quanta.entries()
    }
}

#[cfg(test)]
mod tests {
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
    /// itself to rounding: the series is cut at 2⁻⁵⁶ of its first term,
    /// and the exponential's own rounding is about 1e-14 relative (1.1e-15
    /// measured); two binades of quanta at most.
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
        assert!(diff < 1e-13, "worst relative difference {diff:e}");
        let entries = cache.varying.entries();
        assert!(entries <= 2 << 6, "{entries} exponentials for steps in two binades");
    }

    /// Each storey's weights and kinematic projections at h from the series
    /// equal those of the exponential of h itself, over [0.1, 0.2] ms, to
    /// that exponential's rounding (6.6e-15 of each vector's largest entry
    /// measured, 3.0e-15 for the projections; the series is cut at 2⁻⁵⁶).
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
            for (j, series) in m.active().zip(q.series.iter().flatten()) {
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
    /// the quantum and the series; cut pieces as the fixed path cuts them)
    /// ends where the fixed-step path (the exponential of h's canonical
    /// step, extended) ends: state and e to rounding (1.3e-15 and 6.6e-16
    /// measured; the weights themselves agree to 7e-15, see above).
    #[test]
    fn a_varying_bouc_wen_step_is_the_fixed_step_one() {
        let m = model(true);
        let (x, acc) = (state(), 0.7);
        let el0: [ElementState; M] = std::array::from_fn(|j| ElementState {
            e: 1e-4 * (j as f64 - 4.5),
            up: [x[M + j] >= 0.0, j % 2 == 0],
            damage: None,
        });
        let mut cache = StepCache::default();
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let (mut diff, mut e_diff): (f64, f64) = (0.0, 0.0);
        for _ in 0..300 {
            let h = next_h(&mut seed);
            let (mut want, mut el_want) = (x, el0);
            let mut fresh = StepCache::default();
            element::advance(
                &mut BuildingSystem::new(&m, &mut fresh, h, acc, false),
                &m.laws,
                &mut want,
                &mut el_want,
                h,
            )
            .unwrap();
            let (mut got, mut el_got) = (x, el0);
            element::advance(&mut BuildingSystem::new(&m, &mut cache, h, acc, true), &m.laws, &mut got, &mut el_got, h)
                .unwrap();
            diff = diff.max(worst(&got, &want, &x));
            for j in 0..M {
                e_diff = e_diff.max((el_got[j].e - el_want[j].e).abs() / el_want[j].e.abs());
            }
        }
        assert!(diff < 1e-13, "worst relative difference {diff:e}");
        assert!(e_diff < 1e-13, "worst relative difference of e {e_diff:e}");
        let entries = cache.varying.entries();
        assert!(entries <= 2 << 6, "{entries} exponentials for steps in two binades");
    }
}
