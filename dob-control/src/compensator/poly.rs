//! Real polynomials (highest power first), their roots, and the grouping of
//! roots into the real first- and second-order factors a Tustin cascade needs.

use crate::complex::{poly_eval, poly_eval_derivative, Complex};

/// Product of two polynomials, highest power first.
pub fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

/// Sum of two polynomials, highest power first (aligned at the constant term).
pub fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    let mut c = vec![0.0; n];
    for (i, &x) in a.iter().rev().enumerate() {
        c[n - 1 - i] += x;
    }
    for (i, &x) in b.iter().rev().enumerate() {
        c[n - 1 - i] += x;
    }
    c
}

/// `k·a`.
pub fn scale(a: &[f64], k: f64) -> Vec<f64> {
    a.iter().map(|x| x * k).collect()
}

/// Roots of a real polynomial (highest power first, non-zero leading
/// coefficient, non-zero constant term) by the Aberth–Ehrlich iteration on the
/// polynomial rescaled to its natural frequency, then Newton polishing on the
/// original. Complex roots come back as exact conjugate pairs.
pub fn roots(p: &[f64]) -> Vec<Complex> {
    let n = p.len() - 1;
    if n == 0 {
        return Vec::new();
    }
    // s = w·x with w = |c0/cn|^(1/n) puts the roots' geometric mean at |x| = 1.
    let w = libm::pow((p[n] / p[0]).abs(), 1.0 / n as f64);
    let q: Vec<f64> = p.iter().enumerate().map(|(i, &c)| c * libm::pow(w, (n - i) as f64) / p[0]).collect();
    // Start points on a circle, rotated off the real axis so no two coincide with a root pattern.
    let mut z: Vec<Complex> =
        (0..n).map(|k| Complex::cis(2.0 * core::f64::consts::PI * (k as f64 + 0.25) / n as f64 + 0.4)).collect();
    for _ in 0..500 {
        let mut moved = 0.0f64;
        for i in 0..n {
            let ratio = poly_eval(&q, z[i]) / poly_eval_derivative(&q, z[i]);
            let mut sum = Complex::ZERO;
            for j in 0..n {
                if j != i {
                    sum += Complex::ONE / (z[i] - z[j]);
                }
            }
            let step = ratio / (Complex::ONE - ratio * sum);
            z[i] = z[i] - step;
            moved = moved.max(step.abs() / z[i].abs().max(1e-300));
        }
        if moved < 1e-15 {
            break;
        }
    }
    let mut r: Vec<Complex> = z.into_iter().map(|x| x.scale(w)).collect();
    for x in &mut r {
        for _ in 0..3 {
            let d = poly_eval_derivative(p, *x);
            if d.abs() == 0.0 {
                break;
            }
            let step = poly_eval(p, *x) / d;
            if !(step.re.is_finite() && step.im.is_finite()) {
                break;
            }
            *x = *x - step;
        }
    }
    conjugate_pairs(r)
}

/// Snap roots to exact reals or conjugate pairs (a real polynomial has no other kind).
fn conjugate_pairs(mut r: Vec<Complex>) -> Vec<Complex> {
    let tol = 1e-9;
    let mut out = Vec::with_capacity(r.len());
    while let Some(x) = r.pop() {
        if x.im.abs() <= tol * x.abs() {
            out.push(Complex::new(x.re, 0.0));
            continue;
        }
        // Its partner is the remaining root nearest to the conjugate.
        let (j, _) = r
            .iter()
            .enumerate()
            .map(|(j, y)| (j, (*y - x.conj()).abs()))
            .fold((usize::MAX, f64::INFINITY), |best, c| if c.1 < best.1 { c } else { best });
        if j == usize::MAX {
            out.push(Complex::new(x.re, 0.0));
            continue;
        }
        let y = r.swap_remove(j);
        let m = Complex::new(0.5 * (x.re + y.re), 0.5 * (x.im.abs() + y.im.abs()));
        out.push(m);
        out.push(m.conj());
    }
    out
}

/// A real factor of degree 1 or 2, normalised to unit value at s = 0:
/// `coeffs` highest power first, `coeffs[last] = 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Factor {
    /// `[a, b, 1]` for `a s² + b s + 1`, or `[b, 1]` for `b s + 1`.
    pub coeffs: Vec<f64>,
    /// Natural frequency of the factor \[rad/s\] (for pairing zeros with poles).
    pub omega: f64,
}

impl Factor {
    /// Degree (1 or 2).
    pub fn degree(&self) -> usize {
        self.coeffs.len() - 1
    }
}

/// Group roots (none at s = 0) into unit-DC real factors: each conjugate pair
/// is one quadratic; real roots are paired, nearest in magnitude first, and an
/// odd one out is a linear factor.
pub fn factors(roots: &[Complex]) -> Vec<Factor> {
    let mut out = Vec::new();
    let mut reals: Vec<f64> = Vec::new();
    let mut i = 0;
    while i < roots.len() {
        let x = roots[i];
        if x.im != 0.0 {
            // (s − x)(s − x̄) = s² − 2 Re x s + |x|², over |x|².
            let m2 = x.re * x.re + x.im * x.im;
            out.push(Factor { coeffs: vec![1.0 / m2, -2.0 * x.re / m2, 1.0], omega: m2.sqrt() });
            i += 2;
        } else {
            reals.push(x.re);
            i += 1;
        }
    }
    reals.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    let mut it = reals.chunks(2);
    for c in &mut it {
        match *c {
            [a, b] => {
                let ab = a * b;
                out.push(Factor { coeffs: vec![1.0 / ab, -(a + b) / ab, 1.0], omega: ab.abs().sqrt() });
            }
            [a] => out.push(Factor { coeffs: vec![-1.0 / a, 1.0], omega: a.abs() }),
            _ => unreachable!(),
        }
    }
    out
}

/// A section of the cascade: unit-DC numerator and denominator factors.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionDesign {
    /// Numerator, highest power first (`[1.0]` if none).
    pub num: Vec<f64>,
    /// Denominator, highest power first, degree 1 or 2.
    pub den: Vec<f64>,
}

/// Pair zero factors with pole factors into proper sections: each zero
/// factor, highest frequency first, goes to the free pole factor of at least
/// its degree nearest to it in log-frequency.
///
/// Returns `None` if the zeros cannot be placed (more zeros than poles in some
/// degree), which a proper transfer function never gives.
pub fn pair(zeros: &[Factor], poles: &[Factor]) -> Option<Vec<SectionDesign>> {
    let mut assigned: Vec<Option<usize>> = vec![None; poles.len()];
    let mut order: Vec<usize> = (0..zeros.len()).collect();
    // Quadratics first (they need a quadratic pole), then by frequency.
    order.sort_by(|&a, &b| zeros[b].degree().cmp(&zeros[a].degree()).then(zeros[b].omega.total_cmp(&zeros[a].omega)));
    for zi in order {
        let z = &zeros[zi];
        let best =
            poles.iter().enumerate().filter(|(pi, p)| assigned[*pi].is_none() && p.degree() >= z.degree()).min_by(
                |(_, a), (_, b)| {
                    let da = libm::log(a.omega / z.omega).abs();
                    let db = libm::log(b.omega / z.omega).abs();
                    da.total_cmp(&db)
                },
            )?;
        assigned[best.0] = Some(zi);
    }
    Some(
        poles
            .iter()
            .zip(assigned)
            .map(|(p, z)| SectionDesign {
                num: z.map_or(vec![1.0], |zi| zeros[zi].coeffs.clone()),
                den: p.coeffs.clone(),
            })
            .collect(),
    )
}

/// Repeated real pole `(1 + s/ω)^k` as unit-DC factors: ⌊k/2⌋ quadratics and
/// possibly one linear factor.
pub fn repeated_pole(omega: f64, k: usize) -> Vec<Factor> {
    let mut out = vec![Factor { coeffs: vec![1.0 / (omega * omega), 2.0 / omega, 1.0], omega }; k / 2];
    if k % 2 == 1 {
        out.push(Factor { coeffs: vec![1.0 / omega, 1.0], omega });
    }
    out
}

/// Merge linear factors pairwise into quadratics (fewer sections).
pub fn merge_linear(f: Vec<Factor>) -> Vec<Factor> {
    let (mut lin, mut out): (Vec<Factor>, Vec<Factor>) = f.into_iter().partition(|x| x.degree() == 1);
    lin.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    let mut it = lin.chunks(2);
    for c in &mut it {
        match c {
            [a, b] => {
                let coeffs = mul(&a.coeffs, &b.coeffs);
                out.push(Factor { coeffs, omega: (a.omega * b.omega).sqrt() });
            }
            [a] => out.push(a.clone()),
            _ => unreachable!(),
        }
    }
    out
}
