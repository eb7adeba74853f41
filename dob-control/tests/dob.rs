//! Disturbance-observer sanity: synthetic sensor signals from a known force D.
//!
//! Stiff coupling (Y_p = Y_t) and the DOB's own nominal model:
//! `A_a P_m = (M_a + M_t) Y_ta + C_af ∫Y_ta + D`. With the table moving as
//! X sin ωt and D = D0 sin(ωt + φ) at 5 Hz, the estimate in steady state must
//! be G_B(jω)·D.

use dob_control::complex::Complex;
use dob_control::dob::band_pass_section;
use dob_control::tustin::continuous_response;
use dob_control::{Controller, ControllerParams, Inputs};
use std::f64::consts::PI;

struct Run {
    est: Vec<f64>,
    d: Vec<f64>,
    t: Vec<f64>,
}

fn simulate(p: &ControllerParams, f: f64, seconds: f64) -> Run {
    let d = &p.dob;
    let w = 2.0 * PI * f;
    let (x0, d0, phi) = (0.01, 2.0e4, 0.3);
    let mut c = Controller::new(p).unwrap();
    let n = (seconds / p.ts).round() as usize;
    let mut run = Run { est: vec![], d: vec![], t: vec![] };
    for k in 0..n {
        let t = k as f64 * p.ts;
        let ya = -w * w * x0 * (w * t).sin();
        let v = w * x0 * (w * t).cos();
        let force = d0 * (w * t + phi).sin();
        let pm = ((d.m_a + d.m_t) * ya + d.c_af * v + force) / d.a_a;
        let u = Inputs {
            acceleration_reference: 0.0,
            piston_displacement: x0 * (w * t).sin(),
            table_acceleration: ya,
            cylinder_pressure: pm,
            specimen_force_measured: 0.0,
        };
        let y = c.step(&u, true);
        run.est.push(y.disturbance_estimate);
        run.d.push(force);
        run.t.push(t);
    }
    run
}

#[test]
fn estimate_is_band_passed_force_at_5_hz() {
    let p = ControllerParams::default();
    let f = 5.0;
    let w = 2.0 * PI * f;
    // 12 s: G_B's six-fold pole at ω_a = π rad/s leaves a transient ~ (πt)⁵/5!·e^{−πt},
    // 4e-10 of the initial step at t = 11 s, where the comparison window starts.
    let run = simulate(&p, f, 12.0);
    let (d0, phi) = (2.0e4, 0.3);

    // Continuous G_B(jω) = (ω_b jω/((jω+ω_a)(jω+ω_b)))⁶.
    let (n, den) = band_pass_section(&p.dob);
    let g1 = continuous_response(&n, &den, w);
    let gb = (0..5).fold(g1, |acc, _| acc * g1);
    println!("G_B(j2π·5 Hz) = {:.9} ∠ {:.6} rad (|G_B| − 1 = {:.3e})", gb.abs(), gb.arg(), gb.abs() - 1.0);

    // The exact discrete steady state: the force path F = A_a P_m − M Y_ta = C_af v + D
    // goes through H_u, −C_af Y_ta through H_v (the folded 1/s), then sections 2–6.
    let c = Controller::new(&p).unwrap();
    let dob = c.dob();
    let rest = dob.band_sections().iter().fold(Complex::ONE, |acc, s| acc * s.response(w));
    let x0 = 0.01;
    // Phasors (value = Re{P e^{jωt}}): sin → −j, cos → 1.
    let d_ph = Complex::cis(phi - PI / 2.0).scale(d0);
    let v_ph = Complex::new(w * x0, 0.0);
    let ya_ph = Complex::new(0.0, w * w * x0); // −ω²x0 sin = Re{jω²x0 e^{jωt}}
    let f_ph = v_ph.scale(p.dob.c_af) + d_ph;
    let est_ph_discrete = rest
        * (dob.first_section().response_u(w) * f_ph + dob.first_section().response_v(w) * ya_ph.scale(-p.dob.c_af));
    let est_ph_continuous = gb * d_ph;

    let (mut err_d, mut err_c, mut err_raw) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..run.t.len() {
        if run.t[k] < 11.0 {
            continue;
        }
        let rot = Complex::cis(w * run.t[k]);
        let ed = (est_ph_discrete * rot).re;
        let ec = (est_ph_continuous * rot).re;
        err_d = err_d.max((run.est[k] - ed).abs() / d0);
        err_c = err_c.max((run.est[k] - ec).abs() / d0);
        // D itself differs by |G_B − 1| (3 % and 31° here): the estimate is G_B·D, not D.
        err_raw = err_raw.max((run.est[k] - run.d[k]).abs() / d0);
    }
    println!(
        "5 Hz: |est − discrete prediction|/D0 = {err_d:.2e}, |est − G_B(jω)·D|/D0 = {err_c:.2e}, |est − D|/D0 = {err_raw:.3}"
    );
    // Against the exact discrete prediction only the transient (≤ 4e-10) and
    // rounding remain.
    assert!(err_d < 1e-8, "{err_d:e}");
    // Against continuous G_B: frequency warping, (ωTs/2)²/3 = 3.3e-6 at 5 Hz,
    // times the log-sensitivity of G_B (≈ 6·(ω_a/ω + ω/ω_b) ≈ 0.7) and, for the
    // friction path, |C_af v|/D0 ≈ 0.06: ≈ 3e-6. Tolerance 1e-5.
    assert!(err_c < 1e-5, "{err_c:e}");
    assert!(err_raw > 0.01, "G_B should visibly differ from 1 at 5 Hz");
}

#[test]
fn accelerometer_offset_does_not_drift_the_estimate() {
    // A constant accelerometer offset with no force behind it: a bare 1/s of
    // the C_af term would ramp for ever; G_B·(1/s) has four zeros left at s = 0,
    // so the estimate returns to 0.
    let p = ControllerParams::default();
    let mut c = Controller::new(&p).unwrap();
    let u = Inputs { table_acceleration: 0.1, ..Inputs::default() };
    let mut peak = 0.0f64;
    let mut last = 0.0;
    for _ in 0..(20.0 / p.ts) as usize {
        last = c.step(&u, true).disturbance_estimate;
        peak = peak.max(last.abs());
    }
    println!("offset 0.1 m/s²: peak estimate {peak:.1} N, after 20 s {last:.2e} N");
    assert!(last.abs() < 1e-6 * peak, "{last} vs peak {peak}");
}
