//! The element integrator: pieces solved by fixed-point iteration, halved
//! where the iteration does not contract, cut at the sign changes of the
//! switching functions (the scheme is described in [`super`]).

use super::{sign, Anchor, ElementState, Eval, Law, Local, Piece, System};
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
