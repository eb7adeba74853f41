//! The `degrading` specimen in `energy` mode: stiffness K_b0 (1 − d(E)) with
//! d = d_max (1 − e^(−E/E_ref)), Ė = C_b u̇². Accuracy against an independent
//! RK4, monotone loss of stiffness, and the linear limit E_ref → ∞.

mod common;

use common::{absolute, at_chunk_ends, command, rel_err, sci, Abs};
use table_physics::{EnergyDamage, Plant, PlantConfig, Specimen, SPECIMEN_6_6HZ, TABLE1};

/// Fast damage: E_ref = 0.5 J is reached within the 0.8 s test.
const FAST: EnergyDamage = EnergyDamage { energy_ref: 0.5, damage_max: 0.653 };

fn specimen(damage: EnergyDamage) -> Specimen {
    let s = SPECIMEN_6_6HZ;
    Specimen::EnergyDegrading { m_b: s.m_b, k_b: s.k_b, c_b: s.c_b, damage }
}

const CHUNK: f64 = 1e-2;
const CHUNKS: usize = 80;

/// Our scheme at steps of `h`: (absolute state, E) at chunk ends.
fn ours(spec: Specimen, h: f64) -> Vec<(Abs, f64)> {
    at_chunk_ends(spec, h, CHUNK, CHUNKS, |pl| (absolute(pl), pl.outputs(0.0).specimen_dissipated_energy))
}

/// Independent RK4 (5 µs) of eqs (1)-(7) with K_b(E) and Ė = C_b u̇², the
/// damage law written out here.
fn reference(dmg: &EnergyDamage) -> Vec<(Abs, f64)> {
    let s = SPECIMEN_6_6HZ;
    let rhs = |z: &[f64; 10], v: f64| -> [f64; 10] {
        let k = s.k_b * (1.0 - dmg.damage_max * (1.0 - (-z[9] / dmg.energy_ref).exp()));
        let lin = Specimen::Linear { m_b: s.m_b, k_b: k, c_b: s.c_b };
        let x: Abs = z[..9].try_into().unwrap();
        let d = common::rhs(&TABLE1, &lin, 0.0, &x, v, 0.0);
        let ud = z[6] - z[8];
        std::array::from_fn(|i| if i < 9 { d[i] } else { s.c_b * ud * ud })
    };
    let n = 2000;
    let h = CHUNK / n as f64;
    let mut z = [0.0; 10];
    (0..CHUNKS)
        .map(|k| {
            let v = 5.0 * command(k as f64 * CHUNK);
            for _ in 0..n {
                let add =
                    |a: &[f64; 10], b: &[f64; 10], c: f64| -> [f64; 10] { std::array::from_fn(|i| a[i] + c * b[i]) };
                let k1 = rhs(&z, v);
                let k2 = rhs(&add(&z, &k1, h / 2.0), v);
                let k3 = rhs(&add(&z, &k2, h / 2.0), v);
                let k4 = rhs(&add(&z, &k3, h), v);
                z = std::array::from_fn(|i| z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
            }
            (z[..9].try_into().unwrap(), z[9])
        })
        .collect()
}

fn err(a: &[(Abs, f64)], b: &[(Abs, f64)]) -> f64 {
    let xa: Vec<Abs> = a.iter().map(|s| s.0).collect();
    let xb: Vec<Abs> = b.iter().map(|s| s.0).collect();
    let emax = a.iter().map(|s| s.1).fold(0.0, f64::max);
    let ee = a.iter().zip(b).map(|(p, q)| (p.1 - q.1).abs()).fold(0.0, f64::max) / emax;
    rel_err(&xa, &xb).max(ee)
}

/// Also pins a defect: with a step the discretisation cache rounds to its
/// canonical length (0.3125 ms is one), E was extended by the residual twice,
/// once in the quadrature and once in the correction, and the error at
/// 0.3125 ms rose from 1.4e-10 to 2.0e-10 (ratio 10.7 instead of 16).
#[test]
fn converges_at_fourth_order_to_an_independent_reference() {
    let r = reference(&FAST);
    let e_end = r.last().unwrap().1;
    let hs = [2.5e-3, 1.25e-3, 6.25e-4, 3.125e-4];
    let errs: Vec<f64> = hs.iter().map(|&h| err(&r, &ours(specimen(FAST), h))).collect();
    println!(
        "energy damage: E = {e_end:.3} J = {:.1} E_ref after 0.8 s (d = {:.3}); error vs RK4(5 us) at h = 2.5/1.25/0.625/0.3125 ms: {}",
        e_end / FAST.energy_ref,
        FAST.damage(e_end).0,
        sci(&errs)
    );
    assert!(e_end > FAST.energy_ref, "the test must damage the specimen");
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        println!("  ratio {ratio:.2}");
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }
    assert!(errs[3] < 1e-9);
}

#[test]
fn stiffness_falls_monotonically_with_energy() {
    let cfg = PlantConfig { specimen: specimen(FAST), ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    let (mut e_prev, mut k_prev) = (0.0, SPECIMEN_6_6HZ.k_b);
    assert_eq!(pl.outputs(0.0).specimen_stiffness, k_prev);
    for k in 0..4000 {
        let t = k as f64 * 2e-4;
        pl.step(t, 2e-4, 5.0 * command(t), 0.0);
        let o = pl.outputs(0.0);
        let (e, kb) = (o.specimen_dissipated_energy, o.specimen_stiffness);
        assert!(e >= e_prev && kb <= k_prev, "t = {t}: E {e_prev} -> {e}, K {k_prev} -> {kb}");
        // K_b(E) = K_b0 (1 − d(E)), and D = K_b u + C_b u̇ with it.
        let d = FAST.damage_max * (1.0 - (-e / FAST.energy_ref).exp());
        assert!((kb / (SPECIMEN_6_6HZ.k_b * (1.0 - d)) - 1.0).abs() < 1e-14);
        assert!((o.specimen_damage - d).abs() < 1e-14);
        let u = o.table_displacement - o.specimen_displacement;
        let ud = o.table_velocity - o.specimen_velocity;
        let d7 = kb * u + SPECIMEN_6_6HZ.c_b * ud;
        assert!((o.specimen_force - d7).abs() < 1e-9 * (1.0 + d7.abs()), "{} vs {d7}", o.specimen_force);
        (e_prev, k_prev) = (e, kb);
    }
    println!("after 0.8 s: E = {e_prev:.3} J, K_b = {k_prev:.4e} N/m");
    assert!(k_prev < 0.6 * SPECIMEN_6_6HZ.k_b);
}

#[test]
fn infinite_reference_energy_is_the_linear_specimen() {
    let never = EnergyDamage { energy_ref: f64::INFINITY, damage_max: 0.653 };
    let lin: Vec<Abs> = ours(SPECIMEN_6_6HZ.into(), 2e-4).iter().map(|s| s.0).collect();
    let inf: Vec<Abs> = ours(specimen(never), 2e-4).iter().map(|s| s.0).collect();
    let e_inf = rel_err(&lin, &inf);
    // A huge but finite E_ref (what an FMU parameter can be) differs by O(E/E_ref).
    let big = EnergyDamage { energy_ref: 1e12, damage_max: 0.653 };
    let e_big = rel_err(&lin, &ours(specimen(big), 2e-4).iter().map(|s| s.0).collect::<Vec<_>>());
    println!("E_ref = inf vs linear: {e_inf:.2e}; E_ref = 1e12 J: {e_big:.2e}");
    assert!(e_inf < 1e-13);
    assert!(e_big < 1e-9);
}
