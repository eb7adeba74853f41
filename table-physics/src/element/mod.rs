//! Elements with an internal state (the Bouc–Wen spring, the energy-damaged
//! specimen) and the integrator they share, on the table (the plant), in a
//! storey (the building) or under a prescribed deformation.
//!
//! # Scheme
//!
//! Each element j has a deformation δ_j (a linear function of the linear
//! system's state), an internal state e_j with ė_j = g_j(δ, δ̇, e_j), and
//! adds a force F_j(δ_j, e_j) to the linear system. Over a piece \[0, L\]:
//!
//! - F_j(t) is taken as the cubic Hermite polynomial through F and Ḟ at both
//!   ends. The linear part responds to it exactly (its Hermite weights come
//!   with the matrix exponential), so x(L) = y + H01 F(L) + H11 Ḟ(L), where
//!   y holds everything known at the start.
//! - e_j(L) = e_j(0) + L/2 (ė(0) + ė(L)) + L²/12 (ë(0) − ë(L)): the two-point
//!   Hermite quadrature, also fourth order; ë needs δ̈, which the linear part
//!   gives.
//! - The end values depend on each other; a fixed-point iteration solves
//!   them (its contraction factor is of order (ω L)² and L |∂g/∂e|, about
//!   1e-3 at 0.2 ms), to 1e-14 relative. If it does not converge the piece
//!   is halved.
//!
//! Local error O(L⁵), global O(L⁴) for smooth g. The Bouc–Wen g has kinks
//! where δ̇ or z changes sign (|δ̇|, |z|^n). Inside a piece g is evaluated on
//! the branch where those signs are frozen ([`ElementState::up`]), which is
//! smooth; when the signs at the end of a trial piece disagree with the
//! branch, the sign change is located on the cubic Hermite interpolant of
//! the switching function (δ̇ with δ̈, z with ż), the piece is cut there and
//! the branch flips. The cut is accurate to O(L⁴), so the kink costs
//! nothing in order (an error ε in the cut costs O(ε²) in the solution).

pub mod bouc_wen;
pub mod damage;
mod integrator;
mod spring;

pub(crate) use integrator::{advance, Unconverged};
pub use spring::BoucWenSpring;

use bouc_wen::BoucWen;
use damage::EnergyDamage;
use serde::{Deserialize, Serialize};

/// Deformation δ, rate δ̇ and acceleration δ̈ of one element.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Kin {
    /// δ.
    pub d: f64,
    /// δ̇.
    pub v: f64,
    /// δ̈.
    pub a: f64,
}

/// What the integrator keeps of one element between steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct ElementState {
    /// The internal state e (Bouc–Wen: w = u_y z − δ \[m\]; damage: E \[J\]).
    pub e: f64,
    /// The branch: sgn(δ̇) ≥ 0 and sgn(z) ≥ 0 (Bouc–Wen only).
    pub up: [bool; 2],
    /// Energy damage: d(e) and d'(e), carried from piece to piece (updated
    /// without exponentials, see [`Local`]), so that a step does not wait on
    /// an exponential before it can start; `None` until the first piece.
    pub damage: Option<[f64; 2]>,
}

impl Default for ElementState {
    fn default() -> Self {
        ElementState { e: 0.0, up: [true, true], damage: None }
    }
}

/// The constitutive law of one element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Law {
    /// No state, no force (a linear storey, a padding slot).
    Inactive,
    /// Bouc–Wen: F = κ w with κ = (1 − α) K; see [`BoucWen`].
    BoucWen { kappa: f64, law: BoucWen },
    /// Energy damage: F = −K0 d(E) δ, Ė = C δ̇²; see [`EnergyDamage`].
    Damage { k0: f64, c: f64, law: EnergyDamage },
}

/// An element's force, its internal rates and its switching functions at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Eval {
    /// F \[N\].
    pub f: f64,
    /// Ḟ.
    pub fd: f64,
    /// F̈ (for the predictor only).
    pub fdd: f64,
    /// ė.
    pub rate: f64,
    /// ë.
    pub rate2: f64,
    /// Switching functions (δ̇, z) whose signs select the branch.
    pub s: [f64; 2],
    /// Their time derivatives (δ̈, ż).
    pub sd: [f64; 2],
}

/// What the evaluations of one piece share, fixed at its start state e0:
/// for energy damage d(e0) and d'(e0), from which d(e) near e0 follows
/// without exponentials ([`EnergyDamage::damage_near`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Anchor {
    e0: f64,
    d0: f64,
    dd0: f64,
}

/// What a law needs of its state e beyond e itself: for energy damage d(e)
/// and d'(e). Computed once per iterate and shared by force and rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Local {
    d: f64,
    dd: f64,
}

/// The anchor of an energy-damaged element's first piece, from d(E) itself.
/// Out of line: inlined, the compiler computed its exponential on every
/// piece of every law (a pure intrinsic may be hoisted above the branch) and
/// the piece's start waited on it.
#[cold]
#[inline(never)]
fn first_anchor(law: &EnergyDamage, e0: f64) -> Anchor {
    let (d0, dd0) = law.damage(e0);
    Anchor { e0, d0, dd0 }
}

/// +1 for `true`, −1 for `false`.
fn sign(up: bool) -> f64 {
    if up {
        1.0
    } else {
        -1.0
    }
}

impl Law {
    /// The anchor of a piece that starts in element state `el`.
    pub fn anchor(&self, el: &ElementState) -> Anchor {
        let e0 = el.e;
        match (*self, el.damage) {
            (Law::Damage { .. }, Some([d0, dd0])) => Anchor { e0, d0, dd0 },
            (Law::Damage { law, .. }, None) => first_anchor(&law, e0),
            _ => Anchor { e0, ..Anchor::default() },
        }
    }

    /// What [`ElementState::damage`] carries for state `e` in a piece
    /// anchored at `a`.
    fn carried(&self, a: &Anchor, e: f64) -> Option<[f64; 2]> {
        match self {
            Law::Damage { .. } => {
                let l = self.local(a, e);
                Some([l.d, l.dd])
            }
            _ => None,
        }
    }

    /// [`Local`] at state `e` in a piece anchored at `a`.
    pub fn local(&self, a: &Anchor, e: f64) -> Local {
        match *self {
            Law::Damage { .. } if e == a.e0 => Local { d: a.d0, dd: a.dd0 },
            Law::Damage { law, .. } => {
                let (d, dd) = law.damage_near(a.e0, a.d0, a.dd0, e);
                Local { d, dd }
            }
            _ => Local::default(),
        }
    }

    /// The force F(δ, e), with `l` = [`Law::local`] at e.
    pub fn force_at(&self, l: &Local, d: f64, e: f64) -> f64 {
        match *self {
            Law::Inactive => 0.0,
            Law::BoucWen { kappa, .. } => kappa * e,
            Law::Damage { k0, .. } => -k0 * l.d * d,
        }
    }

    /// Everything at kinematics `k`, state `e`, on branch `up`, with `l` =
    /// [`Law::local`] at e.
    pub fn eval(&self, l: &Local, k: Kin, e: f64, up: [bool; 2]) -> Eval {
        match *self {
            Law::Inactive => Eval::default(),
            Law::BoucWen { kappa, law } => {
                let (wd, wdd, z, zd) = law.rates([k.d, k.v, k.a], e, sign(up[0]), sign(up[1]));
                Eval {
                    f: kappa * e,
                    fd: kappa * wd,
                    fdd: kappa * wdd,
                    rate: wd,
                    rate2: wdd,
                    s: [k.v, z],
                    sd: [k.a, zd],
                }
            }
            Law::Damage { k0, c, law } => {
                let (d, dd) = (l.d, l.dd);
                let rate = c * k.v * k.v;
                let rate2 = 2.0 * c * k.v * k.a;
                // d'' = −d'/E_ref.
                let d2 = -dd / law.energy_ref;
                Eval {
                    f: -k0 * d * k.d,
                    fd: -k0 * (dd * rate * k.d + d * k.v),
                    fdd: -k0 * ((d2 * rate * rate + dd * rate2) * k.d + 2.0 * dd * rate * k.v + d * k.a),
                    rate,
                    rate2,
                    ..Eval::default()
                }
            }
        }
    }

    /// The state after a piece, kept admissible: dissipated energy never
    /// decreases. (The Hermite quadrature of Ė = C δ̇² ≥ 0 can step slightly
    /// below E(0) when δ̇ starts from 0 like t^k, k > 3; the clamp changes E
    /// by less than the local truncation error, so the order is kept.)
    pub fn admissible(&self, e0: f64, e1: f64) -> f64 {
        match self {
            Law::Damage { .. } => e1.max(e0),
            _ => e1,
        }
    }

    /// True when the law has kinks to locate.
    pub fn has_events(&self) -> bool {
        matches!(self, Law::BoucWen { .. })
    }
}

/// The linear part over one piece, as the elements see it.
pub(crate) trait Piece<const NH: usize> {
    /// Kinematics of every element at the end of the piece, given the
    /// elements' forces F and rates Ḟ there (affine in them).
    fn end(&self, f: &[f64; NH], fd: &[f64; NH]) -> [Kin; NH];
    /// Piece length minus the length its discretisation was made for
    /// (a cache reuse): the piece is solved over the latter and extended by
    /// this to first order.
    fn residual(&self) -> f64 {
        0.0
    }
}

/// The linear system the elements act on.
pub(crate) trait System<const NH: usize> {
    /// Its state.
    type State: Copy;
    /// One piece of it.
    type Piece: Piece<NH>;
    /// δ and δ̇ of every element in state `x` (δ̈ left 0).
    fn deformation(&self, x: &Self::State) -> [Kin; NH];
    /// δ̈ of every element in state `x` when the elements push with `f`.
    fn acceleration(&self, x: &Self::State, f: &[f64; NH]) -> [f64; NH];
    /// The piece of length `len` from `x0`, with the start forces and rates.
    fn piece(&mut self, x0: &Self::State, len: f64, f0: &[f64; NH], fd0: &[f64; NH]) -> Self::Piece;
    /// The state at the end of `p` for end forces `f1` and rates `fd1`.
    fn finish(&self, p: &Self::Piece, f1: &[f64; NH], fd1: &[f64; NH]) -> Self::State;
}
