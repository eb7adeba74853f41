//! The plant with a specimen that has an internal state (Bouc–Wen or energy
//! damage): the linear part of eqs (1)-(7), exact for the held valve command,
//! carries the specimen at its initial K_b and C_b; the element's extra force
//! F enters like D (input vector b_f). [`crate::hysteretic`] does the rest.

use crate::cache::{Cache, Canonical, Projection};
use crate::discretise::Discretisation;
use crate::hysteretic::{self, ElementState, Kin, Law, Piece, System};
use crate::model::{mat_vec, LinearModel, Vec9, E_B, V_B};
use crate::taylor::Balanced;

/// The plant's linear part over a sub-step, with its held command.
struct PlantSystem<'a> {
    model: &'a LinearModel,
    /// The sub-step, when its length recurs: its cached discretisations.
    sub_step: Option<SubStep<'a>>,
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
        // Pieces cut at a sign change have lengths that never recur: they are
        // computed on their own (by Taylor series where short enough, see
        // `taylor`) and not cached. (Were they cached they would evict the
        // sub-step's entry, and a restored plant, whose cache starts empty,
        // would rebuild it from a step length that differs in the last bit:
        // no longer bit for bit.)
        let (mut y, h00, h10, h01, h11) = match self.balanced.piece(x0, v, len) {
            Some(p) => (p.y, p.h00, p.h10, p.h01, p.h11),
            None => {
                let d = Discretisation::new(m, len);
                (mat_vec(&d.phi, x0) + d.g_v * v, d.h00, d.h10, d.h01, d.h11)
            }
        };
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

/// One sub-step: its length `h`, the valve command `v` held over it, and
/// whether its length differs from the last one's (`varying`).
pub(crate) struct SubStepOf {
    pub h: f64,
    pub v: f64,
    pub varying: bool,
}

/// Advances state `x` and the specimen's element `el` over the sub-step `s`.
/// Returns the number of branch changes (Bouc–Wen kinks), or where the
/// element's iteration failed. A varying sub-step is integrated as a cut
/// piece is, by the Taylor series of the balanced model, not by a new
/// exponential.
pub(crate) fn substep(
    model: &LinearModel,
    cache: &mut Cache,
    law: &Law,
    x: &mut Vec9,
    el: &mut ElementState,
    s: SubStepOf,
) -> Result<usize, hysteretic::Unconverged> {
    let SubStepOf { h, v, varying } = s;
    let mut sys = if varying {
        PlantSystem { model, sub_step: None, balanced: cache.balanced(model), valve_command: v }
    } else {
        let (canonical, exact, residual, balanced) = cache.parts(model, h);
        let sub_step = Some(SubStep { len: h, canonical, exact, residual });
        PlantSystem { model, sub_step, balanced, valve_command: v }
    };
    let mut els = [*el];
    let events = hysteretic::advance(&mut sys, &[*law], x, &mut els, h);
    *el = els[0];
    events
}
