//! The building's linear model in relative coordinates, and its [`System`]
//! for the hysteretic integrator (its exact discretisation: `disc.rs`; for
//! a sub-step whose length differs from the last one's: `varying.rs`).
//!
//! State X = \[u_1..u_10, u̇_1..u̇_10\] (u_i = x_i − Y_t; unused floors stay
//! 0): Ẋ = A X + b_a Ÿ_t + Σ_j b_j F_j, where F_j is storey j's hysteretic
//! force (added to its shear V_j).

use super::disc::{Disc, Ends};
use super::short::{cut_piece, Sparse};
use super::varying::Varying;
use super::{Building, MAX_STOREYS};
use crate::discretise::canonical;
use crate::element::{Kin, Law, Piece, System};
use nalgebra::{SMatrix, SVector};
use std::array::from_fn;
use std::sync::Arc;

pub(super) const M: usize = MAX_STOREYS;
pub(super) const NS: usize = 2 * M;
/// The relative state.
pub(crate) type BVec = SVector<f64, NS>;
pub(super) type BMat = SMatrix<f64, NS, NS>;

/// Largest ‖A‖·h handed to the matrix exponential (as the plant's check).
const MAX_SCALED_NORM: f64 = 1e15;

/// The model matrices, padded to [`MAX_STOREYS`].
#[derive(Clone, Debug)]
pub(crate) struct BuildingModel {
    pub(super) n: usize,
    pub(super) a: BMat,
    pub(super) b_a: BVec,
    /// b_j: where storey j's hysteretic force acts (−1/m_j on floor j, +1/m_{j−1} below).
    pub(super) b_f: [BVec; M],
    /// Each storey's law ([`Law::Inactive`] for linear and unused storeys).
    pub laws: [Law; M],
    /// ‖B‖₁ of the balanced A, a bound of its spectral radius (for the
    /// series of varying steps, [`super::varying`]).
    pub(super) norm1: f64,
    /// A's nonzeros, and those of the balanced B = D⁻¹ A D with diag D.
    pub(super) sparse: Sparse,
    pub(super) balanced: Sparse,
    pub(super) scale: BVec,
}

impl BuildingModel {
    pub fn new(cfg: &Building) -> Result<BuildingModel, String> {
        let s = &cfg.storeys;
        let n = s.len();
        let mut a = BMat::zeros();
        let mut b_a = BVec::zeros();
        let mut b_f = [BVec::zeros(); M];
        for i in 0..n {
            a[(i, M + i)] = 1.0;
            b_a[M + i] = -1.0;
            // m_i ü_i = V_{i+1} − V_i, V_i = k_i (u_i − u_{i−1}) + c_i (u̇_i − u̇_{i−1}).
            let m = s[i].mass;
            let (k, c) = (s[i].stiffness, s[i].damping);
            a[(M + i, i)] -= k / m;
            a[(M + i, M + i)] -= c / m;
            if i > 0 {
                a[(M + i, i - 1)] += k / m;
                a[(M + i, M + i - 1)] += c / m;
            }
            if i + 1 < n {
                let (k1, c1) = (s[i + 1].stiffness, s[i + 1].damping);
                a[(M + i, i)] -= k1 / m;
                a[(M + i, M + i)] -= c1 / m;
                a[(M + i, i + 1)] += k1 / m;
                a[(M + i, M + i + 1)] += c1 / m;
            }
            b_f[i][M + i] = -1.0 / m;
            if i > 0 {
                b_f[i][M + i - 1] = 1.0 / s[i - 1].mass;
            }
        }
        // The largest rate, and the floor (1-based) whose row of A holds it, so
        // that the refusal names the parameters that cause it.
        let (norm, floor) = (0..n).fold((0.0_f64, 1), |(best, f), i| {
            let row = (0..2 * M).fold(0.0_f64, |x, j| x.max(a[(M + i, j)].abs()));
            if row > best || (!row.is_finite() && best.is_finite()) || row.is_nan() {
                (row, i + 1)
            } else {
                (best, f)
            }
        });
        if !norm.is_finite() || norm * super::BUILDING_MAX_INTERNAL_STEP * NS as f64 > MAX_SCALED_NORM {
            let above = if floor < n { format!(", k_{0}, c_{0}", floor + 1) } else { String::new() };
            return Err(format!(
                "the storeys give the building a rate of {norm:e} 1/s at floor {floor}, too stiff to integrate; check m_{floor}, k_{floor}, c_{floor}{above}"
            ));
        }
        let laws = from_fn(|i| match s.get(i).and_then(|s| s.hysteresis.map(|law| (s.stiffness, law))) {
            Some((k, law)) => Law::BoucWen { kappa: (1.0 - law.alpha) * k, law },
            None => Law::Inactive,
        });
        let (b, scale) = crate::linalg::balance(&a);
        let norm1 = b.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
        let (sparse, balanced) = (Sparse::of(&a), Sparse::of(&b));
        Ok(BuildingModel { n, a, b_a, b_f, laws, norm1, sparse, balanced, scale })
    }

    /// True when some storey is hysteretic.
    pub fn hysteretic(&self) -> bool {
        self.laws.iter().any(|l| *l != Law::Inactive)
    }

    /// The relative state for absolute floors (x, ẋ) and table (y, v).
    pub fn relative(&self, x: &[f64; M], xd: &[f64; M], y: f64, v: f64) -> BVec {
        let mut u = BVec::zeros();
        for i in 0..self.n {
            u[i] = x[i] - y;
            u[M + i] = xd[i] - v;
        }
        u
    }

    /// (δ_i, δ̇_i) of state `u`, and δ̈_i of its derivative `ud`.
    pub(super) fn kin(&self, u: &BVec, ud: &BVec) -> [Kin; M] {
        from_fn(|i| {
            if i >= self.n {
                Kin::default()
            } else if i == 0 {
                Kin { d: u[0], v: u[M], a: ud[M] }
            } else {
                Kin { d: u[i] - u[i - 1], v: u[M + i] - u[M + i - 1], a: ud[M + i] - ud[M + i - 1] }
            }
        })
    }

    /// Storeys with hysteresis.
    pub(super) fn active(&self) -> impl Iterator<Item = usize> + '_ {
        (0..M).filter(|&j| self.laws[j] != Law::Inactive)
    }
}

/// The discretisation of the last sub-step length, and the quanta of
/// varying sub-steps.
/// A clone shares both (an entry depends on the step length alone, so
/// sharing changes no bits).
#[derive(Clone, Debug, Default)]
pub(crate) struct StepCache {
    last: Option<Arc<Disc>>,
    pub(super) varying: Varying,
}

/// The building over one sub-step with the table acceleration held.
pub(crate) struct BuildingSystem<'a> {
    m: &'a BuildingModel,
    cache: &'a mut StepCache,
    step: f64,
    acc: f64,
    /// The sub-step's length differs from the last one's: it takes the
    /// quantized exponential and the series over the rest ([`super::varying`]).
    varying: bool,
}

/// One piece: X(L) = y + Σ_j (h01_j F_j(L) + h11_j Ḟ_j(L)).
pub(crate) struct BuildingPiece {
    pub(super) ends: EndsOf,
    pub(super) dh: f64,
    pub(super) y: BVec,
    pub(super) base: [Kin; M],
}

/// A piece's [`Ends`]: those of an exponential, or its own (a varying step's).
pub(crate) enum EndsOf {
    Disc(Arc<Disc>),
    Own(Box<Ends>),
}

impl EndsOf {
    pub(super) fn get(&self) -> &Ends {
        match self {
            EndsOf::Disc(d) => &d.ends,
            EndsOf::Own(e) => e,
        }
    }
}

impl<'a> BuildingSystem<'a> {
    pub fn new(
        m: &'a BuildingModel,
        cache: &'a mut StepCache,
        step: f64,
        acc: f64,
        varying: bool,
    ) -> BuildingSystem<'a> {
        BuildingSystem { m, cache, step, acc, varying }
    }

    /// The sub-step's discretisation, and its length's residual. As the
    /// plant's cache, it is computed at the canonical length of the step
    /// (which depends on the length alone), so a restored building, whose
    /// cache starts empty, continues bit for bit. A piece cut at a sign
    /// change gets a fresh one where the Taylor chains of `short.rs` cannot
    /// serve it (its length never recurs).
    fn disc(&mut self, len: f64) -> (Arc<Disc>, f64) {
        if len != self.step {
            return (Arc::new(Disc::new(self.m, len)), 0.0);
        }
        let hc = canonical(len);
        match &self.cache.last {
            Some(d) if d.h == hc => (d.clone(), len - hc),
            _ => {
                let d = Arc::new(Disc::new(self.m, hc));
                self.cache.last = Some(d.clone());
                (d, len - hc)
            }
        }
    }

    /// Ẋ for state `u` and storey forces `f`.
    fn xdot(&self, u: &BVec, f: &[f64; M]) -> BVec {
        let mut xd = self.m.a * u + self.m.b_a * self.acc;
        for j in self.m.active() {
            xd.axpy(f[j], &self.m.b_f[j], 1.0);
        }
        xd
    }

    /// The sub-step of a building without hysteresis: exact.
    pub fn linear_step(&mut self, u: &BVec) -> BVec {
        if self.varying {
            if let Some(u1) = self.cache.varying.linear_step(self.m, self.step, u, self.acc) {
                return u1;
            }
        }
        let (d, dh) = self.disc(self.step);
        let mut u1 = d.phi * u + d.g_a * self.acc;
        if dh != 0.0 {
            let xd = self.xdot(&u1, &[0.0; M]);
            u1.axpy(dh, &xd, 1.0);
        }
        u1
    }
}

impl Piece<M> for BuildingPiece {
    fn end(&self, f: &[f64; M], fd: &[f64; M]) -> [Kin; M] {
        let mut k = self.base;
        let e = self.ends.get();
        for j in 0..M {
            if f[j] == 0.0 && fd[j] == 0.0 {
                continue;
            }
            for (i, ki) in k.iter_mut().enumerate() {
                let (p, q) = (e.p01[j][i], e.p11[j][i]);
                ki.d += p.d * f[j] + q.d * fd[j];
                ki.v += p.v * f[j] + q.v * fd[j];
                ki.a += p.a * f[j] + q.a * fd[j];
            }
        }
        k
    }
    fn residual(&self) -> f64 {
        self.dh
    }
}

impl System<M> for BuildingSystem<'_> {
    type State = BVec;
    type Piece = BuildingPiece;

    fn deformation(&self, u: &BVec) -> [Kin; M] {
        self.m.kin(u, &BVec::zeros())
    }

    fn acceleration(&self, u: &BVec, f: &[f64; M]) -> [f64; M] {
        let k = self.m.kin(u, &self.xdot(u, f));
        from_fn(|i| k[i].a)
    }

    fn piece(&mut self, u0: &BVec, len: f64, f0: &[f64; M], fd0: &[f64; M]) -> BuildingPiece {
        // A piece cut at a sign change, whose length never recurs, from the
        // Taylor chains (a new exponential of the 20 × 20 A cost 15 times as
        // much, and a Bouc–Wen storey cuts a piece at every reversal); a
        // varying sub-step from its quantum.
        let p = if len != self.step {
            cut_piece(self.m, len, u0, self.acc, f0, fd0)
        } else if self.varying {
            self.cache.varying.piece(self.m, len, u0, self.acc, f0, fd0)
        } else {
            None
        };
        if let Some(p) = p {
            return p;
        }
        let (d, dh) = self.disc(len);
        let mut y = d.phi * u0 + d.g_a * self.acc;
        for j in self.m.active() {
            y.axpy(f0[j], &d.h00[j], 1.0);
            y.axpy(fd0[j], &d.h10[j], 1.0);
        }
        let base = self.m.kin(&y, &(self.m.a * y + self.m.b_a * self.acc));
        BuildingPiece { ends: EndsOf::Disc(d), dh, y, base }
    }

    fn finish(&self, p: &BuildingPiece, f1: &[f64; M], fd1: &[f64; M]) -> BVec {
        let mut u1 = p.y;
        let e = p.ends.get();
        for j in self.m.active() {
            u1.axpy(f1[j], &e.h01[j], 1.0);
            u1.axpy(fd1[j], &e.h11[j], 1.0);
        }
        if p.dh != 0.0 {
            let xd = self.xdot(&u1, f1);
            u1.axpy(p.dh, &xd, 1.0);
        }
        u1
    }
}
