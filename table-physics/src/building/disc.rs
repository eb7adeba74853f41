//! The building's exact discretisation over one length: Van Loan's
//! augmented exponential, with the Hermite weights of every hysteretic
//! storey's force.

use super::step::{BMat, BVec, BuildingModel, M};
use crate::element::Kin;
use nalgebra::DMatrix;

/// Exact discretisation over one length, with the Hermite weights of every
/// hysteretic storey's force and their projections on the storeys' kinematics.
#[derive(Clone, Debug)]
pub(crate) struct Disc {
    pub(super) h: f64,
    pub(super) phi: BMat,
    pub(super) g_a: BVec,
    pub(super) h00: [BVec; M],
    pub(super) h10: [BVec; M],
    pub(super) ends: Ends,
}

/// What multiplies the storey forces at the end of a piece: the weights
/// h01 (per F_j(L)) and h11 (per Ḟ_j(L)), and their projections on the
/// storeys' kinematics.
#[derive(Clone, Debug)]
pub(crate) struct Ends {
    pub(super) h01: [BVec; M],
    pub(super) h11: [BVec; M],
    /// p01\[j\]\[i\]: storey i's (δ, δ̇, δ̈) at the end per unit F_j(h); p11 per unit Ḟ_j(h).
    pub(super) p01: [[Kin; M]; M],
    pub(super) p11: [[Kin; M]; M],
}

impl Default for Ends {
    fn default() -> Self {
        Ends {
            h01: [BVec::zeros(); M],
            h11: [BVec::zeros(); M],
            p01: [[Kin::default(); M]; M],
            p11: [[Kin::default(); M]; M],
        }
    }
}

impl Disc {
    /// Van Loan's augmented exponential on the n active floors: the held
    /// table acceleration and, per hysteretic storey, a cubic force input
    /// (as the plant's `Discretisation`).
    pub(super) fn new(m: &BuildingModel, h: f64) -> Disc {
        let n = m.n;
        let ns = 2 * n;
        let act: Vec<usize> = m.active().collect();
        let size = ns + 1 + 4 * act.len();
        // Compact index of padded state index p.
        let idx = |p: usize| if p < M { p } else { n + p - M };
        let padded = |c: usize| if c < n { c } else { M + c - n };
        let mut aug = DMatrix::<f64>::zeros(size, size);
        for r in 0..ns {
            for c in 0..ns {
                aug[(r, c)] = m.a[(padded(r), padded(c))] * h;
            }
            aug[(r, ns)] = m.b_a[padded(r)] * h;
        }
        for (q, &j) in act.iter().enumerate() {
            let o = ns + 1 + 4 * q;
            for r in 0..ns {
                aug[(r, o + 3)] = m.b_f[j][padded(r)] * h;
            }
            aug[(o + 3, o + 2)] = 1.0;
            aug[(o + 2, o + 1)] = 1.0;
            aug[(o + 1, o)] = 1.0;
        }
        let e = aug.exp();
        let col = |c: usize| -> BVec {
            BVec::from_fn(|p, _| if p < n || (M..M + n).contains(&p) { e[(idx(p), c)] } else { 0.0 })
        };
        let mut d = Disc {
            h,
            phi: BMat::from_fn(|r, c| {
                let ok = |p: usize| p < n || (M..M + n).contains(&p);
                if ok(r) && ok(c) {
                    e[(idx(r), idx(c))]
                } else {
                    0.0
                }
            }),
            g_a: col(ns),
            h00: [BVec::zeros(); M],
            h10: [BVec::zeros(); M],
            ends: Ends::default(),
        };
        for (q, &j) in act.iter().enumerate() {
            let o = ns + 1 + 4 * q;
            let (w0, w1, w2, w3) = (col(o + 3), col(o + 2), col(o + 1) * 2.0, col(o) * 6.0);
            d.h00[j] = w0 - w2 * 3.0 + w3 * 2.0;
            d.h10[j] = (w1 - w2 * 2.0 + w3) * h;
            let e = &mut d.ends;
            e.h01[j] = w2 * 3.0 - w3 * 2.0;
            e.h11[j] = (w3 - w2) * h;
            // δ̈ of x(h) = … + h01 F(h): A h01 F(h) + b_j F(h).
            e.p01[j] = m.kin(&e.h01[j], &(m.a * e.h01[j] + m.b_f[j]));
            e.p11[j] = m.kin(&e.h11[j], &(m.a * e.h11[j]));
        }
        d
    }
}
