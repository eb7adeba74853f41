//! The Bouc–Wen specimen on the table: the plant against an independent RK4
//! of eqs (1)-(7) with the Bouc–Wen force (with its own event location), the
//! convergence order, the energy dissipated, and the small-amplitude limit.

mod common;

use common::{absolute, command, rel_err, sci, Abs};
use table_physics::{BoucWen, Plant, PlantConfig, Specimen, SPECIMEN_6_6HZ, TABLE1};

/// A specimen that yields hard within the 0.8 s test (u_y = 0.5 mm against
/// deflections of a few mm), with n = 2 so both kinds of kink are exercised.
const LAW: BoucWen = BoucWen { alpha: 0.1, yield_displacement: 5e-4, beta: 0.6, gamma: 0.4, n: 2.0 };

fn specimen(law: BoucWen) -> Specimen {
    let s = SPECIMEN_6_6HZ;
    Specimen::BoucWen { m_b: s.m_b, k_b: s.k_b, c_b: s.c_b, law }
}

/// Command held over 10 ms chunks, so every step size sees the same input.
const CHUNK: f64 = 1e-2;
const CHUNKS: usize = 80;

/// Absolute state with z appended.
type AbsZ = ([f64; 9], f64);

/// Our scheme with steps (and internal steps) of `h`; state at chunk ends,
/// and ∫ D u̇ dt over the run by the trapezoid rule at the steps.
fn ours(spec: Specimen, h: f64, gain: f64) -> (Vec<AbsZ>, f64) {
    let cfg = PlantConfig { specimen: spec, ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    pl.set_max_internal_step(h).unwrap();
    let n = (CHUNK / h).round() as usize;
    let mut t = 0.0;
    let mut work = 0.0;
    let power = |pl: &Plant| {
        let o = pl.outputs(0.0);
        o.specimen_force * (o.table_velocity - o.specimen_velocity)
    };
    let out = (0..CHUNKS)
        .map(|k| {
            for _ in 0..n {
                let p0 = power(&pl);
                pl.step(t, h, gain * command(k as f64 * CHUNK), 0.0);
                work += 0.5 * h * (p0 + power(&pl));
                t += h;
            }
            (absolute(&pl), pl.outputs(0.0).specimen_hysteresis)
        })
        .collect();
    (out, work)
}

/// Eqs (1)-(7) in absolute coordinates (tests/common) with the Bouc–Wen
/// restoring force D = α K u + (1 − α) K u_y z + C u̇, u = Y_t − Y_z, and
/// u_y ż = u̇ − β|u̇||z|^(n−1) z − γ u̇ |z|^n, written with plain |·|.
fn rhs(law: &BoucWen, z: &[f64; 10], v: f64) -> [f64; 10] {
    let s = SPECIMEN_6_6HZ;
    let lin = Specimen::Linear { m_b: s.m_b, k_b: law.alpha * s.k_b, c_b: s.c_b };
    let x: Abs = z[..9].try_into().unwrap();
    let mut d = common::rhs(&TABLE1, &lin, 0.0, &x, v, 0.0);
    let hz = z[9];
    let fh = (1.0 - law.alpha) * s.k_b * law.yield_displacement * hz;
    d[6] -= fh / TABLE1.m_t;
    d[8] += fh / s.m_b;
    let ud = z[6] - z[8];
    let zd = (ud - law.beta * ud.abs() * hz.abs().powf(law.n - 1.0) * hz - law.gamma * ud * hz.abs().powf(law.n))
        / law.yield_displacement;
    let mut out = [0.0; 10];
    out[..9].copy_from_slice(&d);
    out[9] = zd;
    out
}

fn rk4(law: &BoucWen, z: &[f64; 10], h: f64, v: f64) -> [f64; 10] {
    let add = |a: &[f64; 10], b: &[f64; 10], c: f64| -> [f64; 10] { std::array::from_fn(|i| a[i] + c * b[i]) };
    let k1 = rhs(law, z, v);
    let k2 = rhs(law, &add(z, &k1, h / 2.0), v);
    let k3 = rhs(law, &add(z, &k2, h / 2.0), v);
    let k4 = rhs(law, &add(z, &k3, h), v);
    std::array::from_fn(|i| z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Signs of u̇ and z.
fn signs(z: &[f64; 10]) -> [bool; 2] {
    [z[6] - z[8] >= 0.0, z[9] >= 0.0]
}

/// Independent reference: RK4 with 2000 steps per chunk (5 µs). A step
/// across a sign change of u̇ or z is replaced by a bisection (on the step
/// length, 60 halvings) for the crossing, a step to it and a step on, so no
/// RK4 step straddles a kink. Returns the chunk-end states and the number of
/// sign changes.
fn reference(law: &BoucWen, gain: f64) -> (Vec<AbsZ>, usize) {
    let n = 2000;
    let h = CHUNK / n as f64;
    let mut z = [0.0; 10];
    let mut crossings = 0;
    let out = (0..CHUNKS)
        .map(|k| {
            let v = gain * command(k as f64 * CHUNK);
            for _ in 0..n {
                let mut left = h;
                for _ in 0..4 {
                    let trial = rk4(law, &z, left, v);
                    if signs(&trial) == signs(&z) {
                        z = trial;
                        left = 0.0;
                        break;
                    }
                    let (mut lo, mut hi) = (0.0, left);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if signs(&rk4(law, &z, mid, v)) == signs(&z) {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    z = rk4(law, &z, hi, v);
                    left -= hi;
                    crossings += 1;
                }
                if left > 0.0 {
                    z = rk4(law, &z, left, v);
                }
            }
            (z[..9].try_into().unwrap(), z[9])
        })
        .collect();
    (out, crossings)
}

fn err(a: &[AbsZ], b: &[AbsZ]) -> f64 {
    let xa: Vec<Abs> = a.iter().map(|s| s.0).collect();
    let xb: Vec<Abs> = b.iter().map(|s| s.0).collect();
    let zmax = a.iter().map(|s| s.1.abs()).fold(0.0, f64::max);
    let ez = a.iter().zip(b).map(|(p, q)| (p.1 - q.1).abs()).fold(0.0, f64::max) / zmax;
    rel_err(&xa, &xb).max(ez)
}

#[test]
fn converges_at_fourth_order_to_an_independent_reference() {
    let gain = 5.0;
    let (r, crossings) = reference(&LAW, gain);
    let zmax = r.iter().map(|s| s.1.abs()).fold(0.0, f64::max);
    let umax = r.iter().map(|s| (s.0[5] - s.0[7]).abs()).fold(0.0, f64::max);
    let hs = [1e-3, 5e-4, 2.5e-4, 1.25e-4];
    let errs: Vec<f64> = hs.iter().map(|&h| err(&r, &ours(specimen(LAW), h, gain).0)).collect();
    println!(
        "Bouc-Wen plant: max|u| = {:.2} mm = {:.1} u_y, max|z| = {zmax:.3}, {crossings} sign changes in 0.8 s; \
         error vs RK4(5 us) at h = 1/0.5/0.25/0.125 ms: {}",
        umax * 1e3,
        umax / LAW.yield_displacement,
        sci(&errs)
    );
    assert!(umax > 4.0 * LAW.yield_displacement, "the test must yield the specimen");
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        println!("  ratio {ratio:.2}");
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }
    // u_y = 0.5 mm is sharp (λ = |u̇|/u_y up to ≈ 800 1/s); measured 6.6e-8.
    assert!(errs[2] < 2e-7, "at 0.25 ms: {}", errs[2]);
}

#[test]
fn dissipated_energy_matches_the_reference() {
    // ∫ D u̇ dt over the run, trapezoid at 0.2 ms (ours) vs 0.05 ms (ours,
    // whose scheme error is 256× smaller): the difference is the trapezoid's.
    let gain = 5.0;
    let (_, w_coarse) = ours(specimen(LAW), 2e-4, gain);
    let (_, w_fine) = ours(specimen(LAW), 5e-5, gain);
    let (lin_states, w_lin) = ours(SPECIMEN_6_6HZ.into(), 2e-4, gain);
    let _ = lin_states;
    println!(
        "work done on the specimen over 0.8 s: Bouc-Wen {w_fine:.4} J (0.2 ms: rel diff {:.2e}); linear specimen {w_lin:.4} J",
        (w_coarse / w_fine - 1.0).abs()
    );
    assert!((w_coarse / w_fine - 1.0).abs() < 1e-4);
    // Yielding dissipates far more than the 0.1 %-damped linear specimen.
    assert!(w_fine > 5.0 * w_lin);
}

#[test]
fn small_amplitudes_tend_to_the_linear_specimen() {
    // D_bw − D_lin = (1 − α) K w with w = O(u (u/u_y)^n): the relative
    // difference falls as amplitude^n (n = 1: 10× per decade; n = 2: 100×).
    // Gain 0.1 still yields (u ≈ 1 mm = 2 u_y); the rate is asserted below it.
    for n in [1.0, 2.0] {
        let law = BoucWen { n, ..LAW };
        let diffs: Vec<f64> = [0.1, 0.01, 0.001, 1e-4]
            .iter()
            .map(|&g| {
                let run = |s: Specimen| {
                    let cfg = PlantConfig { specimen: s, ..Default::default() };
                    let mut pl = Plant::new(&cfg, 0.0).unwrap();
                    (0..2000)
                        .map(|k| {
                            let t = k as f64 * 2e-4;
                            pl.step(t, 2e-4, g * command(t), 0.0);
                            pl.outputs(0.0).specimen_force
                        })
                        .collect::<Vec<f64>>()
                };
                let (a, b) = (run(specimen(law)), run(SPECIMEN_6_6HZ.into()));
                let peak = b.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
                a.iter().zip(&b).fold(0.0_f64, |m, (x, y)| m.max((x - y).abs())) / peak
            })
            .collect();
        println!("n = {n}: max|D_bw - D_lin|/max|D_lin| at gains 0.1, 0.01, 0.001, 1e-4: {}", sci(&diffs));
        for w in diffs[1..].windows(2) {
            let rate = (w[0] / w[1]).log10();
            println!("  rate {rate:.3}");
            assert!((rate - n).abs() < 0.05, "rate {rate}");
        }
    }
}

#[test]
fn alpha_one_is_the_linear_specimen() {
    // α = 1: no hysteretic force at all, whatever w does.
    let law = BoucWen { alpha: 1.0, ..LAW };
    let a = ours(specimen(law), 2e-4, 5.0).0;
    let b = ours(SPECIMEN_6_6HZ.into(), 2e-4, 5.0).0;
    let xa: Vec<Abs> = a.iter().map(|s| s.0).collect();
    let xb: Vec<Abs> = b.iter().map(|s| s.0).collect();
    assert!(rel_err(&xb, &xa) < 1e-12);
}

#[test]
fn restored_bouc_wen_plant_continues_bit_for_bit() {
    // The cache computes its exponentials at a canonical length that depends
    // on the step alone and derives the step's own weights from them, and
    // pieces cut at sign changes are computed on their own (Taylor series),
    // so the restored plant (empty cache) computes exactly what the
    // original does.
    let h = 2e-4;
    for spec in [SPECIMEN_6_6HZ.into(), specimen(LAW)] {
        let cfg = PlantConfig { specimen: spec, ..Default::default() };
        let mut a = Plant::new(&cfg, 0.0).unwrap();
        let mut t = 0.0;
        for _ in 0..1500 {
            a.step(t, h, 5.0 * command(t), 0.0);
            t += h;
        }
        let bytes = postcard::to_stdvec(&a).unwrap();
        let mut b: Plant = postcard::from_bytes(&bytes).unwrap();
        for _ in 0..1500 {
            a.step(t, h, 5.0 * command(t), 0.0);
            b.step(t, h, 5.0 * command(t), 0.0);
            t += h;
        }
        assert_eq!(a.state(), b.state(), "{spec:?}");
        assert_eq!(a.outputs(0.0), b.outputs(0.0), "{spec:?}");
    }
}
