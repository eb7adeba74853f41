//! Continuous designs of the force compensators: the force-to-command path
//! F(s), the binomial low-pass B(f; k, m), and their products Q·F, both as
//! polynomials (for discretisation) and as direct complex formulas (for tests).
//!
//! ```text
//! g_sv = (s² + 2ζ_sv ω_sv s + ω_sv²)/(K_sv ω_sv²)   g_k = K_a s + C_al   g_pr = K_pr F_pr
//! g_c  = C_j s + K_j                                 g_pm = M_a s² + C_af s
//! L    = 1 + τ_d s,  τ_d = (n_d + ½) T_s
//! F    = [ (L g_sv g_k + g_pr)(g_c + g_pm)/A_a + L g_sv A_a s + F_p K_ad ] / g_c      [V/N]
//! B(f; k, m) = Σ_{i=0..m} C(k,i) (s/ω)^i / (1 + s/ω)^k,  ω = 2π f
//! ```
//!
//! F is the valve command that moves the piston, the oil column and the
//! coupling so that a base force D leaves the table's motion unchanged: the
//! flow through the valve that builds the extra pressure and compresses the
//! coupling (through g_sv), plus what the pressure and displacement feedback
//! of the loop would take away (g_pr and F_p K_ad, not delayed). The lead L
//! advances the valve-flow terms by the half sample of the zero-order hold and
//! the master's n_d samples of delay. The numerator of B makes `1 − B` of
//! order s^(m+1): the low-pass has no lag in band.

use super::poly;
use crate::complex::{poly_eval, Complex};
use crate::params::ControllerParams;

/// Binomial coefficient C(k, i) as f64.
fn choose(k: usize, i: usize) -> f64 {
    (0..i).fold(1.0, |acc, j| acc * (k - j) as f64 / (j + 1) as f64)
}

/// Numerator `Σ_{i=0..m} C(k,i) (s/ω)^i` of B(f; k, m), highest power first.
pub fn binomial_numerator(f_hz: f64, k: usize, m: usize) -> Vec<f64> {
    let w = 2.0 * core::f64::consts::PI * f_hz;
    (0..=m).rev().map(|i| choose(k, i) / libm::pow(w, i as f64)).collect()
}

/// B(f; k, m) at `s`, evaluated directly.
pub fn binomial_at(f_hz: f64, k: usize, m: usize, s: Complex) -> Complex {
    let w = 2.0 * core::f64::consts::PI * f_hz;
    let x = s.scale(1.0 / w);
    let mut num = Complex::ZERO;
    let mut xi = Complex::ONE;
    for i in 0..=m {
        num += xi.scale(choose(k, i));
        xi = xi * x;
    }
    let mut den = Complex::ONE;
    for _ in 0..k {
        den = den * (Complex::ONE + x);
    }
    num / den
}

/// Lead time constant τ_d = (n_d + ½) T_s \[s\].
pub fn lead_time(p: &ControllerParams) -> f64 {
    (p.compensator.delay_samples as f64 + 0.5) * p.ts
}

/// F(s) as `(num, den)`, highest power first; `den = g_c` (one coefficient
/// if C_j = 0).
pub fn force_path(p: &ControllerParams) -> (Vec<f64>, Vec<f64>) {
    let d = &p.dob;
    let c = &p.compensator;
    let w = d.omega_sv;
    let g_sv = poly::scale(&[1.0, 2.0 * d.zeta_sv * w, w * w], 1.0 / (d.k_sv * w * w));
    let g_k = [d.k_a, d.c_al];
    let lead = [lead_time(p), 1.0];
    let g_pr = p.k_pr * p.f_pr;
    let g_c: Vec<f64> = if c.c_j == 0.0 { vec![c.k_j] } else { vec![c.c_j, c.k_j] };
    let coupling_plus_piston = [d.m_a, d.c_af + c.c_j, c.k_j];
    let lead_sv = poly::mul(&lead, &g_sv);
    let flow = poly::add(&poly::mul(&lead_sv, &g_k), &[g_pr]);
    let t1 = poly::scale(&poly::mul(&flow, &coupling_plus_piston), 1.0 / d.a_a);
    let t2 = poly::mul(&lead_sv, &[d.a_a, 0.0]);
    let num = poly::add(&poly::add(&t1, &t2), &[p.f_p * p.k_ad]);
    (num, g_c)
}

/// F(jω) from its defining formula (not from [`force_path`]'s polynomials).
pub fn force_path_at(p: &ControllerParams, s: Complex) -> Complex {
    let d = &p.dob;
    let c = &p.compensator;
    let w = d.omega_sv;
    let re = |x: f64| Complex::new(x, 0.0);
    let g_sv = (s * s + s.scale(2.0 * d.zeta_sv * w) + re(w * w)).scale(1.0 / (d.k_sv * w * w));
    let g_k = s.scale(d.k_a) + re(d.c_al);
    let g_c = s.scale(c.c_j) + re(c.k_j);
    let g_pm = s * s.scale(d.m_a) + s.scale(d.c_af);
    let lead = Complex::ONE + s.scale(lead_time(p));
    let num = (lead * g_sv * g_k + re(p.k_pr * p.f_pr)) * (g_c + g_pm).scale(1.0 / d.a_a)
        + lead * g_sv * s.scale(d.a_a)
        + re(p.f_p * p.k_ad);
    num / g_c
}

/// The low-pass Q of a design as (corner Hz, k, m) factors.
pub type QFactors = [(f64, usize, usize)];

/// Q(jω) = Π B(f; k, m), evaluated directly.
pub fn q_at(q: &QFactors, s: Complex) -> Complex {
    q.iter().fold(Complex::ONE, |acc, &(f, k, m)| acc * binomial_at(f, k, m, s))
}

/// Q·F as unit-DC second-order sections and a gain, poles and zeros paired.
///
/// `Err` if a root cannot be placed or a root lies at s = 0 (F has neither for
/// any valid parameters; the message names the design).
pub fn q_times_f_sections(p: &ControllerParams, q: &QFactors) -> Result<(f64, Vec<poly::SectionDesign>), String> {
    let (num, den) = force_path(p);
    let dc = num[num.len() - 1] / den[den.len() - 1];
    if !(dc.is_finite() && dc != 0.0) {
        return Err(format!("compensator: F(0) = {dc} V/N; the nominal parameters give no force path"));
    }
    let mut zero_roots = poly::roots(&num);
    let mut pole_factors = Vec::new();
    if den.len() == 2 {
        pole_factors.push(poly::Factor { coeffs: vec![den[0] / den[1], 1.0], omega: den[1] / den[0] });
    }
    for &(f, k, m) in q {
        zero_roots.extend(poly::roots(&binomial_numerator(f, k, m)));
        pole_factors.extend(poly::repeated_pole(2.0 * core::f64::consts::PI * f, k));
    }
    if zero_roots.iter().any(|z| !(z.abs() > 0.0 && z.re.is_finite() && z.im.is_finite())) {
        return Err("compensator: a zero of Q·F is at s = 0 or not finite".into());
    }
    let zeros = poly::factors(&zero_roots);
    let poles = poly::merge_linear(pole_factors);
    let sections =
        poly::pair(&zeros, &poles).ok_or("compensator: Q·F is improper; Q must roll off faster than F rises")?;
    Ok((dc, sections))
}

/// The Y_p channel of the corrected observer, `g_pm · (ω_e/(s+ω_e))²`, as
/// `(num, den)` highest power first.
pub fn piston_channel(p: &ControllerParams) -> ([f64; 3], [f64; 3]) {
    let d = &p.dob;
    let we = 2.0 * core::f64::consts::PI * p.compensator.corrected_piston_pole_hz;
    let w2 = we * we;
    ([d.m_a * w2, d.c_af * w2, 0.0], [1.0, 2.0 * we, w2])
}

/// Evaluate a section list and gain at `s` (for tests of the pairing).
pub fn sections_at(gain: f64, sections: &[poly::SectionDesign], s: Complex) -> Complex {
    sections.iter().fold(Complex::new(gain, 0.0), |acc, sec| acc * poly_eval(&sec.num, s) / poly_eval(&sec.den, s))
}
