//! The Bouc–Wen element alone under a prescribed deformation δ = U sin ωt:
//! its loop and dissipated energy against the closed form (n = 1) and an
//! independent fine RK4 (n = 2), and the convergence order of the scheme.

mod common;

use common::sci;
use std::f64::consts::{PI, TAU};
use table_physics::{BoucWen, BoucWenSpring};

const K: f64 = 1e6;
const C: f64 = 48.71;
const F_HZ: f64 = 6.55;
const U_Y: f64 = 2e-3;
const U: f64 = 5.0 * U_Y;

fn sine(t: f64) -> [f64; 3] {
    let w = TAU * F_HZ;
    [U * (w * t).sin(), U * w * (w * t).cos(), -U * w * w * (w * t).sin()]
}

/// z at every step of `cycles` periods, `per_cycle` steps each (t = 0 included).
fn ours(law: BoucWen, per_cycle: usize, cycles: usize) -> Vec<(f64, f64)> {
    let h = 1.0 / F_HZ / per_cycle as f64;
    let mut s = BoucWenSpring::new(law, K, C, 0.0).unwrap();
    let mut out = vec![(0.0, 0.0)];
    for i in 1..=per_cycle * cycles {
        s.advance(h, &sine).unwrap();
        let t = i as f64 * h;
        out.push((t, s.z(sine(t)[0])));
    }
    out
}

/// Closed form of the steady loop for n = 1, β = γ = 1/2: on the rising
/// branch from (−U, −z_a), z rises linearly (u_y dz/dδ = 1 − (β − γ) z = 1)
/// until 0, then as 1 − e^(−(δ − δ_0)/u_y); z_a solves
/// z_a = 1 − exp(−(2U − z_a u_y)/u_y).
fn z_amplitude() -> f64 {
    let mut za = 1.0;
    for _ in 0..200 {
        za = 1.0 - (-(2.0 * U - za * U_Y) / U_Y).exp();
    }
    za
}

fn z_rising(d: f64, za: f64) -> f64 {
    let d0 = -U + za * U_Y;
    if d <= d0 {
        -za + (d + U) / U_Y
    } else {
        1.0 - (-(d - d0) / U_Y).exp()
    }
}

const N1: BoucWen = BoucWen { alpha: 0.1, yield_displacement: U_Y, beta: 0.5, gamma: 0.5, n: 1.0 };

#[test]
fn loop_and_energy_match_the_closed_form_for_n_1() {
    let za = z_amplitude();
    // Hysteretic energy per cycle: 2 (1 − α) K u_y ∫ z_rising dδ over [−U, U],
    // = 2 (1 − α) K u_y (2U − 2 z_a u_y − z_a² u_y / 2); viscous π C ω U².
    let e_hyst = 2.0 * (1.0 - N1.alpha) * K * U_Y * (2.0 * U - 2.0 * za * U_Y - za * za * U_Y / 2.0);
    let e_visc = PI * C * TAU * F_HZ * U * U;
    let per = 400;
    let z = ours(N1, per, 4);
    // The 4th cycle (the loop is steady to e^(−2U/u_y)-powers after one cycle).
    let last = &z[3 * per..];
    let mut worst: f64 = 0.0;
    for &(t, zt) in last {
        let [d, v, _] = sine(t);
        let exact = if v > 0.0 { z_rising(d, za) } else { -z_rising(-d, za) };
        worst = worst.max((zt - exact).abs());
    }
    // ∮ D dδ = ∮ (1 − α) K u_y z δ̇ dt + viscous, by Simpson over the samples.
    let h = 1.0 / F_HZ / per as f64;
    let f: Vec<f64> = last.iter().map(|&(t, zt)| (1.0 - N1.alpha) * K * U_Y * zt * sine(t)[1]).collect();
    let simpson = h / 3.0 * (f[0] + f[per] + (1..per).map(|i| if i % 2 == 1 { 4.0 } else { 2.0 } * f[i]).sum::<f64>());
    println!(
        "n = 1: z_a = {za:.9}; max |z - closed form| over the 4th loop {worst:.2e}; \
         hysteretic energy/cycle {simpson:.6} J vs closed form {e_hyst:.6} J (rel {:.2e}); viscous {e_visc:.4} J",
        (simpson / e_hyst - 1.0).abs()
    );
    // Scheme error at h = T/400 ≈ 0.38 ms: measured 5.2e-9 (the error scales
    // with (λh)⁴, λ = |δ̇|/u_y ≈ 200 1/s the rate of the hysteresis itself).
    assert!(worst < 2e-8, "{worst}");
    // Simpson's own error over kinks of ż: O(h³) per kink, measured ≈ 1e-8.
    assert!((simpson / e_hyst - 1.0).abs() < 1e-6);
}

#[test]
fn scheme_converges_at_fourth_order_against_the_closed_form() {
    let za = z_amplitude();
    let err = |per: usize| -> f64 {
        let z = ours(N1, per, 3);
        z[2 * per..]
            .iter()
            .map(|&(t, zt)| {
                let [d, v, _] = sine(t);
                let exact = if v > 0.0 { z_rising(d, za) } else { -z_rising(-d, za) };
                (zt - exact).abs()
            })
            .fold(0.0, f64::max)
    };
    // T/100 … T/800: h = 1.5 … 0.19 ms, λh = 0.3 … 0.04 with λ = |δ̇|/u_y
    // ≈ 200 1/s. (At T/25, λh ≈ 1.2 and the ratios are not yet 16.)
    let e: Vec<f64> = [100, 200, 400, 800].iter().map(|&p| err(p)).collect();
    println!("n = 1, max |z error| at T/100, T/200, T/400, T/800: {}", sci(&e));
    for w in e.windows(2) {
        let r = w[0] / w[1];
        println!("  ratio {r:.2}");
        assert!((12.0..20.0).contains(&r), "ratio {r}");
    }
}

/// Independent RK4 of u_y ż = δ̇ − β|δ̇||z|^(n−1) z − γ δ̇ |z|^n in time, with
/// `n` steps per cycle (a multiple of 4, so the reversals of δ̇ at T/4 and
/// 3T/4 are step boundaries). Returns z at every `stride`-th step.
fn rk4_reference(law: BoucWen, per_cycle: usize, cycles: usize, stride: usize) -> Vec<f64> {
    let h = 1.0 / F_HZ / per_cycle as f64;
    let zdot = |t: f64, z: f64| {
        let v = sine(t)[1];
        (v - law.beta * v.abs() * z.abs().powf(law.n - 1.0) * z - law.gamma * v * z.abs().powf(law.n))
            / law.yield_displacement
    };
    let mut z = 0.0;
    let mut out = vec![0.0];
    for i in 0..per_cycle * cycles {
        let t = i as f64 * h;
        let k1 = zdot(t, z);
        let k2 = zdot(t + h / 2.0, z + h / 2.0 * k1);
        let k3 = zdot(t + h / 2.0, z + h / 2.0 * k2);
        let k4 = zdot(t + h, z + h * k3);
        z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        if (i + 1) % stride == 0 {
            out.push(z);
        }
    }
    out
}

#[test]
fn n_2_matches_a_fine_rk4_and_converges_at_fourth_order() {
    let law = BoucWen { alpha: 0.05, yield_displacement: U_Y, beta: 0.7, gamma: 0.3, n: 2.0 };
    // Reference: T/102400 (1.5 µs, λh ≈ 3e-4: RK4 error ≈ 1e-16). Its only
    // non-smooth points are the crossings of z = 0, where |z| z has a jump in
    // its second derivative: O(h³) locally, ≈ 1e-15 here.
    let fine = 102_400;
    let r = rk4_reference(law, fine, 3, 1);
    let e: Vec<f64> = [100, 200, 400, 800]
        .iter()
        .map(|&p| {
            let z = ours(law, p, 3);
            z.iter().enumerate().map(|(i, a)| (a.1 - r[i * (fine / p)]).abs()).fold(0.0, f64::max)
        })
        .collect();
    println!("n = 2 (beta 0.7, gamma 0.3), max |z - RK4(T/102400)| at T/100, T/200, T/400, T/800: {}", sci(&e));
    for w in e.windows(2) {
        let r = w[0] / w[1];
        println!("  ratio {r:.2}");
        assert!((12.0..20.0).contains(&r), "ratio {r}");
    }
    // Measured 1.2e-8 at T/800 (β = 0.7 makes the yield sharper than n = 1's).
    assert!(e[3] < 5e-8);
}

#[test]
fn a_virgin_spring_starts_elastic() {
    // From z = 0, the first loading follows D = K δ + C δ̇ to first order:
    // u_y ż = δ̇ (1 − (β + γ) z^n) for δ̇, z > 0, so z = δ/u_y − O((δ/u_y)^2).
    let mut s = BoucWenSpring::new(N1, K, 0.0, 0.0).unwrap();
    let ramp = |t: f64| [1e-6 * t, 1e-6, 0.0];
    s.advance(1.0, &ramp).unwrap();
    let d = 1e-6;
    // Closed form on the first loading (n = 1): z = 1 − e^(−δ/u_y).
    let exact = 1.0 - (-d / U_Y).exp();
    assert!((s.z(d) / exact - 1.0).abs() < 1e-12, "{} vs {exact}", s.z(d));
    assert!((s.force(d, 0.0) / (K * d) - 1.0).abs() < 1e-3);
}
