//! One sub-step of the plant, every variant in one place.
//!
//! - A linear or external specimen, or none: one matrix-vector product with
//!   the exact discretisation of the sub-step's length ([`crate::cache`]), or,
//!   when the length differs from the last one, [`crate::varying`].
//! - A degrading specimen: the stiffness change K_b(t) − K_b(0) acts as an
//!   extra force, integrated by its cubic Hermite interpolant ([`hermite`]).
//! - A specimen with an internal state (Bouc–Wen or energy damage): the
//!   linear part of eqs (1)-(7), exact for the held valve command, carries the
//!   specimen at its initial K_b and C_b; the element's extra force F enters
//!   like D (input vector b_f). [`crate::element`] does the rest.

use crate::cache::{Cache, Canonical, Projection};
use crate::discretise::Discretisation;
use crate::element::{self, ElementState, Kin, Law, Piece, System};
use crate::model::{mat_vec, LinearModel, Vec9, E_B, V_B};
use crate::specimen::Specimen;
use crate::taylor::Balanced;
use crate::varying::{extend, Split};

/// The plant's linear part over a sub-step, with its held command.
struct PlantSystem<'a> {
    model: &'a LinearModel,
    /// The sub-step, when its length recurs: its cached discretisations.
    sub_step: Option<SubStep<'a>>,
    /// The sub-step, when its length differs from the last: its length and
    /// its split at the quantized step ([`crate::varying`]).
    varying: Option<(f64, Split<'a>)>,
    balanced: &'a Balanced,
    valve_command: f64,
}

/// A sub-step's length, its canonical and exact discretisations, and the
/// residual h − h_c.
struct SubStep<'a> {
    len: f64,
    canonical: &'a Canonical,
    exact: &'a Discretisation,
    residual: f64,
}

/// One piece of the plant: x(L) = y + h01 F(L) + h11 Ḟ(L).
struct PlantPiece {
    y: Vec9,
    h01: Vec9,
    h11: Vec9,
    /// (u, u̇, ü) of y, and the responses of (u, u̇, ü) to F(L) and Ḟ(L).
    base: Kin,
    p01: Kin,
    p11: Kin,
    dh: f64,
}

impl Piece<1> for PlantPiece {
    fn end(&self, f: &[f64; 1], fd: &[f64; 1]) -> [Kin; 1] {
        let (b, p, q) = (self.base, self.p01, self.p11);
        [Kin {
            d: b.d + p.d * f[0] + q.d * fd[0],
            v: b.v + p.v * f[0] + q.v * fd[0],
            a: b.a + p.a * f[0] + q.a * fd[0],
        }]
    }
    fn residual(&self) -> f64 {
        self.dh
    }
}

/// (u, u̇, ü) from a projection [δ, δ̇, A_VB·w] and the direct input term of ü.
fn kin([d, v, a]: [f64; 3], direct: f64) -> Kin {
    Kin { d, v, a: a + direct }
}

impl System<1> for PlantSystem<'_> {
    type State = Vec9;
    type Piece = PlantPiece;

    fn deformation(&self, x: &Vec9) -> [Kin; 1] {
        [Kin { d: x[E_B], v: x[V_B], a: 0.0 }]
    }

    fn acceleration(&self, x: &Vec9, f: &[f64; 1]) -> [f64; 1] {
        let m = self.model;
        [Projection::of(m, x)[2] + m.b_v[V_B] * self.valve_command + m.b_f[V_B] * f[0]]
    }

    fn piece(&mut self, x0: &Vec9, len: f64, f0: &[f64; 1], fd0: &[f64; 1]) -> PlantPiece {
        let m = self.model;
        let v = self.valve_command;
        let (f0, fd0) = (f0[0], fd0[0]);
        let (b_v, b_f) = (m.b_v[V_B] * v, m.b_f[V_B]);
        if let Some(s) = self.sub_step.as_ref().filter(|s| s.len == len) {
            // The sub-step: its kinematics from the canonical discretisation
            // (the elements integrate over h_c and extend by dh, as the
            // linear part does), its end state from the exact one.
            let (d, dh) = (s.exact, s.residual);
            let k = &s.canonical.kin;
            let phi = k.phi_x(x0);
            let base: [f64; 3] = std::array::from_fn(|i| phi[i] + k.g_v[i] * v + k.h00[i] * f0 + k.h10[i] * fd0);
            let mut y = mat_vec(&d.phi, x0) + d.g_v * v;
            y.axpy(f0, &d.h00, 1.0);
            y.axpy(fd0, &d.h10, 1.0);
            return PlantPiece {
                y,
                h01: d.h01,
                h11: d.h11,
                base: kin(base, b_v),
                p01: kin(k.h01, b_f),
                p11: kin(k.h11, 0.0),
                dh,
            };
        }
        // A varying sub-step: exact over h_q, then the series over dh, for
        // the free response and for the Hermite weights.
        let varying = self.varying.as_ref().filter(|(l, _)| *l == len).and_then(|(_, s)| {
            let weights = s.hermite()?;
            let mut y = mat_vec(&s.d.phi, x0) + s.d.g_v * v;
            if s.dh != 0.0 {
                y = extend(&y, s.dh, s.terms, |y| s.a(m, y), |y| s.a(m, y) + m.b_v * v);
            }
            Some((y, weights))
        });
        // Pieces cut at a sign change have lengths that never recur: they are
        // computed on their own (by Taylor series where short enough, see
        // `taylor`) and not cached. (Were they cached they would evict the
        // sub-step's entry, and a restored plant, whose cache starts empty,
        // would rebuild it from a step length that differs in the last bit:
        // no longer bit for bit.)
        let (mut y, [h00, h10, h01, h11]) = varying.unwrap_or_else(|| match self.balanced.piece(x0, v, len) {
            Some(p) => (p.y, [p.h00, p.h10, p.h01, p.h11]),
            None => {
                let d = Discretisation::new(m, len);
                (mat_vec(&d.phi, x0) + d.g_v * v, [d.h00, d.h10, d.h01, d.h11])
            }
        });
        y.axpy(f0, &h00, 1.0);
        y.axpy(fd0, &h10, 1.0);
        PlantPiece {
            base: kin(Projection::of(m, &y), b_v),
            p01: kin(Projection::of(m, &h01), b_f),
            p11: kin(Projection::of(m, &h11), 0.0),
            y,
            h01,
            h11,
            dh: 0.0,
        }
    }

    fn finish(&self, p: &PlantPiece, f1: &[f64; 1], fd1: &[f64; 1]) -> Vec9 {
        // The exact discretisation already holds the extension by dh.
        let mut x1 = p.y;
        x1.axpy(f1[0], &p.h01, 1.0);
        x1.axpy(fd1[0], &p.h11, 1.0);
        x1
    }
}

/// One sub-step: its start `ta` and length `h`, the valve command `v` and
/// external force `f` held over it, and whether its length differs from the
/// last one's (`varying`).
pub(super) struct SubStepOf {
    pub h: f64,
    pub v: f64,
    pub f: f64,
    pub ta: f64,
    pub varying: bool,
}

/// Advances state `x` (and the specimen's element `el`, if it has a `law`)
/// over the sub-step `s`, by the variant the specimen needs: the element
/// integrator, the degrading specimen's Hermite force, or one matrix-vector
/// product (a varying length: the quantized exponential and its series).
/// `Err` where an element's iteration failed.
pub(super) fn substep(
    model: &LinearModel,
    cache: &mut Cache,
    specimen: &Specimen,
    law: Option<&Law>,
    x: &mut Vec9,
    el: &mut ElementState,
    s: SubStepOf,
) -> Result<(), element::Unconverged> {
    let SubStepOf { h, v, f, ta, varying } = s;
    match (law, specimen) {
        (Some(law), _) => {
            element_substep(model, cache, law, x, el, h, v, varying)?;
        }
        (None, Specimen::Degrading { .. }) if varying => degrading_varying(model, cache, specimen, x, h, ta, v),
        (None, Specimen::Degrading { .. }) => {
            let (c, dh) = cache.canonical(model, h);
            degrading_substep(model, &c.d, dh, specimen, x, ta, v);
        }
        (None, Specimen::External) if varying => *x = cache.varying_step(model, h, x, v, f),
        (None, Specimen::External) => {
            let d = cache.exact(model, h);
            *x = mat_vec(&d.phi, x) + d.g_v * v + d.g_f * f;
        }
        (None, _) if varying => *x = cache.varying_step(model, h, x, v, 0.0),
        (None, _) => {
            let d = cache.exact(model, h);
            *x = mat_vec(&d.phi, x) + d.g_v * v;
        }
    }
    Ok(())
}

/// Advances state `x` and the specimen's element `el` over a sub-step `h`.
/// Returns the number of branch changes (Bouc–Wen kinks), or where the
/// element's iteration failed. A varying sub-step is exact over its
/// quantized length and extended by the series over the rest (the free
/// response and the Hermite weights, [`crate::hermite_series`]), not by a
/// new exponential; the pieces the element cuts from it are cut pieces.
#[allow(clippy::too_many_arguments)]
fn element_substep(
    model: &LinearModel,
    cache: &mut Cache,
    law: &Law,
    x: &mut Vec9,
    el: &mut ElementState,
    h: f64,
    v: f64,
    varying: bool,
) -> Result<usize, element::Unconverged> {
    let mut sys = if varying {
        let (split, balanced) = cache.varying_parts(model, h);
        PlantSystem { model, sub_step: None, varying: split.map(|s| (h, s)), balanced, valve_command: v }
    } else {
        let (canonical, exact, residual, balanced) = cache.parts(model, h);
        let sub_step = Some(SubStep { len: h, canonical, exact, residual });
        PlantSystem { model, sub_step, varying: None, balanced, valve_command: v }
    };
    let mut els = [*el];
    let events = element::advance(&mut sys, &[*law], x, &mut els, h);
    *el = els[0];
    events
}

/// One sub-step of a degrading specimen, of length `d.h + dh` from `ta`:
/// exact over d.h (the canonical step, at whose end K_b is evaluated), then
/// extended by dh to first order.
fn degrading_substep(m: &LinearModel, d: &Discretisation, dh: f64, s: &Specimen, x: &mut Vec9, ta: f64, v: f64) {
    let (mut x1, f_end, _) = degrading_piece(d, s, x, ta, v);
    if dh != 0.0 {
        // dx/dh = ẋ at the end of the step.
        let xdot = mat_vec(&m.a, &x1) + m.b_v * v + m.b_f * f_end;
        x1.axpy(dh, &xdot, 1.0);
    }
    *x = x1;
}

/// A degrading specimen's sub-step `h` whose length differs from the last:
/// exact over the quantized h_q ([`crate::varying`]), whose exponentials
/// recur, then over dh = h − h_q (|dh| ≤ h/256) by the series of the flow
/// with the stiffness change held at its value at the end of h_q. Holding it
/// errs by about ½ dh² K̇_b/M_b relative (below 1e-10 in the paper's window);
/// the series is otherwise cut at rounding. The canonical exponential of h
/// itself, the fixed-step path, would be a new exponential per distinct h.
fn degrading_varying(m: &LinearModel, cache: &mut Cache, s: &Specimen, x: &mut Vec9, h: f64, ta: f64, v: f64) {
    // The held change can add at most K_b to the stiffness A carries (K_b(t) ≥ 0).
    let Some(split) = cache.varying_split(m, h, 2.0) else {
        let (c, dh) = cache.canonical(m, h);
        return degrading_substep(m, &c.d, dh, s, x, ta, v);
    };
    let (x1, _, k1) = degrading_piece(split.d, s, x, ta, v);
    if split.dh == 0.0 {
        *x = x1;
        return;
    }
    // The force k1·e_b is linear in the state: part of the flow's operator.
    let a = |y: &Vec9| split.a(m, y) + m.b_f * (k1 * y[E_B]);
    *x = extend(&x1, split.dh, split.terms, a, |y| a(y) + m.b_v * v);
}

/// A degrading specimen over `d.h` from `ta`, exact for the cubic Hermite
/// interpolant of its extra force: the state, the force at the end and the
/// stiffness change at the end.
fn degrading_piece(d: &Discretisation, s: &Specimen, x: &Vec9, ta: f64, v: f64) -> (Vec9, f64, f64) {
    let mut x1 = mat_vec(&d.phi, x) + d.g_v * v;
    let tb = ta + d.h;
    let inside = s.drifting(ta + 0.5 * d.h);
    let (k0, k0d) = (s.stiffness_change(ta), s.stiffness_rate(ta, inside));
    let (k1, k1d) = (s.stiffness_change(tb), s.stiffness_rate(tb, inside));
    let mut f_end = 0.0;
    if k0 != 0.0 || k1 != 0.0 || k0d != 0.0 || k1d != 0.0 {
        f_end = hermite(d, x, &mut x1, [k0, k0d, k1, k1d]);
    }
    (x1, f_end, k1)
}

/// Adds the effect of F(t) = ΔK(t)·e_b(t) (e_b = Y_t − Y_z) to `x1`, given
/// x0 and `k` = \[ΔK(t0), ΔK'(t0), ΔK(t1), ΔK'(t1)\]. F is interpolated by the
/// cubic Hermite polynomial through F and F' = ΔK' e_b + ΔK ė_b at both ends;
/// the end values depend linearly on x1 through (e_b, ė_b), which gives a 2×2
/// linear system. Returns F(t1).
fn hermite(d: &Discretisation, x0: &Vec9, x1: &mut Vec9, k: [f64; 4]) -> f64 {
    let [k0, k0d, k1, k1d] = k;
    let f0 = k0 * x0[E_B];
    let f0d = k0d * x0[E_B] + k0 * x0[V_B];
    x1.axpy(f0, &d.h00, 1.0);
    x1.axpy(f0d, &d.h10, 1.0);
    // x1 = y + (h01 k1 + h11 k1d) p + h11 k1 q, with p = e_b(t1), q = ė_b(t1).
    let (a11, a12) = (d.h01[E_B] * k1 + d.h11[E_B] * k1d, d.h11[E_B] * k1);
    let (a21, a22) = (d.h01[V_B] * k1 + d.h11[V_B] * k1d, d.h11[V_B] * k1);
    let (y1, y2) = (x1[E_B], x1[V_B]);
    let det = (1.0 - a11) * (1.0 - a22) - a12 * a21;
    let p = ((1.0 - a22) * y1 + a12 * y2) / det;
    let q = ((1.0 - a11) * y2 + a21 * y1) / det;
    x1.axpy(k1 * p, &d.h01, 1.0);
    x1.axpy(k1d * p + k1 * q, &d.h11, 1.0);
    k1 * p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::N;

    /// A state of the paper's magnitudes (m, m/s, Pa, V), not on a trajectory,
    /// so that every mode is excited.
    fn state() -> Vec9 {
        Vec9::from_fn(|i, _| [2e-3, 0.05, 3e6, 1e-3, 0.02, 1.5, 1e-3, 4e-4, 0.03][i])
    }

    /// `h` from xorshift `x`, uniform in [0.1, 0.2] ms.
    fn next_h(x: &mut u64) -> f64 {
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        1e-4 * (1.0 + (*x >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn worst(got: &Vec9, want: &Vec9, x: &Vec9) -> f64 {
        (0..N).map(|i| (got[i] - want[i]).abs() / want[i].abs().max(x[i].abs())).fold(0.0, f64::max)
    }

    /// After the degrading window the stiffness is constant, so the exact step
    /// is that of a linear specimen at the final stiffness. Both paths carry
    /// the error of the force's cubic Hermite interpolant (about 6e-9 of this
    /// state over 0.2 ms); the varying path (quantized exponential, then the
    /// series over dh with the stiffness held) must not add to it.
    #[test]
    fn a_degrading_varying_step_is_as_exact_as_the_fixed_step() {
        let s = crate::DEGRADING_SCENARIO;
        let m = LinearModel::new(&crate::PlantParams::default(), &s);
        let k_end = crate::specimen::specimen_stiffness(590.0, 3.86);
        let exact_model =
            LinearModel::new(&crate::PlantParams::default(), &Specimen::Linear { m_b: 590.0, k_b: k_end, c_b: 48.71 });
        let x = state();
        let (mut fresh, mut varying) = (Cache::default(), Cache::default());
        let (mut fixed_err, mut varying_err): (f64, f64) = (0.0, 0.0);
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..50 {
            let h = next_h(&mut seed);
            let d = Discretisation::new(&exact_model, h);
            let exact = mat_vec(&d.phi, &x) + d.g_v * 0.3;
            let mut fixed = x;
            let (c, dh) = fresh.canonical(&m, h);
            degrading_substep(&m, &c.d, dh, &s, &mut fixed, 40.0, 0.3);
            let mut var = x;
            degrading_varying(&m, &mut varying, &s, &mut var, h, 40.0, 0.3);
            fixed_err = fixed_err.max(worst(&fixed, &exact, &x));
            varying_err = varying_err.max(worst(&var, &exact, &x));
        }
        assert!(fixed_err > 1e-10 && fixed_err < 1e-7, "the reference's own error moved: {fixed_err:e}");
        assert!(varying_err <= 1.05 * fixed_err, "varying {varying_err:e} against fixed {fixed_err:e}");
    }

    /// Before, across, inside and after the window, the two paths differ by
    /// the change of the Hermite interpolant's error with the interval length
    /// (h_q against h, |dh| ≤ h/256): a small fraction of that error.
    #[test]
    fn a_degrading_varying_step_is_the_fixed_step_one() {
        let s = crate::DEGRADING_SCENARIO;
        let m = LinearModel::new(&crate::PlantParams::default(), &s);
        let x = state();
        let (mut fresh, mut varying) = (Cache::default(), Cache::default());
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut diff: f64 = 0.0;
        for ta in [5.0, 8.0 - 1e-4, 8.0, 15.3, 31.9999, 32.0, 40.0] {
            for _ in 0..50 {
                let h = next_h(&mut seed);
                let mut want = x;
                let (c, dh) = fresh.canonical(&m, h);
                degrading_substep(&m, &c.d, dh, &s, &mut want, ta, 0.3);
                let mut got = x;
                degrading_varying(&m, &mut varying, &s, &mut got, h, ta, 0.3);
                diff = diff.max(worst(&got, &want, &x));
            }
        }
        assert!(diff < 3e-10, "worst relative difference {diff:e}");
        let entries: usize = varying.varying_entries();
        assert!(entries <= 2 << 7, "{entries} exponentials for 350 steps in [0.1, 0.2] ms");
    }

    /// A Bouc–Wen (and an energy-damage) sub-step whose length differs from
    /// the last takes the quantized exponential and the series over dh, for
    /// the free response and the Hermite weights; it ends where the
    /// fixed-step path (the exponential of h's canonical step, extended)
    /// ends: the state to rounding (the force's part of a step, which
    /// carries the weights' 7e-11 of hermite_series.rs, is a small part of
    /// it; 2e-15 measured), the element's e to 4e-12. A cut piece's exact
    /// series (the path these steps took before) differs from the fixed
    /// path's e by the same 2.9e-12 on this state: the fixed path
    /// integrates e over the canonical step and extends it.
    #[test]
    fn an_element_varying_step_is_the_fixed_step_one() {
        let six = crate::SPECIMEN_6_6HZ;
        let specimens = [
            Specimen::BoucWen { m_b: six.m_b, k_b: six.k_b, c_b: six.c_b, law: crate::BOUC_WEN_DEFAULT },
            Specimen::EnergyDegrading {
                m_b: six.m_b,
                k_b: six.k_b,
                c_b: six.c_b,
                damage: crate::ENERGY_DAMAGE_DEFAULT,
            },
        ];
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        for s in specimens {
            let law = s.law().expect("an element");
            let m = LinearModel::new(&crate::PlantParams::default(), &s);
            let mut varying = Cache::default();
            let (mut diff, mut e_diff): (f64, f64) = (0.0, 0.0);
            for _ in 0..300 {
                let h = next_h(&mut seed);
                let x = state();
                let (mut want, mut el_want) = (x, ElementState::default());
                element_substep(&m, &mut Cache::default(), &law, &mut want, &mut el_want, h, 0.3, false).unwrap();
                let (mut got, mut el_got) = (x, ElementState::default());
                element_substep(&m, &mut varying, &law, &mut got, &mut el_got, h, 0.3, true).unwrap();
                diff = diff.max(worst(&got, &want, &x));
                e_diff = e_diff.max((el_got.e - el_want.e).abs() / el_want.e.abs());
            }
            assert!(diff < 1e-13, "{s:?}: worst relative difference {diff:e}");
            assert!(e_diff < 4e-12, "{s:?}: worst relative difference of e {e_diff:e}");
            assert!(varying.varying_entries() <= 2 << 7, "{} exponentials", varying.varying_entries());
        }
    }
}
