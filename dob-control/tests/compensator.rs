//! Force compensators: each discrete filter against its continuous formula.
//!
//! The continuous side is evaluated from the defining formulas
//! (`force_path_at`, `q_at`), not from the factored polynomials the cascade
//! is built from, so root finding, pairing and Tustin are all under test.
//!
//! Tolerances:
//! - In band (0.5–20 Hz), 1e-4 in complex ratio: the figure the designs need
//!   (0.5 dB in a bin allows a compensation error of 0.2 % at 20 Hz, see
//!   docs/compensators.md; 1e-4 leaves a factor 20).
//! - Over the whole band the only deviation of a Tustin filter from its
//!   continuous formula is the frequency warping: H_d(e^{jωTs}) = H(jω'),
//!   ω' = K tan(ωTs/2) exactly, K the prewarped Tustin constant
//!   (`compensator::tustin_constant`). So (a) against H(jω') it must agree to
//!   rounding (1e-9: the sections are each accurate to ~1e-12, the tests of
//!   `sections.rs`, and a few-section product of numbers of order 1 keeps
//!   that), and (b) against H(jω) the log-ratio is
//!   ln H(jω') − ln H(jω) = ∫_ω^ω' (d ln H/d ln ν) d ln ν, bounded by
//!   S·|ln(ω'/ω)| with S the largest |d ln H/d ln ν| on [ω, ω'] (sampled
//!   finely; 5 % margin for the sampling), so |H_d/H − 1| ≤ e^{S |ln(ω'/ω)|} − 1.
//!   In band this bound is S·2.6e-5 (the prewarp's minimax frequency error),
//!   so the 1e-4 holds for log-slopes S up to 3.8.

use dob_control::compensator::design::{force_path, force_path_at, q_at, q_times_f_sections, sections_at};
use dob_control::compensator::{q_factors, warped, CompensatorKind, CompensatorParams, ForceCompensator};
use dob_control::tustin::continuous_response;
use dob_control::{Complex, Controller, ControllerParams, Inputs};
use std::f64::consts::PI;

fn params(kind: CompensatorKind, n_d: u32) -> ControllerParams {
    let mut p = ControllerParams::default();
    p.compensator.kind = kind;
    p.compensator.delay_samples = n_d;
    p
}

fn continuous(p: &ControllerParams, w: f64) -> Complex {
    let s = Complex::new(0.0, w);
    force_path_at(p, s) * q_at(&q_factors(&p.compensator), s)
}

/// Largest |d ln H/d ln ω| on [w0, w1] for H = `h`, by central differences on 200 points.
fn log_slope_max(h: &dyn Fn(f64) -> Complex, w0: f64, w1: f64) -> f64 {
    let mut s = 0.0f64;
    for i in 0..=200 {
        let w = w0 * (w1 / w0).powf(i as f64 / 200.0);
        let e = 1e-4;
        let (a, b) = (h(w * (1.0 + e)), h(w * (1.0 - e)));
        // d ln H = ln(a/b); |ln(a/b)| = |ln|a/b| + j arg(a/b)|.
        let r = a / b;
        let d = Complex::new(r.abs().ln(), r.arg());
        s = s.max(d.abs() / (2.0 * e));
    }
    s * 1.05
}

fn check_filter(name: &str, h_d: &dyn Fn(f64) -> Complex, h: &dyn Fn(f64) -> Complex, ts: f64) {
    let mut worst_band = 0.0f64;
    let mut f = 0.5;
    while f <= 20.0 + 1e-9 {
        let w = 2.0 * PI * f;
        worst_band = worst_band.max((h_d(w) / h(w) - Complex::ONE).abs());
        f += 0.25;
    }
    println!("{name}: in band 0.5–20 Hz, worst |H_d/H − 1| = {worst_band:.3e}");
    assert!(worst_band <= 1e-4, "{name}: in band 0.5–20 Hz |H_d/H − 1| = {worst_band:e} > 1e-4");
    // Whole band up to 0.96 of Nyquist (there the warp is a factor 2.2 and beyond
    // it the prewarped formula diverges).
    let nyq = 0.5 / ts;
    let mut f = 0.5;
    while f < 0.96 * nyq {
        let w = 2.0 * PI * f;
        let wp = warped(w, ts);
        let exact = (h_d(w) / h(wp) - Complex::ONE).abs();
        assert!(exact <= 1e-9, "{name} at {f} Hz: |H_d(e^jωT)/H(jω') − 1| = {exact:e} > 1e-9");
        let (lo, hi) = if wp < w { (wp, w) } else { (w, wp) };
        let bound = (log_slope_max(h, lo, hi) * (wp / w).ln().abs()).exp() - 1.0 + 1e-9;
        let dev = (h_d(w) / h(w) - Complex::ONE).abs();
        assert!(dev <= bound, "{name} at {f} Hz: |H_d/H − 1| = {dev:e} above the warping bound {bound:e}");
        f *= 1.1;
    }
}

#[test]
fn force_path_dc_gain_is_the_designs() {
    // F(0) = [(C_al/K_sv + K_pr F_pr) K_j/A_a + F_p K_ad]/K_j = 1.127e-5 V/N
    // with Table 1 and Table 2 (the study's figure to its 4 digits).
    let p = params(CompensatorKind::LoadCell, 0);
    let (num, den) = force_path(&p);
    let dc = num[num.len() - 1] / den[den.len() - 1];
    assert!((dc - 1.127e-5).abs() < 0.0005e-5, "F(0) = {dc:e}");
    // The polynomial form equals the defining formula.
    for f in [1.0, 20.0, 300.0, 2000.0] {
        let w = 2.0 * PI * f;
        let a = continuous_response(&num, &den, w);
        let b = force_path_at(&p, Complex::new(0.0, w));
        assert!((a / b - Complex::ONE).abs() < 1e-12, "F polynomials at {f} Hz");
    }
}

#[test]
fn binomial_low_pass_has_no_lag_in_band() {
    // 1 − B(f; k, m) is of order s^(m+1): doubling a small ω multiplies it by 2^(m+1)
    // (to 1 %, the next-order term's share at ω/ω_c ≈ 1e-3).
    for (f, k, m) in [(450.0, 7, 2), (700.0, 3, 1), (120.0, 9, 4), (150.0, 8, 3)] {
        let e = |w: f64| (Complex::ONE - q_at(&[(f, k, m)], Complex::new(0.0, w))).abs();
        let w = 2.0 * PI * f * 1e-3;
        let ratio = e(2.0 * w) / e(w);
        let expect = 2f64.powi(m as i32 + 1);
        assert!((ratio / expect - 1.0).abs() < 0.01, "B({f};{k},{m}): ratio {ratio}, expected {expect}");
    }
    // The load-cell Q at 20 Hz: |Q| − 1 = +0.33 % and +0.16°, the design study's
    // figures, quoted to two digits (so ±0.01 % and ±0.005°).
    let q = q_at(&q_factors(&params(CompensatorKind::LoadCell, 0).compensator), Complex::new(0.0, 2.0 * PI * 20.0));
    assert!((q.abs() - 1.0 - 0.0033).abs() < 0.0001, "|Q(20 Hz)| − 1 = {}", q.abs() - 1.0);
    assert!((q.arg().to_degrees() - 0.16).abs() < 0.005, "arg Q(20 Hz) = {}°", q.arg().to_degrees());
}

#[test]
fn corrected_q_has_its_designed_in_band_error() {
    // 1 − B(f; 9, 4) = [C(9,5) x⁵ + C(9,6) x⁶ + …]/(1 + x)⁹ with x = jω/(2πf):
    // at 20 Hz and f = 120 Hz this sum, taken to all orders, is the exact error.
    // It must equal q_at's direct evaluation to rounding (1e-12), and land at
    // −1.40 % and −0.16° (the figures quoted in the docs, to ±0.005 % / ±0.005°).
    let p = params(CompensatorKind::DobCorrected, 0);
    assert_eq!(q_factors(&p.compensator), vec![(120.0, 9, 4)]);
    let x = Complex::new(0.0, 20.0 / 120.0);
    let (mut tail, mut xi, mut c) = (Complex::ZERO, Complex::ONE, 1.0);
    for i in 0..=9 {
        if i >= 5 {
            tail += xi.scale(c);
        }
        xi = xi * x;
        c = c * (9 - i) as f64 / (i + 1) as f64;
    }
    let den = (0..9).fold(Complex::ONE, |a, _| a * (Complex::ONE + x));
    let q = q_at(&q_factors(&p.compensator), Complex::new(0.0, 2.0 * PI * 20.0));
    assert!((Complex::ONE - tail / den - q).abs() < 1e-12, "1 − tail = {:?}, q_at = {q:?}", Complex::ONE - tail / den);
    assert!((q.abs() - 1.0 + 0.0140).abs() < 0.00005, "|Q(20 Hz)| − 1 = {}", q.abs() - 1.0);
    assert!((q.arg().to_degrees() + 0.16).abs() < 0.005, "arg Q(20 Hz) = {}°", q.arg().to_degrees());
    // The design study's B(150 Hz; 8, 3) instead leads by +0.97° at 20 Hz: the
    // phase error that cost it −1.9 dB on the 20 Hz specimen (docs/compensators.md).
    let old = q_at(&[(150.0, 8, 3)], Complex::new(0.0, 2.0 * PI * 20.0));
    assert!((old.arg().to_degrees() - 0.974).abs() < 0.001, "arg B(150; 8, 3) at 20 Hz = {}°", old.arg().to_degrees());
}

#[test]
fn sections_reproduce_q_times_f() {
    // Factoring and pairing only: the unit-DC sections times the gain, evaluated
    // in s, must give Q·F to rounding (roots to ~1e-14, a dozen factors).
    for kind in [CompensatorKind::LoadCell, CompensatorKind::DobCorrected] {
        for n_d in [0, 1] {
            let p = params(kind, n_d);
            let (g, secs) = q_times_f_sections(&p, &q_factors(&p.compensator)).unwrap();
            assert_eq!(secs.len(), if kind == CompensatorKind::LoadCell { 6 } else { 5 });
            for f in [0.5, 5.0, 20.0, 200.0, 1000.0, 2400.0] {
                let w = 2.0 * PI * f;
                let a = sections_at(g, &secs, Complex::new(0.0, w));
                let dev = (a / continuous(&p, w) - Complex::ONE).abs();
                assert!(dev < 1e-10, "{kind:?} n_d={n_d} at {f} Hz: {dev:e}");
            }
        }
    }
}

#[test]
fn discrete_q_times_f_matches_continuous() {
    for kind in [CompensatorKind::LoadCell, CompensatorKind::DobCorrected] {
        for n_d in [0, 1] {
            let p = params(kind, n_d);
            let fc = ForceCompensator::new(&p).unwrap();
            check_filter(&format!("{kind:?} Q·F, n_d = {n_d}"), &|w| fc.response(w), &|w| continuous(&p, w), p.ts);
        }
    }
}

#[test]
fn discrete_piston_channel_matches_continuous() {
    let p = params(CompensatorKind::DobCorrected, 0);
    let fc = ForceCompensator::new(&p).unwrap();
    let d = &p.dob;
    let we = 2.0 * PI * p.compensator.corrected_piston_pole_hz;
    let h = move |w: f64| {
        let s = Complex::new(0.0, w);
        let lp = Complex::new(we, 0.0) / (s + Complex::new(we, 0.0));
        (s * s.scale(d.m_a) + s.scale(d.c_af)) * lp * lp
    };
    check_filter("piston channel", &|w| fc.piston_response(w), &h, p.ts);
}

#[test]
fn load_cell_steady_state_sine_is_q_f_times_force() {
    // Time domain: a 10 Hz measured force gives V_c = |QF| D0 sin(ωt + arg QF)
    // in steady state (transients of the slowest pole, 1127 Hz, gone after 0.2 s).
    let p = params(CompensatorKind::LoadCell, 0);
    let mut c = Controller::new(&p).unwrap();
    let w = 2.0 * PI * 10.0;
    let d0 = 1e4;
    let h = c.force_compensator().unwrap().response(w);
    let mut worst = 0.0f64;
    for k in 0..2000 {
        let t = k as f64 * p.ts;
        let u = Inputs { specimen_force_measured: d0 * (w * t).sin(), ..Inputs::default() };
        let y = c.step(&u, true);
        assert_eq!(y.valve_command, y.feedback_command + y.dob_command);
        if t > 0.2 {
            let expect = h.abs() * d0 * (w * t + h.arg()).sin();
            worst = worst.max((y.dob_filter_output - expect).abs() / (h.abs() * d0));
        }
    }
    // Rounding of the recursion only (~1e-12 per sample).
    assert!(worst < 1e-9, "relative steady-state error {worst:e}");
}

#[test]
fn switching_off_and_on_keeps_filters_running() {
    // The gate acts on the output only: a controller toggled off for a while
    // ends with exactly the states of one that stayed on.
    for kind in [CompensatorKind::LoadCell, CompensatorKind::DobCorrected] {
        let p = params(kind, 0);
        let (mut a, mut b) = (Controller::new(&p).unwrap(), Controller::new(&p).unwrap());
        for k in 0..500 {
            let t = k as f64 * p.ts;
            let u = Inputs {
                piston_displacement: 1e-3 * (30.0 * t).sin(),
                table_acceleration: 0.5 * (31.0 * t).sin(),
                cylinder_pressure: 1e6 * (29.0 * t).cos(),
                specimen_force_measured: 1e3 * (33.0 * t).sin(),
                ..Inputs::default()
            };
            let ya = a.step(&u, true);
            let yb = b.step(&u, !(100..300).contains(&k));
            assert_eq!(ya.dob_filter_output, yb.dob_filter_output);
            if (100..300).contains(&k) {
                assert_eq!(yb.dob_command, 0.0);
            }
        }
        assert_eq!(a.force_compensator().unwrap().states(), b.force_compensator().unwrap().states());
    }
}

#[test]
fn invalid_compensator_parameters_are_named() {
    let d = ControllerParams::default();
    let c = CompensatorParams::default();
    let cases = [
        (CompensatorParams { k_j: 0.0, ..c }, "dob_K_j = 0 N/m must be > 0"),
        (CompensatorParams { c_j: -1.0, ..c }, "dob_C_j = -1 N·s/m must be ≥ 0"),
        (CompensatorParams { c_j: f64::NAN, ..c }, "dob_C_j = NaN N·s/m must be finite"),
        (CompensatorParams { delay_samples: 11, ..c }, "compensator_delay_samples = 11 must be at most 10"),
        (
            CompensatorParams { load_cell_q_f1: 3000.0, ..c },
            "load_cell_q_f1 = 3000 Hz must be > 0 and below the Nyquist frequency 1/(2 Ts) = 2500 Hz",
        ),
        (
            CompensatorParams { corrected_q_f: 0.0, ..c },
            "dob_corrected_q_f = 0 Hz must be > 0 and below the Nyquist frequency 1/(2 Ts) = 2500 Hz",
        ),
    ];
    for (cp, msg) in cases {
        let p = ControllerParams { compensator: cp, ..d };
        assert_eq!(Controller::new(&p).unwrap_err(), msg);
    }
    assert_eq!(
        CompensatorKind::from_value(4).unwrap_err(),
        "compensator = 4 is not one of 1 (dob), 2 (dob_corrected), 3 (load_cell)"
    );
}
