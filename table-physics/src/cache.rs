//! The plant's cache of discretisations.
//!
//! A step h is served by the matrix exponential of its canonical step h_c
//! ([`canonical`]), extended to first order by dh = h − h_c:
//! x(h) = x(h_c) + dh ẋ(h_c). The extension is folded into the weights once
//! per distinct h (the *exact* entries), from the slopes dx/dh kept with the
//! canonical entry, so that a step costs one matrix-vector product. Entries
//! depend on h alone, never on what the cache held before, so a restored
//! plant (empty cache) continues bit for bit.

use crate::discretise::{canonical, Discretisation};
use crate::model::{mat_vec, LinearModel, Mat, Vec9, E_B, N, V_B};
use crate::taylor::Balanced;

/// Step sizes kept, of each kind.
const SLOTS: usize = 4;

/// d/dh of the end state per unit of each input of a [`Discretisation`]:
/// ẋ(h) = A x(h) + b_v V + b_f F(h).
#[derive(Clone, Debug)]
struct Slope {
    phi: Mat,
    g_v: Vec9,
    g_f: Vec9,
    h00: Vec9,
    h10: Vec9,
    h01: Vec9,
    h11: Vec9,
}

/// The specimen deflection's kinematics (δ, δ̇, δ̈) at the end of a step per
/// unit of each input: rows e_EB, e_VB and row V_B of A applied to the
/// weights (δ̈ without the direct input terms b_v V + b_f F).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Projection {
    /// Per unit of each initial state.
    pub phi: [[f64; N]; 3],
    pub g_v: [f64; 3],
    pub h00: [f64; 3],
    pub h10: [f64; 3],
    pub h01: [f64; 3],
    pub h11: [f64; 3],
}

impl Projection {
    /// (δ, δ̇, A_VB·w) of a state or weight vector `w`.
    pub fn of(m: &LinearModel, w: &Vec9) -> [f64; 3] {
        [w[E_B], w[V_B], (0..N).map(|i| m.a[(V_B, i)] * w[i]).sum()]
    }

    fn new(m: &LinearModel, d: &Discretisation) -> Projection {
        let cols: [[f64; 3]; N] = std::array::from_fn(|j| Projection::of(m, &d.phi.column(j).into_owned()));
        Projection {
            phi: std::array::from_fn(|k| std::array::from_fn(|j| cols[j][k])),
            g_v: Projection::of(m, &d.g_v),
            h00: Projection::of(m, &d.h00),
            h10: Projection::of(m, &d.h10),
            h01: Projection::of(m, &d.h01),
            h11: Projection::of(m, &d.h11),
        }
    }

    /// The three rows of the projection of Φ applied to `x`.
    pub fn phi_x(&self, x: &Vec9) -> [f64; 3] {
        self.phi.map(|row| (0..N).map(|j| row[j] * x[j]).sum())
    }
}

/// The discretisation at a canonical step, with what is derived from it.
#[derive(Clone, Debug)]
pub(crate) struct Canonical {
    pub d: Discretisation,
    slope: Slope,
    pub kin: Projection,
}

impl Canonical {
    fn new(m: &LinearModel, hc: f64) -> Canonical {
        let d = Discretisation::new(m, hc);
        let a = |w: &Vec9| mat_vec(&m.a, w);
        let slope = Slope {
            phi: m.a * d.phi,
            g_v: a(&d.g_v) + m.b_v,
            g_f: a(&d.g_f) + m.b_f,
            h00: a(&d.h00),
            h10: a(&d.h10),
            h01: a(&d.h01) + m.b_f,
            h11: a(&d.h11),
        };
        let kin = Projection::new(m, &d);
        Canonical { d, slope, kin }
    }

    /// The discretisation for h = h_c + `dh`, to first order in dh.
    fn extended(&self, dh: f64) -> Discretisation {
        let (d, s) = (&self.d, &self.slope);
        let ext = |w: &Vec9, sw: &Vec9| w + sw * dh;
        Discretisation {
            h: d.h + dh,
            phi: d.phi + s.phi * dh,
            g_v: ext(&d.g_v, &s.g_v),
            g_f: ext(&d.g_f, &s.g_f),
            h00: ext(&d.h00, &s.h00),
            h10: ext(&d.h10, &s.h10),
            h01: ext(&d.h01, &s.h01),
            h11: ext(&d.h11, &s.h11),
        }
    }
}

/// A few entries keyed by step size, least recently used replaced first.
#[derive(Clone, Debug)]
struct Lru<T> {
    slots: [Option<(f64, T)>; SLOTS],
    used: [u64; SLOTS],
    clock: u64,
    last: usize,
}

impl<T> Default for Lru<T> {
    fn default() -> Self {
        Lru { slots: std::array::from_fn(|_| None), used: [0; SLOTS], clock: 0, last: 0 }
    }
}

impl<T> Lru<T> {
    /// The slot holding `key`, filled by `make` on a miss.
    fn slot(&mut self, key: f64, make: impl FnOnce() -> T) -> usize {
        self.clock += 1;
        let holds = |s: &Option<(f64, T)>| s.as_ref().is_some_and(|(k, _)| *k == key);
        let i = if holds(&self.slots[self.last]) {
            self.last
        } else if let Some(i) = (0..SLOTS).find(|&i| holds(&self.slots[i])) {
            i
        } else {
            let i = (0..SLOTS).min_by_key(|&i| self.used[i]).unwrap_or(0);
            self.slots[i] = Some((key, make()));
            i
        };
        self.used[i] = self.clock;
        self.last = i;
        i
    }

    fn get(&self, i: usize) -> &T {
        match &self.slots[i] {
            Some((_, t)) => t,
            None => unreachable!("slot filled by `slot`"),
        }
    }
}

/// Canonical and exact discretisations, and the balanced model for short
/// pieces (see [`crate::taylor`]), held in place so that a step allocates
/// nothing; a clone shares the quanta of varying steps ([`crate::varying`]).
#[derive(Clone, Debug, Default)]
pub(crate) struct Cache {
    canonical: Lru<Canonical>,
    exact: Lru<Discretisation>,
    balanced: Option<Balanced>,
    varying: crate::varying::Varying,
}

impl Cache {
    /// The entry for the canonical step of `h`, and the residual
    /// dh = h − h_c that the caller extends by.
    pub fn canonical(&mut self, m: &LinearModel, h: f64) -> (&Canonical, f64) {
        let hc = canonical(h);
        let i = self.canonical.slot(hc, || Canonical::new(m, hc));
        (self.canonical.get(i), h - hc)
    }

    /// The state after a step `h` that differs from the last one (see
    /// [`crate::varying`]), with command `v` and extra force `f` held.
    pub fn varying_step(&mut self, m: &LinearModel, h: f64, x: &Vec9, v: f64, f: f64) -> Vec9 {
        let norm1 = self.balanced.get_or_insert_with(|| Balanced::new(m)).norm1();
        match self.varying.step(m, norm1, h, x, v, f) {
            Some(x1) => x1,
            None => {
                let d = self.exact(m, h);
                mat_vec(&d.phi, x) + d.g_v * v + d.g_f * f
            }
        }
    }

    /// The split of a varying step `h` ([`crate::varying`]) for a flow whose
    /// spectral radius is at most `scale` times the model's (the degrading
    /// specimen's changed stiffness); `None` when the series cannot serve it.
    pub fn varying_split(&mut self, m: &LinearModel, h: f64, scale: f64) -> Option<crate::varying::Split<'_>> {
        let norm1 = self.balanced.get_or_insert_with(|| Balanced::new(m)).norm1();
        self.varying.split(m, scale * norm1, h, false)
    }

    /// The split of a varying step `h` with the series of its Hermite
    /// weights (a specimen with an element), and the balanced model for the
    /// pieces the element cuts; the split is `None` when the series cannot
    /// serve `h`.
    pub fn varying_parts(&mut self, m: &LinearModel, h: f64) -> (Option<crate::varying::Split<'_>>, &Balanced) {
        let b = self.balanced.get_or_insert_with(|| Balanced::new(m));
        (self.varying.split(m, b.norm1(), h, true), b)
    }

    /// Exponentials the varying steps hold (tests).
    #[cfg(test)]
    pub fn varying_entries(&self) -> usize {
        self.varying.entries()
    }

    /// The discretisation for `h` itself (the canonical one, extended).
    pub fn exact(&mut self, m: &LinearModel, h: f64) -> &Discretisation {
        self.parts(m, h).1
    }

    /// [`Cache::canonical`] and [`Cache::exact`] together, and the balanced
    /// model of `m` for short pieces.
    pub fn parts(&mut self, m: &LinearModel, h: f64) -> (&Canonical, &Discretisation, f64, &Balanced) {
        let hc = canonical(h);
        let ci = self.canonical.slot(hc, || Canonical::new(m, hc));
        let c = self.canonical.get(ci);
        let ei = self.exact.slot(h, || c.extended(h - hc));
        let b = self.balanced.get_or_insert_with(|| Balanced::new(m));
        (c, self.exact.get(ei), h - hc, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> LinearModel {
        LinearModel::new(&crate::PlantParams::default(), &crate::SPECIMEN_6_6HZ.specimen())
    }

    /// Largest relative difference of the weights, each vector against its
    /// own largest entry (Φ column by column).
    fn rel(a: &Discretisation, b: &Discretisation) -> f64 {
        let v = |x: &Vec9, y: &Vec9| (x - y).amax() / y.amax();
        let cols = (0..N).map(|j| v(&a.phi.column(j).into_owned(), &b.phi.column(j).into_owned()));
        [(&a.g_v, &b.g_v), (&a.g_f, &b.g_f), (&a.h00, &b.h00), (&a.h10, &b.h10), (&a.h01, &b.h01), (&a.h11, &b.h11)]
            .iter()
            .map(|(x, y)| v(x, y))
            .chain(cols)
            .fold(0.0, f64::max)
    }

    /// The exact entry for 0.2 ms, extended from its canonical step by
    /// dh ≈ 2⁻³¹ h, against the exact composition: the canonical step, then
    /// dh with the end force held (as the elements' quadrature extends the
    /// state), each by the exponential: the same to rounding (2e-16; the
    /// neglected term is (dh |λ|max)²/2 ≈ 1e-19). The state weights Φ, g_v,
    /// g_f are also those of the exponential of the step itself, to that
    /// exponential's rounding (5e-14).
    #[test]
    fn exact_entry_extends_the_canonical_step() {
        let m = model();
        let h = 2e-4;
        let mut cache = Cache::default();
        let (c, dh) = cache.canonical(&m, h);
        let c = c.d.clone();
        assert!(dh != 0.0 && dh.abs() < h * 2f64.powi(-30), "dh = {dh:e}");
        let e = cache.exact(&m, h).clone();
        assert_eq!(e.h, h);
        let tail = Discretisation::new(&m, dh);
        let then = |w: &Vec9| mat_vec(&tail.phi, w);
        let truth = Discretisation {
            h,
            phi: tail.phi * c.phi,
            g_v: then(&c.g_v) + tail.g_v,
            g_f: then(&c.g_f) + tail.g_f,
            h00: then(&c.h00),
            h10: then(&c.h10),
            h01: then(&c.h01) + tail.g_f,
            h11: then(&c.h11),
        };
        let r = rel(&e, &truth);
        assert!(r < 1e-14, "relative difference {r:e}");
        let whole = Discretisation::new(&m, h);
        let v = |x: &Vec9, y: &Vec9| (x - y).amax() / y.amax();
        let r = (0..N)
            .map(|j| v(&e.phi.column(j).into_owned(), &whole.phi.column(j).into_owned()))
            .fold(v(&e.g_v, &whole.g_v).max(v(&e.g_f, &whole.g_f)), f64::max);
        assert!(r < 2e-13, "relative difference {r:e}");
    }

    /// What the cache holds before does not change an entry's bits, so a
    /// restored plant (whose cache starts empty) continues bit for bit.
    #[test]
    fn entries_do_not_depend_on_the_cache_history() {
        let m = model();
        let h = 2e-4;
        let fresh = Cache::default().exact(&m, h).clone();
        let mut used = Cache::default();
        // Fill both kinds of slots with other steps, some within the same
        // canonical step, and evict the first ones.
        for k in 1..=9 {
            used.exact(&m, h * (1.0 + k as f64 * 1e-16));
            used.exact(&m, h * (1.0 + k as f64 * 0.1));
        }
        let again = used.exact(&m, h);
        assert_eq!(again.phi, fresh.phi);
        assert_eq!((again.g_v, again.g_f), (fresh.g_v, fresh.g_f));
        assert_eq!((again.h00, again.h10, again.h01, again.h11), (fresh.h00, fresh.h10, fresh.h01, fresh.h11));
    }
}
