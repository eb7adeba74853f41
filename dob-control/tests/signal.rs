//! The built-in multisine and the deterministic DFT behind it.

use dob_control::complex::Complex;
use dob_control::fft::{forward_dft, inverse_dft};
use dob_control::signal::{compensated_sum, generate, generate_unramped, line_phases, sample_or_zero, SignalParams};
use rustfft::num_complex::Complex64;
use rustfft::FftPlannerScalar;

fn rms(x: &[f64]) -> f64 {
    (compensated_sum(x.iter().map(|v| v * v)) / x.len() as f64).sqrt()
}

/// Forward DFT by rustfft (an independent implementation) for checking.
fn rustfft_forward(x: &[f64]) -> Vec<Complex64> {
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    FftPlannerScalar::new().plan_fft_forward(buf.len()).process(&mut buf);
    buf
}

/// 64-bit FNV-1a over the samples' IEEE bit patterns.
fn fingerprint(x: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in x {
        for b in v.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

#[test]
fn length_rms_ramps_and_tail() {
    let p = SignalParams::default();
    let raw = generate_unramped(&p).unwrap();
    let x = generate(&p).unwrap();
    assert_eq!(x.len(), 200_000);
    assert_eq!(raw.len(), 200_000);
    let r = rms(&raw);
    println!("RMS before ramps: {r:.17} (error {:.1e})", (r - 1.0).abs());
    // Compensated sums on both sides: the error is a few ulps of 1.
    assert!((r - 1.0).abs() < 1e-12, "{r}");
    // Ramps: 0 at t = 0, raised cosine over 2 s, untouched in between.
    assert_eq!(x[0], 0.0);
    for k in [1, 100, 5000, 9999] {
        let w = 0.5 * (1.0 - (std::f64::consts::PI * k as f64 * p.ts / p.ramp).cos());
        assert!((x[k] - w * raw[k]).abs() <= 1e-15 * raw[k].abs().max(1e-300), "k = {k}");
        let j = x.len() - k;
        assert!((x[j] - w * raw[j]).abs() <= 1e-15 * raw[j].abs().max(1e-300), "k = {j}");
    }
    assert_eq!(&x[10_000..190_000], &raw[10_000..190_000]);
    assert_eq!(sample_or_zero(&x, 199_999), x[199_999]);
    assert_eq!(sample_or_zero(&x, 200_000), 0.0);
    println!("RMS after ramps: {:.6}", rms(&x));
}

#[test]
fn spectrum_is_the_trapezoid_with_the_drawn_phases() {
    let p = SignalParams::default();
    let raw = generate_unramped(&p).unwrap();
    let n = raw.len();
    let spec = rustfft_forward(&raw);
    let (lo, hi) = p.line_range();
    assert_eq!((lo, hi), (20, 800)); // 0.5 Hz and 20 Hz at 1/40 Hz spacing
    let phases = line_phases(p.seed, hi);
    let peak = spec[lo..=hi].iter().map(|c| c.norm()).fold(0.0, f64::max);
    // Out of band (and the mirror half): only FFT rounding, ~ε·log₂N·√N·rms ≈ 1e-12
    // absolute against in-band bins of ~N·A/2 ≈ 5e3.
    let leak = spec[..=n / 2]
        .iter()
        .enumerate()
        .filter(|(k, _)| *k < lo || *k > hi)
        .map(|(_, c)| c.norm())
        .fold(0.0, f64::max);
    println!("largest out-of-band bin / largest line = {:.1e}", leak / peak);
    assert!(leak < 1e-12 * peak);
    // Each line: |X_k| = N·A_k/2 and arg X_k = φ_k. Ratios to the plateau line
    // at 10 Hz (k = 400) follow the trapezoid; FFT rounding relative to a line
    // is ~ε·log₂N·rms/(√N·A_k) ≈ 1e-15, so 1e-11 is generous.
    let a_ref = spec[400].norm();
    let mut worst = 0.0f64;
    for k in lo..=hi {
        let f = k as f64 / p.period();
        let expect = p.relative_amplitude(f);
        let ratio = spec[k].norm() / a_ref;
        worst = worst.max((ratio / expect - 1.0).abs());
        let dphi = (spec[k] * Complex64::from_polar(1.0, -phases[k - 1])).arg();
        assert!(dphi.abs() < 1e-11, "phase of line {k}: {dphi:e}");
    }
    println!("worst line-ratio error vs trapezoid: {worst:.1e}");
    assert!(worst < 1e-11);
    // Spot checks of the shape itself.
    let at = |hz: f64| spec[(hz * 40.0) as usize].norm() / a_ref;
    assert!((at(1.0) - 0.5).abs() < 1e-11); // (1/2)¹ amplitude = (f/f1)² PSD
    assert!((at(0.5) - 0.25).abs() < 1e-11);
    assert!((at(20.0) - (0.75f64).powi(4)).abs() < 1e-11); // (15/20)⁸ PSD
    assert!((at(2.0) - 1.0).abs() < 1e-11 && (at(15.0) - 1.0).abs() < 1e-11);
}

#[test]
fn deterministic_and_seed_dependent() {
    let p = SignalParams::default();
    let a = generate(&p).unwrap();
    let b = generate(&p).unwrap();
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    let c = generate(&SignalParams { seed: 2, ..p }).unwrap();
    assert!(a.iter().zip(&c).filter(|(x, y)| x != y).count() > 190_000);
    let neg = generate(&SignalParams { seed: -1, ..p }).unwrap();
    assert_ne!(neg, a);
    assert!((rms(&generate_unramped(&SignalParams { seed: -1, ..p }).unwrap()) - 1.0).abs() < 1e-12);
}

#[test]
fn frozen_fingerprint_of_default_signal() {
    // Regression pin for bit-identical output: this is the FNV-1a hash of every
    // sample's bits of the default signal (seed 1), computed once. It must
    // never change on any machine; if it does, runs are no longer comparable
    // across machines or versions (a deliberate change must update it and say so).
    let x = generate(&SignalParams::default()).unwrap();
    let h = fingerprint(&x);
    println!("fingerprint {h:#018x}; x[1] = {:e}, x[20000] = {:e}", x[1], x[20_000]);
    assert_eq!(h, 0x1d21_b3d9_6b84_b435, "fingerprint changed: {h:#018x}");
    assert_eq!(x[20_000], 6.581107624646865e-1);
    assert_eq!(x[1], 9.640881342245767e-9);
}

#[test]
fn any_duration_works() {
    // 200 001 = 3 · 163 · 409: primes above 61 take the Bluestein path.
    for duration in [40.0002, 10.0, 7.3] {
        let p = SignalParams { duration, ..SignalParams::default() };
        let x = generate_unramped(&p).unwrap();
        assert_eq!(x.len(), (duration / p.ts).round() as usize);
        assert!((rms(&x) - 1.0).abs() < 1e-12, "duration {duration}");
        let spec = rustfft_forward(&x);
        let (lo, hi) = p.line_range();
        let peak = spec[lo..=hi].iter().map(|c| c.norm()).fold(0.0, f64::max);
        let leak = (1..lo).chain(hi + 1..=x.len() / 2).map(|k| spec[k].norm()).fold(0.0, f64::max);
        assert!(leak < 1e-11 * peak, "duration {duration}: leak {:e}", leak / peak);
    }
}

#[test]
fn own_dft_matches_rustfft() {
    for n in [1usize, 2, 3, 4, 5, 8, 12, 16, 60, 61, 67, 134, 1009, 2 * 3 * 5 * 7 * 11 * 13, 4096, 3 * 5 * 4096] {
        let x: Vec<Complex> = (0..n)
            .map(|k| Complex::new(((k * 7919) % 1000) as f64 / 500.0 - 1.0, ((k * 104_729) % 997) as f64 / 498.5 - 1.0))
            .collect();
        let mine = inverse_dft(&x);
        let fwd = forward_dft(&x);
        let mut buf: Vec<Complex64> = x.iter().map(|c| Complex64::new(c.re, c.im)).collect();
        let mut buf_f = buf.clone();
        let mut planner = FftPlannerScalar::new();
        planner.plan_fft_inverse(n).process(&mut buf);
        planner.plan_fft_forward(n).process(&mut buf_f);
        let norm = (x.iter().map(|c| c.re * c.re + c.im * c.im).sum::<f64>() * n as f64).sqrt();
        let err = mine.iter().zip(&buf).map(|(a, b)| (a.re - b.re).hypot(a.im - b.im)).fold(0.0, f64::max);
        let err_f = fwd.iter().zip(&buf_f).map(|(a, b)| (a.re - b.re).hypot(a.im - b.im)).fold(0.0, f64::max);
        // Both transforms err by ~ε·log₂N·‖X‖ at worst.
        assert!(err <= 1e-13 * norm && err_f <= 1e-13 * norm, "n = {n}: {:e} {:e}", err / norm, err_f / norm);
    }
}

#[test]
fn bad_signal_parameters_are_refused() {
    let d = SignalParams::default();
    let cases: [(SignalParams, &str); 10] = [
        (SignalParams { ts: 0.0, ..d }, "Ts = 0 s must be > 0"),
        (SignalParams { rms: -1.0, ..d }, "reference_rms = -1 m/s² must be ≥ 0"),
        (SignalParams { rms: f64::NAN, ..d }, "reference_rms = NaN m/s² must be finite"),
        (SignalParams { duration: 4.0, ..d }, "reference_duration = 4 s must be > 2·reference_ramp = 4 s"),
        (SignalParams { f_low: 0.0, ..d }, "reference_f_low = 0 Hz must be > 0"),
        (SignalParams { f_low: 3.0, ..d }, "reference_f_low = 3 Hz must be < reference_f1 = 2 Hz"),
        (SignalParams { f1: 16.0, ..d }, "reference_f1 = 16 Hz must be ≤ reference_f2 = 15 Hz"),
        (SignalParams { f_high: 15.0, ..d }, "reference_f2 = 15 Hz must be < reference_f_high = 15 Hz"),
        (
            SignalParams { f_high: 3000.0, ..d },
            "reference_f_high = 3000 Hz must be ≤ the Nyquist frequency 1/(2 Ts) = 2500 Hz",
        ),
        (SignalParams { ramp: -1.0, ..d }, "reference_ramp = -1 s must be ≥ 0"),
    ];
    for (p, msg) in cases {
        assert_eq!(generate(&p).unwrap_err(), msg);
    }
    // A record too short to hold a line between f_low and f_high.
    let p = SignalParams { duration: 0.5, ramp: 0.0, f_low: 0.5, f1: 0.6, f2: 0.7, f_high: 0.8, ..d };
    let e = generate(&p).unwrap_err();
    assert!(e.starts_with("reference_duration = 0.5 s gives lines every 2 Hz"), "{e}");
    // f1 = f2 (no plateau) is allowed; rms = 0 gives silence.
    assert!(generate(&SignalParams { f1: 10.0, f2: 10.0, ..d }).is_ok());
    assert!(generate(&SignalParams { rms: 0.0, ..d }).unwrap().iter().all(|&v| v == 0.0));
}
