//! The integrator shared by every element with an internal state: the
//! Bouc–Wen spring and the energy-damaged specimen, on the table (the plant)
//! or in a storey (the building), or under a prescribed deformation.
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

use crate::bouc_wen::BoucWen;
use crate::damage::EnergyDamage;
use serde::{Deserialize, Serialize};
use std::array::from_fn;

/// Relative tolerance of the fixed-point iteration.
const TOL: f64 = 1e-14;
/// Fixed-point iterations before a piece is halved.
const MAX_ITER: usize = 50;
/// Halvings of one piece before the advance fails.
const MAX_HALVINGS: usize = 20;
/// Pieces tried in one advance before it fails: a law that needs more is
/// stiffer than the step by orders of magnitude (a usual step tries 1 to
/// 10), and grinding on would hang the master instead of telling it.
const MAX_TRIALS: usize = 2000;
/// A sign change within this fraction of a step from its start flips the
/// branch without integrating the sliver.
const FLIP_NOW: f64 = 1e-9;
/// A sign change within this fraction of a piece from its end ends the piece.
const END_TOL: f64 = 1e-9;
/// Re-locations of one sign change on successively shorter pieces.
const MAX_REFINE: usize = 4;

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
            (Law::Damage { law, .. }, None) => {
                let (d0, dd0) = law.damage(e0);
                Anchor { e0, d0, dd0 }
            }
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
                let (wd, wdd, z, zd) = law.rates(k, e, sign(up[0]), sign(up[1]));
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

/// End values of one piece.
struct Solved<const NH: usize> {
    e: [f64; NH],
    f: [f64; NH],
    fd: [f64; NH],
    ev: [Eval; NH],
    converged: bool,
}

/// Every element's [`Eval`] in state `x`.
fn start<const NH: usize, S: System<NH>>(
    sys: &S,
    laws: &[Law; NH],
    anchors: &[Anchor; NH],
    x: &S::State,
    el: &[ElementState; NH],
) -> [Eval; NH] {
    let mut k = sys.deformation(x);
    let l: [Local; NH] = from_fn(|j| laws[j].local(&anchors[j], el[j].e));
    let f: [f64; NH] = from_fn(|j| laws[j].force_at(&l[j], k[j].d, el[j].e));
    let a = sys.acceleration(x, &f);
    from_fn(|j| {
        k[j].a = a[j];
        laws[j].eval(&l[j], k[j], el[j].e, el[j].up)
    })
}

/// The fixed-point iteration for the end values of a piece of length `len`.
fn solve<const NH: usize, P: Piece<NH>>(
    laws: &[Law; NH],
    anchors: &[Anchor; NH],
    piece: &P,
    len: f64,
    el: &[ElementState; NH],
    ev0: &[Eval; NH],
) -> Solved<NH> {
    // Explicit Taylor predictor, second order.
    let half_sq = 0.5 * len * len;
    let mut e: [f64; NH] = from_fn(|j| el[j].e + len * ev0[j].rate + half_sq * ev0[j].rate2);
    let mut f: [f64; NH] = from_fn(|j| ev0[j].f + len * ev0[j].fd + half_sq * ev0[j].fdd);
    let mut fd: [f64; NH] = from_fn(|j| ev0[j].fd + len * ev0[j].fdd);
    let mut l: [Local; NH] = from_fn(|j| laws[j].local(&anchors[j], e[j]));
    // 1/(TOL × scale) of each element's e and F, fixed for the piece so that
    // the convergence test needs no division inside the iteration.
    let unit = |x: [f64; 3]| 1.0 / (TOL * x[0].abs().max(x[1].abs()).max(x[2].abs()));
    let inv_e: [f64; NH] = from_fn(|j| unit([el[j].e, e[j], len * ev0[j].rate]));
    let inv_f: [f64; NH] = from_fn(|j| unit([ev0[j].f, f[j], len * ev0[j].fd]));
    let mut ev = *ev0;
    // Largest change of the last iteration, in units of TOL × scale.
    let mut last = f64::INFINITY;
    for _ in 0..MAX_ITER {
        let k = piece.end(&f, &fd);
        ev = from_fn(|j| laws[j].eval(&l[j], k[j], e[j], el[j].up));
        let mut change: f64 = 0.0;
        for j in 0..NH {
            let e0 = el[j].e;
            let e_new = laws[j].admissible(
                e0,
                e0 + 0.5 * len * (ev0[j].rate + ev[j].rate) + len * len / 12.0 * (ev0[j].rate2 - ev[j].rate2),
            );
            l[j] = laws[j].local(&anchors[j], e_new);
            let f_new = laws[j].force_at(&l[j], k[j].d, e_new);
            change = change.max(relative(e_new - e[j], inv_e[j])).max(relative(f_new - f[j], inv_f[j]));
            e[j] = e_new;
            f[j] = f_new;
            fd[j] = ev[j].fd;
        }
        // Converged when the change, or the error estimate of a contracting
        // iteration, θ/(1 − θ) × change with θ = change/last (Hairer &
        // Wanner, Solving ODEs II, §IV.8), is within TOL.
        if change <= 1.0 || (last.is_finite() && change < 0.5 * last && change * change <= last - change) {
            // Infinite iterates make no change relative to an infinite scale.
            let finite = e.iter().chain(&f).chain(&fd).all(|x| x.is_finite());
            return Solved { e, f, fd, ev, converged: finite };
        }
        last = change;
    }
    Solved { e, f, fd, ev, converged: false }
}

/// |`delta`| × `inv`, `inv` = 1/(TOL × scale) (0 for no change, ∞ for a
/// change of a quantity whose scale is 0, and for a change that is not a
/// number: `f64::max` would drop a NaN, and a NaN iterate would pass).
fn relative(delta: f64, inv: f64) -> f64 {
    if delta == 0.0 {
        0.0
    } else if delta.is_nan() {
        f64::INFINITY
    } else {
        delta.abs() * inv
    }
}

/// First root in (0, len) of the cubic Hermite interpolant with p(0) = p0 > 0,
/// p'(0) = d0, p(len) = p1 < 0, p'(len) = d1: the first sign change among 8
/// sub-intervals, then bisection to rounding.
fn hermite_root(p0: f64, d0: f64, p1: f64, d1: f64, len: f64) -> f64 {
    let p = |t: f64| {
        let (t2, t3) = (t * t, t * t * t);
        (1.0 - 3.0 * t2 + 2.0 * t3) * p0
            + (t - 2.0 * t2 + t3) * len * d0
            + (3.0 * t2 - 2.0 * t3) * p1
            + (t3 - t2) * len * d1
    };
    const SCAN: usize = 8;
    let mut a = 0.0;
    for i in 1..=SCAN {
        let b = i as f64 / SCAN as f64;
        if p(b) <= 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if p(m) > 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            return 0.5 * (lo + hi) * len;
        }
        a = b;
    }
    len
}

/// The earliest sign change (time, element, switching function) of a piece
/// of length `len` that starts with `ev0` and ends with `ev1`.
fn first_crossing<const NH: usize>(
    laws: &[Law; NH],
    el: &[ElementState; NH],
    ev0: &[Eval; NH],
    ev1: &[Eval; NH],
    len: f64,
) -> Option<(f64, usize, usize)> {
    let mut best: Option<(f64, usize, usize)> = None;
    for j in (0..NH).filter(|&j| laws[j].has_events()) {
        for k in 0..2 {
            let s = sign(el[j].up[k]);
            if s * ev1[j].s[k] >= 0.0 {
                continue;
            }
            let (p0, p1) = (s * ev0[j].s[k], s * ev1[j].s[k]);
            let theta = if p0 <= 0.0 { 0.0 } else { hermite_root(p0, s * ev0[j].sd[k], p1, s * ev1[j].sd[k], len) };
            if best.is_none_or(|b| theta < b.0) {
                best = Some((theta, j, k));
            }
        }
    }
    best
}

/// A piece whose iteration did not converge (or went non-finite) even when
/// halved [`MAX_HALVINGS`] times: the law is too stiff for the step here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Unconverged {
    /// Offset of the piece's start in the advance \[s\].
    pub at: f64,
    /// Length of the last piece tried \[s\].
    pub piece: f64,
}

/// Advances the system and its elements by `len`, cutting at sign changes.
/// Returns the number of branch changes, or where the iteration failed (the
/// state is then the one at that point, finite).
pub(crate) fn advance<const NH: usize, S: System<NH>>(
    sys: &mut S,
    laws: &[Law; NH],
    x: &mut S::State,
    el: &mut [ElementState; NH],
    len: f64,
) -> Result<usize, Unconverged> {
    let max_events = 4 * NH + 4;
    let mut events = 0;
    let mut remaining = len;
    // After a piece had to be halved, the next starts at twice that length
    // rather than at the whole remainder (a stiff stretch halves once, not
    // every piece). Never set where no piece is halved.
    let mut cap = f64::INFINITY;
    let mut trials = 0;
    'outer: while remaining > 0.0 {
        let anchors: [Anchor; NH] = from_fn(|j| laws[j].anchor(&el[j]));
        let ev0 = start(sys, laws, &anchors, x, el);
        let (f0, fd0): ([f64; NH], [f64; NH]) = (from_fn(|j| ev0[j].f), from_fn(|j| ev0[j].fd));
        let mut target = if cap < remaining { cap } else { remaining };
        let mut pending: Option<(usize, usize)> = None;
        let (mut refinements, mut halvings) = (0, 0);
        loop {
            let piece = sys.piece(x, target, &f0, &fd0);
            // The piece is integrated over the length its discretisation was
            // made for, then extended by the residual to first order (x in
            // `finish`, e below), once.
            let span = target - piece.residual();
            let sol = solve(laws, &anchors, &piece, span, el, &ev0);
            trials += 1;
            if trials > MAX_TRIALS {
                return Err(Unconverged { at: len - remaining, piece: target });
            }
            if !sol.converged {
                if halvings == MAX_HALVINGS {
                    return Err(Unconverged { at: len - remaining, piece: target });
                }
                halvings += 1;
                target *= 0.5;
                pending = None;
                continue;
            }
            if halvings > 0 {
                cap = 2.0 * target;
            }
            let crossing = if events < max_events { first_crossing(laws, el, &ev0, &sol.ev, span) } else { None };
            match crossing {
                Some((theta, j, k)) if theta <= FLIP_NOW * len => {
                    el[j].up[k] = !el[j].up[k];
                    events += 1;
                    continue 'outer;
                }
                Some((theta, j, k)) if theta < target * (1.0 - END_TOL) && refinements < MAX_REFINE => {
                    target = theta;
                    pending = Some((j, k));
                    refinements += 1;
                }
                at_end => {
                    *x = sys.finish(&piece, &sol.f, &sol.fd);
                    let dh = piece.residual();
                    for (j, e) in el.iter_mut().enumerate() {
                        e.e = sol.e[j] + dh * sol.ev[j].rate;
                        e.damage = laws[j].carried(&anchors[j], e.e);
                    }
                    remaining = if target == remaining { 0.0 } else { remaining - target };
                    let at_end = at_end.map(|(_, j, k)| (j, k));
                    for (j, k) in [pending, at_end.filter(|c| Some(*c) != pending)].into_iter().flatten() {
                        el[j].up[k] = !el[j].up[k];
                        events += 1;
                    }
                    if events >= max_events {
                        // Out of budget: take the branch the end state is on.
                        for j in (0..NH).filter(|&j| laws[j].has_events()) {
                            for k in 0..2 {
                                if sign(el[j].up[k]) * sol.ev[j].s[k] < 0.0 {
                                    el[j].up[k] = !el[j].up[k];
                                }
                            }
                        }
                    }
                    continue 'outer;
                }
            }
        }
    }
    Ok(events)
}

/// A single element under a prescribed deformation (see
/// [`crate::BoucWenSpring`]); the state is the time.
pub(crate) struct Prescribed<'a> {
    /// \[δ, δ̇, δ̈\] at absolute time t.
    pub motion: &'a dyn Fn(f64) -> [f64; 3],
    /// Pieces integrated (trial pieces included).
    pub pieces: u64,
}

/// The end of a prescribed piece.
pub(crate) struct PrescribedPiece {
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
