//! Every discrete section against its continuous formula.
//!
//! Two comparisons per frequency (0.5 … 250 Hz):
//! 1. At the prewarped frequency ω' = (2/Ts) tan(ωTs/2) Tustin is an exact
//!    identity, H_d(e^{jωTs}) = H(jω'); the residual is rounding only, so the
//!    tolerance is 1e-9 relative (the measured residuals are ~1e-13).
//! 2. At ω itself the difference is frequency warping. Along the segment from
//!    ω to ω' the complex log of H moves by at most S·ln(ω'/ω), where
//!    S = max |d ln H / d ln ω| over the segment (computed from the formula,
//!    sampled at 21 points of the ≤ 0.83 %-wide segment, +1 % margin). So
//!    |H_d/H(jω) − 1| ≤ exp(S·ln(ω'/ω)) − 1; ln(ω'/ω) ≈ (ωTs/2)²/3 is 0.83 %
//!    at 250 Hz. The magnitude error obeys the same bound.

use dob_control::complex::{poly_eval, poly_eval_derivative};
use dob_control::dob::{band_pass_integrating_section, band_pass_section, compensator_section};
use dob_control::feedforward::r_transfer_function;
use dob_control::tustin::{continuous_response, prewarp};
use dob_control::{Complex, Controller, ControllerParams, FirstOrder, Preset};
use std::f64::consts::PI;

const FREQS_HZ: [f64; 11] = [0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 50.0, 100.0, 200.0, 250.0];

/// |d ln H/d ln ω| at ω for H = num/den.
fn log_sensitivity(num: &[f64], den: &[f64], omega: f64) -> f64 {
    let s = Complex::new(0.0, omega);
    let dn = poly_eval_derivative(num, s) / poly_eval(num, s);
    let dd = poly_eval_derivative(den, s) / poly_eval(den, s);
    (s * (dn - dd)).abs()
}

/// Checks one section; returns (max prewarped error, max raw error, max bound/err margin).
fn check(name: &str, discrete: impl Fn(f64) -> Complex, num: &[f64], den: &[f64], ts: f64) -> (f64, f64) {
    let (mut worst_p, mut worst_c) = (0.0f64, 0.0f64);
    for f in FREQS_HZ {
        let w = 2.0 * PI * f;
        let hd = discrete(w);
        let wp = prewarp(w, ts);
        let ep = (hd / continuous_response(num, den, wp) - Complex::ONE).abs();
        assert!(ep < 1e-9, "{name} at {f} Hz: prewarped relative error {ep:e}");
        worst_p = worst_p.max(ep);

        let hc = continuous_response(num, den, w);
        let ec = (hd / hc - Complex::ONE).abs();
        let em = (hd.abs() / hc.abs() - 1.0).abs();
        let sens =
            (0..=20).map(|i| log_sensitivity(num, den, w + (wp - w) * i as f64 / 20.0)).fold(0.0f64, f64::max) * 1.01;
        let bound = (sens * (wp / w).ln()).exp_m1();
        assert!(ec <= bound, "{name} at {f} Hz: error {ec:e} exceeds warping bound {bound:e}");
        assert!(em <= bound, "{name} at {f} Hz: magnitude error {em:e} exceeds {bound:e}");
        worst_c = worst_c.max(ec);
        if f == 250.0 || f == 20.0 {
            println!("{name:>28} {f:>5} Hz: vs prewarped {ep:.1e}, vs H(jω) {ec:.2e} (bound {bound:.2e})");
        }
    }
    println!("{name:>28}: max vs prewarped {worst_p:.1e}, max vs H(jω) {worst_c:.2e}");
    (worst_p, worst_c)
}

#[test]
fn feedforward_r_and_internals_match_formula() {
    for preset in Preset::ALL {
        let p = ControllerParams::from_preset(preset);
        let c = Controller::new(&p).unwrap();
        let ff = c.feedforward();
        let (num, den) = r_transfer_function(&p);
        check(&format!("R/a_ref ({})", preset.name()), |w| ff.response(w), &num, &den, p.ts);
        let kk = p.k1 * p.k2;
        let internals: [(&str, [f64; 3]); 3] =
            [("R_a", [1.0 / kk, 0.0, 0.0]), ("R_v", [0.0, 1.0 / p.k2, 0.0]), ("R_d", [0.0, 0.0, 1.0])];
        for (i, (label, n)) in internals.iter().enumerate() {
            check(&format!("{label}/a_ref ({})", preset.name()), |w| ff.response_signals(w)[i], n, &den, p.ts);
        }
        // s = 0 ↔ z = 1: the discrete DC gain is the continuous one, 1/(K1 K2 B).
        let dc = ff.response(0.0).re;
        let expect = 1.0 / (kk * p.b);
        assert!((dc / expect - 1.0).abs() < 1e-13, "DC gain {dc} vs {expect}");
    }
}

#[test]
fn velocity_filter_matches_formula() {
    let p = ControllerParams::default();
    let c = Controller::new(&p).unwrap();
    check("1/(1+τ s)", |w| c.velocity_filter().response(w), &[1.0], &[p.tau_int, 1.0], p.ts);
    // Closed form: b0 = b1 = T/(T+2τ), a1 = (T−2τ)/(T+2τ).
    let (t, tau) = (p.ts, p.tau_int);
    let f = FirstOrder::tustin(&[1.0], &[tau, 1.0], t);
    let b = f.numerator();
    let a = f.denominator();
    let rel = |x: f64, y: f64| ((x - y) / y).abs();
    assert!(rel(b[0], t / (t + 2.0 * tau)) < 1e-15 && rel(b[1], t / (t + 2.0 * tau)) < 1e-15);
    assert!(rel(a[1], (t - 2.0 * tau) / (t + 2.0 * tau)) < 1e-15);
}

#[test]
fn band_pass_sections_match_formula() {
    let p = ControllerParams::default();
    let c = Controller::new(&p).unwrap();
    let dob = c.dob();
    let (n, d) = band_pass_section(&p.dob);
    let (nv, _) = band_pass_integrating_section(&p.dob);
    check("G_B sec 1 (force path)", |w| dob.first_section().response_u(w), &n, &d, p.ts);
    check("G_B sec 1 (friction, ·1/s)", |w| dob.first_section().response_v(w), &nv, &d, p.ts);
    for (i, s) in dob.band_sections().iter().enumerate() {
        check(&format!("G_B sec {}", i + 2), |w| s.response(w), &n, &d, p.ts);
    }
    // The whole G_B: product of six identical factors.
    let n6 = poly_pow(&n, 6);
    let d6 = poly_pow(&d, 6);
    let gb = |w: f64| dob.band_sections().iter().fold(dob.first_section().response_u(w), |acc, s| acc * s.response(w));
    check("G_B (12th order)", gb, &n6, &d6, p.ts);
}

#[test]
fn dob_compensator_section_matches_formula() {
    for preset in Preset::ALL {
        let p = ControllerParams::from_preset(preset);
        let c = Controller::new(&p).unwrap();
        let (n, d) = compensator_section(&p.dob, p.k_pr * p.f_pr);
        check("G_L·N/A_a", |w| c.dob().compensator().response(w), &n, &d, p.ts);
        // DC: N(0)/A_a = (C_al/K_sv + K_pr F_pr)/A_a.
        let dc = c.dob().compensator().response(0.0).re;
        let expect = (p.dob.c_al / p.dob.k_sv + p.k_pr * p.f_pr) / p.dob.a_a;
        assert!((dc / expect - 1.0).abs() < 1e-12, "DC {dc:e} vs {expect:e}");
    }
}

#[test]
fn tustin_handles_widely_scaled_coefficients() {
    // The same section with num and den multiplied by 1e-30 must give the same
    // response. The rescaling itself rounds each coefficient (1 ulp), and this
    // 40 Hz resonance amplifies coefficient errors by ~1/|A(z=1)| ≈ 400, hence
    // the 1e-12 tolerance (measured ~1e-13).
    let ts = 2e-4;
    let w0 = 2.0 * PI * 40.0;
    let num = [0.0, 0.0, w0 * w0];
    let den = [1.0, 0.2 * w0, w0 * w0];
    let g = 1e-30;
    let s1 = dob_control::Biquad::tustin(&num.map(|c| c * g), &den.map(|c| c * g), ts);
    let s2 = dob_control::Biquad::tustin(&num, &den, ts);
    for f in FREQS_HZ {
        let w = 2.0 * PI * f;
        let e = (s1.response(w) / s2.response(w) - Complex::ONE).abs();
        assert!(e < 1e-12, "{f} Hz: {e:e}");
    }
}

fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

fn poly_pow(a: &[f64], k: usize) -> Vec<f64> {
    (1..k).fold(a.to_vec(), |acc, _| poly_mul(&acc, a))
}
