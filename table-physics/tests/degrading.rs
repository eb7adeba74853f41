//! The degrading specimen: accuracy of the time-varying-stiffness scheme.

mod common;

use common::{absolute, at_chunk_ends, command, rel_err, rk4, sci, Abs};
use table_physics::{specimen_frequency, Plant, PlantConfig, Specimen, DEGRADING_SCENARIO, SPECIMEN_6_6HZ, TABLE1};

/// The docs/scenarios.md#the-degrading-specimen drift squeezed into 0.5 s (50× faster than the scenario), so
/// the time variation is strong and a fine reference stays cheap.
const FAST: Specimen =
    Specimen::Degrading { m_b: 590.0, c_b: 48.71, f_start: 6.55, f_end: 3.86, t_start: 0.1, t_end: 0.6 };

/// Command held over 10 ms chunks, so every step size below sees the same input.
const CHUNK: f64 = 1e-2;
const CHUNKS: usize = 80;

/// Our scheme with steps (and internal steps) of `h`; state at chunk ends.
fn ours(spec: Specimen, h: f64) -> Vec<Abs> {
    at_chunk_ends(spec, h, CHUNK, CHUNKS, absolute)
}

/// Independent RK4 reference with 2000 steps per chunk (h = 5 µs).
fn reference(spec: Specimen) -> Vec<Abs> {
    let n = 2000;
    let h = CHUNK / n as f64;
    let mut z = [0.0; 9];
    (0..CHUNKS)
        .map(|k| {
            for i in 0..n {
                let t = (k * n + i) as f64 * h;
                z = rk4(&TABLE1, &spec, t, &z, h, 5.0 * command(k as f64 * CHUNK), 0.0);
            }
            z
        })
        .collect()
}

#[test]
fn degrading_scheme_converges() {
    let r = reference(FAST);
    let hs = [2.5e-3, 1.25e-3, 6.25e-4, 3.125e-4];
    let errs: Vec<f64> = hs.iter().map(|&h| rel_err(&r, &ours(FAST, h))).collect();
    println!("degrading, error vs RK4(5 us) at h = 2.5/1.25/0.625/0.3125 ms: {}", sci(&errs));
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        println!("  ratio {ratio:.2}");
        // Fourth order: 2⁴ = 16 per halving; ±20 % for higher-order terms.
        assert!((13.0..19.5).contains(&ratio), "ratio {ratio}");
    }
    // RK4's error at 5 µs is ≈ 1e-16 (numerics.rs measures 6.3e-10 at
    // 25 µs, ×(1/5)⁴), far below ours; measured 6.3e-11 at 0.3125 ms.
    assert!(errs[3] < 2e-10);
}

/// Specimen force over the docs/scenarios.md#the-degrading-specimen scenario (7.5-32.5 s, across the whole
/// drift) with the input held over 0.2 ms and internal steps of `h`.
fn scenario_force(h: f64) -> Vec<f64> {
    let ts = 2e-4;
    let cfg = PlantConfig { specimen: DEGRADING_SCENARIO, ..Default::default() };
    let mut pl = Plant::new(&cfg, 7.5).unwrap();
    pl.set_max_internal_step(h).unwrap();
    (0..125_000)
        .map(|k| {
            let t = 7.5 + k as f64 * ts;
            pl.step(t, ts, command(t), 0.0);
            pl.outputs(0.0).specimen_force
        })
        .collect()
}

#[test]
fn scenario_error_at_controller_period() {
    // The error at 0.2 ms estimated against 0.1 ms, whose scheme error is
    // 2⁴ = 16 times smaller. Measured: 4.7e-11 of the peak force (5.1e-11
    // against 0.025 ms), which is accumulated rounding over 125 000 steps:
    // it does not fall as h⁴ when refining (1.1e-11 at 0.1 ms and 4.7e-12
    // at 0.05 ms, both against 0.025 ms).
    let coarse = scenario_force(2e-4);
    let fine = scenario_force(1e-4);
    let peak = fine.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    let err = coarse.iter().zip(&fine).fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    println!("docs/scenarios.md scenario: max |dD| / max |D| at 0.2 ms = {:.3e} (peak D = {peak:.1} N)", err / peak);
    assert!(err / peak < 1e-9);
}

#[test]
fn constant_frequency_matches_linear_specimen() {
    // f_start = f_end: ΔK ≡ 0, so only the rounding of K_b through the
    // frequency (≈ 1e-16) separates the two models.
    let lin = SPECIMEN_6_6HZ;
    let f = specimen_frequency(lin.m_b, lin.k_b);
    let deg = Specimen::Degrading { m_b: lin.m_b, c_b: lin.c_b, f_start: f, f_end: f, t_start: 0.05, t_end: 0.15 };
    let a = ours(lin.specimen(), 2e-4);
    let b = ours(deg, 2e-4);
    let e = rel_err(&a, &b);
    println!("degrading with f_start = f_end vs linear: {e:.3e}");
    assert!(e < 1e-12);
}

#[test]
fn frequency_at_mid_drift() {
    // Ring the specimen with a valve pulse at 19 s, then measure its
    // frequency at 20 s (mid-drift, f_n = (6.55 + 3.86)/2 = 5.205 Hz) from
    // the upward zero crossings of D.
    let ts = 2e-4;
    let cfg = PlantConfig { specimen: DEGRADING_SCENARIO, ..Default::default() };
    let mut pl = Plant::new(&cfg, 19.0).unwrap();
    let mut crossings = Vec::new();
    let mut prev = 0.0;
    for k in 0..7500 {
        let t = 19.0 + k as f64 * ts;
        pl.step(t, ts, if k < 100 { 1.0 } else { 0.0 }, 0.0);
        let d = pl.outputs(0.0).specimen_force;
        if t > 19.4 && prev < 0.0 && d >= 0.0 {
            // Linear interpolation: at a zero crossing the curvature of a
            // sinusoid vanishes, so this is accurate to far below 1e-6 s.
            crossings.push(t + ts - ts * d / (d - prev));
        }
        prev = d;
    }
    // Frequency of each cycle, assigned to the cycle's midpoint, then
    // interpolated to 20 s: f_n(t) is linear, so this has no first-order bias.
    let cyc: Vec<(f64, f64)> = crossings.windows(2).map(|w| ((w[0] + w[1]) / 2.0, 1.0 / (w[1] - w[0]))).collect();
    let i = cyc.iter().position(|c| c.0 > 20.0).unwrap();
    let ((m0, f0), (m1, f1)) = (cyc[i - 1], cyc[i]);
    let measured = f0 + (f1 - f0) * (20.0 - m0) / (m1 - m0);
    // Frozen-time prediction: the lowest mode of the plant with a linear
    // specimen of stiffness K_b(20 s) (the table is not a rigid base, which
    // lowers the fixed-base 5.205 Hz by ≈ 0.3 %).
    let k20 = DEGRADING_SCENARIO.stiffness_at(20.0);
    assert!((specimen_frequency(590.0, k20) - 5.205).abs() < 1e-12);
    let frozen = Specimen::Linear { m_b: 590.0, k_b: k20, c_b: 48.71 };
    let predicted = table_physics::modes(&TABLE1, &frozen)[0].frequency;
    println!("mid-drift frequency: measured {measured:.6} Hz, frozen-time mode {predicted:.6} Hz, fixed base 5.205 Hz");
    // The drift changes f_n by 0.4 % per cycle; what is left after the
    // interpolation is second order in that (≈ 2e-5). Measured 7e-6.
    assert!((measured - predicted).abs() < 1e-4 * predicted);
}

#[test]
fn stiffness_form_and_schedule() {
    // Start/end stiffness → frequencies; the stiffness is reproduced at both
    // ends up to the rounding of √ and squaring (bound 1e-12 relative), and
    // the frequency is linear in time in between and constant outside.
    let s = Specimen::degrading_from_stiffness(590.0, 48.71, 1.0e6, 3.47e5, 8.0, 32.0);
    for (t, k) in [(0.0, 1.0e6), (8.0, 1.0e6), (32.0, 3.47e5), (100.0, 3.47e5)] {
        assert!((s.stiffness_at(t) / k - 1.0).abs() < 1e-12, "{t}");
    }
    let (f0, f1) = (specimen_frequency(590.0, 1.0e6), specimen_frequency(590.0, 3.47e5));
    let f20 = specimen_frequency(590.0, s.stiffness_at(20.0));
    assert!((f20 - (f0 + f1) / 2.0).abs() < 1e-12);
    assert!((s.frequency_at(14.0) - (0.75 * f0 + 0.25 * f1)).abs() < 1e-12);
}
