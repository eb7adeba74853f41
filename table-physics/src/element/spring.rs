//! An element alone under a prescribed deformation: [`BoucWenSpring`].

use super::bouc_wen::BoucWen;
use super::{integrator, ElementState, Kin, Law, Piece, System};
use crate::params::{non_negative, positive};
use serde::{Deserialize, Serialize};

/// One Bouc–Wen spring driven by a prescribed deformation δ(t): the element
/// integrator of the plant and the building, alone. For tests and for users
/// who want a loop without a table.
///
/// D = K δ + C δ̇ + (1 − α) K w with w advanced by the same scheme as in
/// [`crate::Plant`] (fourth order, stopping at sign changes of δ̇ and z).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BoucWenSpring {
    law: BoucWen,
    k: f64,
    c: f64,
    el: ElementState,
    time: f64,
    steps: u64,
}

impl BoucWenSpring {
    /// A spring of initial stiffness `k` \[N/m\] and damping `c` \[N·s/m\] at
    /// z = 0 (virgin) at time `t0` \[s\].
    pub fn new(law: BoucWen, k: f64, c: f64, t0: f64) -> Result<BoucWenSpring, String> {
        law.validate()?;
        positive("K_b", k, "N/m")?;
        non_negative("C_b", c, "N.s/m")?;
        Ok(BoucWenSpring { law, k, c, el: ElementState::default(), time: t0, steps: 0 })
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The integrated state w = u_y z − δ \[m\].
    pub fn w(&self) -> f64 {
        self.el.e
    }

    /// Pieces integrated so far (sub-steps plus the extra pieces that sign
    /// changes of δ̇ or z cost).
    pub fn pieces(&self) -> u64 {
        self.steps
    }

    /// Advances by `h` \[s\]; `motion(t)` returns \[δ, δ̇, δ̈\] at absolute time t.
    /// `Err` where the law is too stiff for the iteration even on pieces
    /// 2⁻²⁰ of the step (the state is then the last one reached).
    pub fn advance(&mut self, h: f64, motion: &dyn Fn(f64) -> [f64; 3]) -> Result<(), String> {
        let laws = [Law::BoucWen { kappa: (1.0 - self.law.alpha) * self.k, law: self.law }];
        let mut sys = Prescribed { motion, pieces: 0 };
        let mut t = self.time;
        let mut el = [self.el];
        let done = integrator::advance(&mut sys, &laws, &mut t, &mut el, h);
        self.el = el[0];
        self.steps += sys.pieces;
        if let Err(u) = done {
            self.time = t;
            return Err(self.law.divergence(self.time, u.piece, "the spring"));
        }
        self.time += h;
        Ok(())
    }

    /// z at deformation `d`.
    pub fn z(&self, d: f64) -> f64 {
        self.law.z(d, self.el.e)
    }

    /// D = K δ + C δ̇ + (1 − α) K w \[N\] at deformation `d` and rate `v`.
    pub fn force(&self, d: f64, v: f64) -> f64 {
        self.k * d + self.c * v + (1.0 - self.law.alpha) * self.k * self.el.e
    }
}

/// A single element under a prescribed deformation (see
/// [`BoucWenSpring`]); the state is the time.
struct Prescribed<'a> {
    /// \[δ, δ̇, δ̈\] at absolute time t.
    pub motion: &'a dyn Fn(f64) -> [f64; 3],
    /// Pieces integrated (trial pieces included).
    pub pieces: u64,
}

/// The end of a prescribed piece.
struct PrescribedPiece {
    kin: Kin,
    t1: f64,
}

impl Piece<1> for PrescribedPiece {
    fn end(&self, _f: &[f64; 1], _fd: &[f64; 1]) -> [Kin; 1] {
        [self.kin]
    }
}

impl Prescribed<'_> {
    fn kin(&self, t: f64) -> Kin {
        let [d, v, a] = (self.motion)(t);
        Kin { d, v, a }
    }
}

impl System<1> for Prescribed<'_> {
    type State = f64;
    type Piece = PrescribedPiece;
    fn deformation(&self, t: &f64) -> [Kin; 1] {
        [self.kin(*t)]
    }
    fn acceleration(&self, t: &f64, _f: &[f64; 1]) -> [f64; 1] {
        [self.kin(*t).a]
    }
    fn piece(&mut self, t0: &f64, len: f64, _f0: &[f64; 1], _fd0: &[f64; 1]) -> PrescribedPiece {
        self.pieces += 1;
        PrescribedPiece { kin: self.kin(t0 + len), t1: t0 + len }
    }
    fn finish(&self, p: &PrescribedPiece, _f1: &[f64; 1], _fd1: &[f64; 1]) -> f64 {
        p.t1
    }
}
