//! The building's linear model in relative coordinates, its exact
//! discretisation, and its [`System`] for the hysteretic integrator.
//!
//! State X = \[u_1..u_10, u̇_1..u̇_10\] (u_i = x_i − Y_t; unused floors stay
//! 0): Ẋ = A X + b_a Ÿ_t + Σ_j b_j F_j, where F_j is storey j's hysteretic
//! force (added to its shear V_j).

use super::{Building, MAX_STOREYS};
use crate::discretise::canonical;
use crate::element::{Kin, Law, Piece, System};
use nalgebra::{DMatrix, SMatrix, SVector};
use std::array::from_fn;
use std::sync::Arc;

const M: usize = MAX_STOREYS;
const NS: usize = 2 * M;
/// The relative state.
pub(crate) type BVec = SVector<f64, NS>;
type BMat = SMatrix<f64, NS, NS>;

/// Largest ‖A‖·h handed to the matrix exponential (as the plant's check).
const MAX_SCALED_NORM: f64 = 1e15;

/// The model matrices, padded to [`MAX_STOREYS`].
#[derive(Clone, Debug)]
pub(crate) struct BuildingModel {
    n: usize,
    a: BMat,
    b_a: BVec,
    /// b_j: where storey j's hysteretic force acts (−1/m_j on floor j, +1/m_{j−1} below).
    b_f: [BVec; M],
    /// Each storey's law ([`Law::Inactive`] for linear and unused storeys).
    pub laws: [Law; M],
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
        Ok(BuildingModel { n, a, b_a, b_f, laws })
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
    fn kin(&self, u: &BVec, ud: &BVec) -> [Kin; M] {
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
    fn active(&self) -> impl Iterator<Item = usize> + '_ {
        (0..M).filter(|&j| self.laws[j] != Law::Inactive)
    }
}

/// Exact discretisation over one length, with the Hermite weights of every
/// hysteretic storey's force and their projections on the storeys' kinematics.
#[derive(Debug)]
pub(crate) struct Disc {
    h: f64,
    phi: BMat,
    g_a: BVec,
    h00: [BVec; M],
    h10: [BVec; M],
    h01: [BVec; M],
    h11: [BVec; M],
    /// p01\[j\]\[i\]: storey i's (δ, δ̇, δ̈) at the end per unit F_j(h); p11 per unit Ḟ_j(h).
    p01: [[Kin; M]; M],
    p11: [[Kin; M]; M],
}

impl Disc {
    /// Van Loan's augmented exponential on the n active floors: the held
    /// table acceleration and, per hysteretic storey, a cubic force input
    /// (as the plant's `Discretisation`).
    fn new(m: &BuildingModel, h: f64) -> Disc {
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
            h01: [BVec::zeros(); M],
            h11: [BVec::zeros(); M],
            p01: [[Kin::default(); M]; M],
            p11: [[Kin::default(); M]; M],
        };
        for (q, &j) in act.iter().enumerate() {
            let o = ns + 1 + 4 * q;
            let (w0, w1, w2, w3) = (col(o + 3), col(o + 2), col(o + 1) * 2.0, col(o) * 6.0);
            d.h00[j] = w0 - w2 * 3.0 + w3 * 2.0;
            d.h10[j] = (w1 - w2 * 2.0 + w3) * h;
            d.h01[j] = w2 * 3.0 - w3 * 2.0;
            d.h11[j] = (w3 - w2) * h;
            // δ̈ of x(h) = … + h01 F(h): A h01 F(h) + b_j F(h).
            d.p01[j] = m.kin(&d.h01[j], &(m.a * d.h01[j] + m.b_f[j]));
            d.p11[j] = m.kin(&d.h11[j], &(m.a * d.h11[j]));
        }
        d
    }
}

/// The discretisation of the last sub-step length.
#[derive(Clone, Debug, Default)]
pub(crate) struct StepCache(Option<Arc<Disc>>);

/// The building over one sub-step with the table acceleration held.
pub(crate) struct BuildingSystem<'a> {
    m: &'a BuildingModel,
    cache: &'a mut StepCache,
    step: f64,
    acc: f64,
}

/// One piece: X(L) = y + Σ_j (h01_j F_j(L) + h11_j Ḟ_j(L)).
pub(crate) struct BuildingPiece {
    d: Arc<Disc>,
    dh: f64,
    y: BVec,
    base: [Kin; M],
}

impl<'a> BuildingSystem<'a> {
    pub fn new(m: &'a BuildingModel, cache: &'a mut StepCache, step: f64, acc: f64) -> BuildingSystem<'a> {
        BuildingSystem { m, cache, step, acc }
    }

    /// The sub-step's discretisation, and its length's residual. As the
    /// plant's cache, it is computed at the canonical length of the step
    /// (which depends on the length alone), so a restored building, whose
    /// cache starts empty, continues bit for bit. Pieces cut at sign changes
    /// get a fresh one (their lengths never recur).
    fn disc(&mut self, len: f64) -> (Arc<Disc>, f64) {
        if len != self.step {
            return (Arc::new(Disc::new(self.m, len)), 0.0);
        }
        let hc = canonical(len);
        match &self.cache.0 {
            Some(d) if d.h == hc => (d.clone(), len - hc),
            _ => {
                let d = Arc::new(Disc::new(self.m, hc));
                self.cache.0 = Some(d.clone());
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
        for j in 0..M {
            if f[j] == 0.0 && fd[j] == 0.0 {
                continue;
            }
            for (i, ki) in k.iter_mut().enumerate() {
                let (p, q) = (self.d.p01[j][i], self.d.p11[j][i]);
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
        let (d, dh) = self.disc(len);
        let mut y = d.phi * u0 + d.g_a * self.acc;
        for j in self.m.active() {
            y.axpy(f0[j], &d.h00[j], 1.0);
            y.axpy(fd0[j], &d.h10[j], 1.0);
        }
        let base = self.m.kin(&y, &(self.m.a * y + self.m.b_a * self.acc));
        BuildingPiece { d, dh, y, base }
    }

    fn finish(&self, p: &BuildingPiece, f1: &[f64; M], fd1: &[f64; M]) -> BVec {
        let mut u1 = p.y;
        for j in self.m.active() {
            u1.axpy(f1[j], &p.d.h01[j], 1.0);
            u1.axpy(fd1[j], &p.d.h11[j], 1.0);
        }
        if p.dh != 0.0 {
            let xd = self.xdot(&u1, f1);
            u1.axpy(p.dh, &xd, 1.0);
        }
        u1
    }
}
