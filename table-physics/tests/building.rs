//! The shear building of Specimen.fmu: frequencies, the one-storey case
//! against the plant's own specimen, exactness of the linear building, and
//! the Bouc–Wen storeys against an independent RK4.

mod common;

use common::{command, sci};
use std::f64::consts::{PI, TAU};
use table_physics::{
    BaseMotion, BoucWen, Building, Plant, PlantConfig, ShearBuilding, Storey, SPECIMEN_6_6HZ, STOREY_6_6HZ,
};

#[test]
fn uniform_building_frequencies_match_the_closed_form() {
    // N equal storeys: ω_j = 2 √(k/m) sin((2j − 1) π / (2 (2N + 1))).
    for n in [1, 3, 10] {
        let b = Building::uniform(n, STOREY_6_6HZ);
        let f = b.mode_frequencies();
        let w0 = (STOREY_6_6HZ.stiffness / STOREY_6_6HZ.mass).sqrt();
        for (j, fj) in f.iter().enumerate() {
            let exact = 2.0 * w0 * ((2 * j + 1) as f64 * PI / (2.0 * (2 * n + 1) as f64)).sin() / TAU;
            assert!((fj / exact - 1.0).abs() < 1e-12, "N = {n}, mode {}: {fj} vs {exact}", j + 1);
        }
        println!("N = {n}: {}", sci(&f));
    }
}

/// Table motion, specimen force and time from a plant run with the built-in
/// linear 6.6 Hz specimen, every 0.2 ms.
fn plant_run(steps: usize) -> Vec<(BaseMotion, f64)> {
    let cfg = PlantConfig { specimen: SPECIMEN_6_6HZ.into(), ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    (0..steps)
        .map(|k| {
            let o = pl.outputs(0.0);
            let m = BaseMotion {
                displacement: o.table_displacement,
                velocity: o.table_velocity,
                acceleration: o.table_acceleration,
            };
            let t = k as f64 * 2e-4;
            pl.step(t, 2e-4, 3.0 * command(t), 0.0);
            (m, o.specimen_force)
        })
        .collect()
}

#[test]
fn one_storey_reproduces_the_plants_specimen() {
    // Driven (open loop) by the table motion of a plant run with the same
    // specimen built in, the one-storey building gives back the plant's D,
    // up to the quadratic extrapolation of the table over each 0.2 ms step.
    let run = plant_run(10_000);
    let b = Building::uniform(1, STOREY_6_6HZ);
    let mut s = ShearBuilding::new(&b, 0.0, run[0].0).unwrap();
    let (mut worst, mut peak) = (0.0_f64, 0.0_f64);
    for (k, (m, d)) in run.iter().enumerate() {
        let o = s.outputs(*m);
        worst = worst.max((o.base_force - d).abs());
        peak = peak.max(d.abs());
        s.step(k as f64 * 2e-4, 2e-4, *m).unwrap();
    }
    println!(
        "one storey vs the plant's specimen over 2 s: max |dD| = {worst:.3e} N = {:.2e} of the peak {peak:.1} N",
        worst / peak
    );
    // Measured 5.5e-8: what the quadratic misses of the table's motion over
    // a step (its jerk), filtered by the 6.6 Hz storey.
    assert!(worst < 1e-6 * peak);
}

/// A base motion whose acceleration is held over 10 ms chunks (so the
/// building's quadratic extrapolation is exact for any step dividing them).
fn chunked(k: usize) -> f64 {
    3.0 * (0.9 * k as f64).sin() + 2.0 * (2.3 * k as f64).cos()
}

/// Runs a building over `chunks` chunks of 10 ms, `per` steps per chunk;
/// returns the outputs at chunk ends.
fn run_building(b: &Building, per: usize, chunks: usize) -> Vec<table_physics::BuildingOutputs> {
    let h = 1e-2 / per as f64;
    let mut base = BaseMotion::default();
    let mut s = ShearBuilding::new(b, 0.0, base).unwrap();
    s.set_max_internal_step(h).unwrap();
    let mut out = Vec::new();
    let mut t = 0.0;
    for k in 0..chunks {
        base.acceleration = chunked(k);
        for _ in 0..per {
            s.step(t, h, base).unwrap();
            base.displacement += base.velocity * h + 0.5 * base.acceleration * h * h;
            base.velocity += base.acceleration * h;
            t += h;
        }
        out.push(s.outputs(base));
    }
    out
}

#[test]
fn linear_building_does_not_depend_on_the_step() {
    let b = Building {
        storeys: vec![
            Storey { mass: 800.0, stiffness: 2e6, damping: 300.0, hysteresis: None },
            STOREY_6_6HZ,
            Storey { mass: 400.0, stiffness: 5e5, damping: 20.0, hysteresis: None },
        ],
    };
    let a = run_building(&b, 1, 100);
    let c = run_building(&b, 50, 100);
    let peak = a.iter().map(|o| o.base_force.abs()).fold(0.0, f64::max);
    let e = a.iter().zip(&c).map(|(x, y)| (x.base_force - y.base_force).abs()).fold(0.0, f64::max) / peak;
    println!("linear 3-storey building, 10 ms vs 0.2 ms steps: max |dD|/peak = {e:.2e}");
    assert!(e < 1e-11);
}

/// Independent reference for a building of Bouc–Wen storeys on the chunked
/// base: RK4 in absolute coordinates at 5 µs, with plain |·| and a bisection
/// for every sign change of a storey's δ̇ or z, so no step straddles one.
fn reference(b: &Building, chunks: usize) -> Vec<f64> {
    let n = b.storeys.len();
    let st = &b.storeys;
    // State: x_1..x_n, ẋ_1..ẋ_n, z_1..z_n, then the base (y, v).
    let rhs = |s: &Vec<f64>, acc: f64| -> Vec<f64> {
        let (y, v) = (s[3 * n], s[3 * n + 1]);
        let drift = |i: usize| if i == 0 { (s[0] - y, s[n] - v) } else { (s[i] - s[i - 1], s[n + i] - s[n + i - 1]) };
        let mut d = vec![0.0; 3 * n + 2];
        let mut shear = vec![0.0; n + 1];
        for i in 0..n {
            let (dr, dv) = drift(i);
            let law = st[i].hysteresis.unwrap();
            let z = s[2 * n + i];
            shear[i] = law.alpha * st[i].stiffness * dr
                + (1.0 - law.alpha) * st[i].stiffness * law.yield_displacement * z
                + st[i].damping * dv;
            d[2 * n + i] =
                (dv - law.beta * dv.abs() * z.abs().powf(law.n - 1.0) * z - law.gamma * dv * z.abs().powf(law.n))
                    / law.yield_displacement;
        }
        for i in 0..n {
            d[i] = s[n + i];
            d[n + i] = (shear[i + 1] - shear[i]) / st[i].mass;
        }
        d[3 * n] = v;
        d[3 * n + 1] = acc;
        d
    };
    let rk4 = |s: &Vec<f64>, h: f64, acc: f64| -> Vec<f64> {
        let add = |a: &Vec<f64>, b: &Vec<f64>, c: f64| a.iter().zip(b).map(|(x, y)| x + c * y).collect::<Vec<f64>>();
        let k1 = rhs(s, acc);
        let k2 = rhs(&add(s, &k1, h / 2.0), acc);
        let k3 = rhs(&add(s, &k2, h / 2.0), acc);
        let k4 = rhs(&add(s, &k3, h), acc);
        (0..s.len()).map(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect()
    };
    let signs = |s: &Vec<f64>| -> Vec<bool> {
        let (y, v) = (s[3 * n], s[3 * n + 1]);
        (0..n)
            .flat_map(|i| {
                let dv = if i == 0 { s[n] - v } else { s[n + i] - s[n + i - 1] };
                [dv >= 0.0, s[2 * n + i] >= 0.0]
            })
            .chain(std::iter::once(y.is_nan()))
            .collect()
    };
    let per = 2000;
    let h = 1e-2 / per as f64;
    let mut s = vec![0.0; 3 * n + 2];
    let mut out = Vec::new();
    for k in 0..chunks {
        let acc = chunked(k);
        for _ in 0..per {
            let mut left = h;
            for _ in 0..8 {
                let trial = rk4(&s, left, acc);
                if signs(&trial) == signs(&s) {
                    s = trial;
                    left = 0.0;
                    break;
                }
                let (mut lo, mut hi) = (0.0, left);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if signs(&rk4(&s, mid, acc)) == signs(&s) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                s = rk4(&s, hi, acc);
                left -= hi;
            }
            if left > 0.0 {
                s = rk4(&s, left, acc);
            }
        }
        // Base force −V_1.
        let law = st[0].hysteresis.unwrap();
        let (dr, dv) = (s[0] - s[3 * n], s[n] - s[3 * n + 1]);
        out.push(
            -(law.alpha * st[0].stiffness * dr
                + (1.0 - law.alpha) * st[0].stiffness * law.yield_displacement * s[2 * n]
                + st[0].damping * dv),
        );
    }
    out
}

#[test]
fn bouc_wen_storeys_converge_at_fourth_order() {
    let law = |u_y: f64| Some(BoucWen { alpha: 0.1, yield_displacement: u_y, beta: 0.5, gamma: 0.5, n: 2.0 });
    let b = Building {
        storeys: vec![
            Storey { mass: 800.0, stiffness: 2e6, damping: 300.0, hysteresis: law(2.5e-4) },
            Storey { hysteresis: law(2.5e-4), ..STOREY_6_6HZ },
            Storey { mass: 400.0, stiffness: 5e5, damping: 20.0, hysteresis: law(5e-4) },
        ],
    };
    let chunks = 60;
    let r = reference(&b, chunks);
    let peak = r.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    let drift_peak = run_building(&b, 10, chunks).iter().map(|o| o.storey_drift[0].abs() / 2.5e-4).fold(0.0, f64::max);
    let errs: Vec<f64> = [5, 10, 20, 40]
        .iter()
        .map(|&per| {
            let o = run_building(&b, per, chunks);
            o.iter().zip(&r).map(|(a, d)| (a.base_force - d).abs()).fold(0.0, f64::max) / peak
        })
        .collect();
    println!(
        "3 Bouc-Wen storeys (storey 1 drift up to {drift_peak:.1} u_y): max |dD|/peak vs RK4(5 us) at h = 2/1/0.5/0.25 ms: {}",
        sci(&errs)
    );
    assert!(drift_peak > 2.0, "the test must yield storey 1");
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        println!("  ratio {ratio:.2}");
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }
}

#[test]
fn restored_building_continues_bit_for_bit() {
    // A master's h = t_(k+1) − t_k jitters in its last bits; the
    // discretisation is keyed on a canonical length, so the deserialized
    // building (empty cache) computes exactly what the original does.
    let law = Some(BoucWen { alpha: 0.1, yield_displacement: 2.5e-4, beta: 0.5, gamma: 0.5, n: 1.0 });
    let b = Building {
        storeys: vec![Storey { hysteresis: law, ..STOREY_6_6HZ }, Storey { hysteresis: law, ..STOREY_6_6HZ }],
    };
    let run = plant_run(3000);
    let mut a = ShearBuilding::new(&b, 0.0, run[0].0).unwrap();
    let mut t = 0.0_f64;
    let mut copy: Option<ShearBuilding> = None;
    for (k, (m, _)) in run.iter().enumerate() {
        if k == 1500 {
            copy = Some(postcard::from_bytes(&postcard::to_stdvec(&a).unwrap()).unwrap());
        }
        let h = (t + 2e-4) - t;
        a.step(t, h, *m).unwrap();
        if let Some(c) = copy.as_mut() {
            c.step(t, h, *m).unwrap();
        }
        t += 2e-4;
    }
    let (m, _) = run[run.len() - 1];
    assert_eq!(a.outputs(m), copy.unwrap().outputs(m));
}

/// With a variable-step master (h uniform in [0.1, 0.2] ms), whose steps
/// take the quantized exponentials and their series, a deserialized
/// building (no quanta, no cached discretisation) continues bit for bit: the
/// last step is state, and the quanta depend on the step length alone.
#[test]
fn restored_building_continues_bit_for_bit_with_varying_steps() {
    let law = Some(BoucWen { alpha: 0.1, yield_displacement: 2.5e-4, beta: 0.5, gamma: 0.5, n: 1.0 });
    let b = Building {
        storeys: vec![Storey { hysteresis: law, ..STOREY_6_6HZ }, Storey { hysteresis: None, ..STOREY_6_6HZ }],
    };
    let run = plant_run(3000);
    let mut a = ShearBuilding::new(&b, 0.0, run[0].0).unwrap();
    let (mut t, mut x) = (0.0_f64, 0x9E37_79B9_7F4A_7C15u64);
    let mut copy: Option<ShearBuilding> = None;
    for (k, (m, _)) in run.iter().enumerate() {
        if k == 1500 {
            copy = Some(postcard::from_bytes(&postcard::to_stdvec(&a).unwrap()).unwrap());
        }
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let h = 1e-4 * (1.0 + (x >> 11) as f64 / (1u64 << 53) as f64);
        a.step(t, h, *m).unwrap();
        if let Some(c) = copy.as_mut() {
            c.step(t, h, *m).unwrap();
            assert_eq!(a.outputs(*m), c.outputs(*m), "step {k}");
        }
        t += h;
    }
}
