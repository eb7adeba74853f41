//! Pieces of the building without an exponential: A's nonzeros, and a
//! piece cut from a varying sub-step by the Taylor chains of
//! [`crate::taylor`].

use super::step::{BMat, BVec, BuildingModel, BuildingPiece, M, NS};
use super::varying::assemble;
use crate::taylor::{chain_terms, free_chain, weight_chain};

/// The nonzeros of A (or of the balanced B = D⁻¹ A D, which has A's
/// pattern): each u_i row's entry on u̇_i (1 for A), and each u̇_i row's on
/// the u and u̇ of floors i − 1, i, i + 1.
#[derive(Clone, Debug)]
pub(crate) struct Sparse {
    top: [f64; M],
    /// (u below, u on, u above, u̇ below, u̇ on, u̇ above).
    tri: [[f64; 6]; M],
}

impl Sparse {
    pub(super) fn of(a: &BMat) -> Sparse {
        let tri = std::array::from_fn(|i| {
            let at = |c: Option<usize>| c.filter(|&c| c < NS).map_or(0.0, |c| a[(M + i, c)]);
            let (lo, up) = (i.checked_sub(1), (i + 1 < M).then_some(i + 1));
            [at(lo), at(Some(i)), at(up), at(lo.map(|j| M + j)), at(Some(M + i)), at(up.map(|j| M + j))]
        });
        Sparse { top: std::array::from_fn(|i| a[(i, M + i)]), tri }
    }

    /// The matrix times `y`.
    pub(super) fn times(&self, y: &BVec) -> BVec {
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
            r[i] = self.top[i] * v[i];
            r[M + i] = acc;
        }
        r
    }
}

impl BuildingModel {
    /// A y through A's nonzeros.
    pub(super) fn flow(&self, y: &BVec) -> BVec {
        self.sparse.times(y)
    }
}

/// A piece of length `len` cut from a varying sub-step (at a sign change;
/// its length never recurs), by the Taylor chains of [`crate::taylor`] in
/// the balanced coordinates instead of a new exponential; `None` when
/// ‖B‖₁ len > 1 (0.02 for a 0.2 ms piece of ten 6.6 Hz storeys).
pub(super) fn cut_piece(
    m: &BuildingModel,
    len: f64,
    u0: &BVec,
    acc: f64,
    f0: &[f64; M],
    fd0: &[f64; M],
) -> Option<BuildingPiece> {
    let k = chain_terms(m.norm1 * len)?;
    let d = &m.scale;
    let b = |t: &BVec| m.balanced.times(t);
    let y = free_chain(b, u0.component_div(d), m.b_a.component_div(d) * acc, len, k).component_mul(d);
    let weights = m.active().map(|j| (j, weight_chain(b, m.b_f[j].component_div(d), d, len, k)));
    Some(assemble(m, y, acc, f0, fd0, weights))
}
