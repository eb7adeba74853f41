//! Physics against closed forms: steady velocity, natural frequencies,
//! eq (7), Newton's law on the table.

mod common;

use common::command;
use std::f64::consts::TAU;
use table_physics::{
    coupling_mode, modes, oil_column_mode, specimen_frequency, steady_piston_velocity, two_mass_frequencies, Plant,
    PlantConfig, Specimen, SPECIMEN_13_2HZ, SPECIMEN_3_9HZ, SPECIMEN_6_6HZ, TABLE1,
};

#[test]
fn steady_piston_velocity_matches_closed_form() {
    // Bare table, constant 1 V. The slowest transients are the valve pole at
    // 141 rad/s and the oil-column mode (decay rate ζω ≈ 22 s⁻¹), so after 2 s
    // they are below e⁻⁴⁴ ≈ 1e-19: only rounding separates the plant from
    // v = K_sv V / (A_a + C_al C_af / A_a), hence the 1e-9 bound.
    let mut pl = Plant::new(&PlantConfig::default(), 0.0).unwrap();
    for k in 0..10_000 {
        pl.step(k as f64 * 2e-4, 2e-4, 1.0, 0.0);
    }
    let o = pl.outputs(0.0);
    let v = steady_piston_velocity(&TABLE1, 1.0);
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    println!(
        "steady v = {v:.9} m/s; piston {:.2e}, table {:.2e}, P_m {:.2e} relative off",
        rel(o.piston_velocity, v),
        rel(o.table_velocity, v),
        rel(o.cylinder_pressure, TABLE1.c_af * v / TABLE1.a_a)
    );
    assert!(rel(o.piston_velocity, v) < 1e-9);
    assert!(rel(o.table_velocity, v) < 1e-9);
    // Eq (3) with no acceleration and N_t = 0: A_a P_m = C_af v.
    assert!(rel(o.cylinder_pressure, TABLE1.c_af * v / TABLE1.a_a) < 1e-9);
    // Eq (5): nothing accelerates, so N_t = 0 (compare with the friction force).
    assert!(o.coupling_force.abs() < 1e-9 * TABLE1.c_af * v);
    assert!(o.table_acceleration.abs() < 1e-9);
}

#[test]
fn undamped_modes_match_two_mass_closed_form() {
    // Without C_al, C_af, C_j the mechanical part is exactly the two-mass
    // system of `two_mass_frequencies`; the eigenvalues of the balanced A
    // agree to rounding (measured ≈ 1e-15), bound 1e-9.
    let p = table_physics::PlantParams { c_al: 0.0, c_af: 0.0, c_j: 0.0, ..TABLE1 };
    let [f_oil, f_cpl] = two_mass_frequencies(&p);
    let oil = oil_column_mode(&p, &Specimen::None).unwrap();
    let cpl = coupling_mode(&p, &Specimen::None).unwrap();
    println!(
        "two-mass closed form {f_oil:.6} / {f_cpl:.6} Hz; eigenvalues {:.6} / {:.6} Hz",
        oil.frequency, cpl.frequency
    );
    assert!((oil.frequency / f_oil - 1.0).abs() < 1e-9);
    assert!((cpl.frequency / f_cpl - 1.0).abs() < 1e-9);
    assert!(oil.damping_ratio.abs() < 1e-9 && cpl.damping_ratio.abs() < 1e-9);
}

#[test]
fn damped_modes_near_closed_form() {
    // With Table 1 damping both modes have ζ ≈ 0.09; non-proportional damping
    // moves |λ| by O(ζ²) ≈ 1 %, so the closed form holds to 0.5 %
    // (measured 0.05 % and 0.09 %). The valve block is decoupled from the
    // rest (P_m does not act on q_v), so its real poles
    // ω_sv (ζ ± √(ζ² − 1)) are exact (bound 1e-9).
    let [f_oil, f_cpl] = two_mass_frequencies(&TABLE1);
    let oil = oil_column_mode(&TABLE1, &Specimen::None).unwrap();
    let cpl = coupling_mode(&TABLE1, &Specimen::None).unwrap();
    println!(
        "Table 1: oil column {:.4} Hz (zeta {:.4}) vs {f_oil:.4}; coupling {:.4} Hz (zeta {:.4}) vs {f_cpl:.4}",
        oil.frequency, oil.damping_ratio, cpl.frequency, cpl.damping_ratio
    );
    assert!((oil.frequency / f_oil - 1.0).abs() < 5e-3);
    assert!((cpl.frequency / f_cpl - 1.0).abs() < 5e-3);
    let (w, z) = (TABLE1.omega_sv, TABLE1.zeta_sv);
    let valve: Vec<f64> =
        modes(&TABLE1, &Specimen::None).iter().filter(|m| !m.oscillatory).map(|m| m.frequency * TAU).collect();
    let expect = [w * (z - (z * z - 1.0).sqrt()), w * (z + (z * z - 1.0).sqrt())];
    println!("valve poles {valve:?} rad/s, closed form {expect:?}");
    assert_eq!(valve.len(), 2);
    for (a, b) in valve.iter().zip(expect) {
        assert!((a / b - 1.0).abs() < 1e-9);
    }
}

#[test]
fn specimen_frequencies() {
    // docs/paper-reading.md#k_b: 3.860, 6.552, 13.203 Hz (rounded to 1e-3 Hz), damping ratio
    // C_b / (2 √(K_b M_b)) ≈ 0.001: the printed C_b give 0.0009993, 0.0010027
    // and 0.0010008, so 0.5 %.
    for (s, f) in [(SPECIMEN_3_9HZ, 3.860), (SPECIMEN_6_6HZ, 6.552), (SPECIMEN_13_2HZ, 13.203)] {
        let fs = specimen_frequency(s.m_b, s.k_b);
        let zeta = s.c_b / (2.0 * (s.k_b * s.m_b).sqrt());
        assert!((fs - f).abs() < 1e-3, "{fs}");
        assert!((zeta - 0.001).abs() < 5e-6, "{zeta}");
        // The plant's eigenvalue is the same when the table cannot move: with
        // M_t = 1e12 kg the base correction is O(M_b/M_t) (bound 1e-6 Hz).
        // (The oil-column mode of such a table drops to µHz: pick the mode
        // nearest the specimen's.)
        let heavy = table_physics::PlantParams { m_t: 1e12, ..TABLE1 };
        let m = modes(&heavy, &s.specimen())
            .into_iter()
            .min_by(|a, b| (a.frequency - fs).abs().total_cmp(&(b.frequency - fs).abs()))
            .unwrap();
        assert!((m.frequency - fs).abs() < 1e-6, "{}", m.frequency);
        assert!((m.damping_ratio - zeta).abs() < 1e-6);
        // On the real table (which yields a little: oil column and leakage)
        // the specimen mode is lower by 0.1-1.3 %.
        let real = modes(&TABLE1, &s.specimen())[0];
        println!(
            "specimen {fs:.4} Hz (zeta {zeta:.5}); on the table {:.4} Hz (zeta {:.5})",
            real.frequency, real.damping_ratio
        );
        assert!(real.frequency < fs && real.frequency > 0.98 * fs);
    }
}

#[test]
fn reaction_force_is_eq7_and_table_obeys_eq5() {
    // D must equal C_b (Ẏ_t − Ẏ_z) + K_b (Y_t − Y_z) computed from the
    // outputs, and Ÿ_t = (N_t − D)/M_t. The outputs are built from the
    // relative states, so recomputing from absolute positions only adds
    // cancellation rounding: ≈ 1e-16 · |Y_t| / |Y_t − Y_z| (bound 1e-12).
    let s = SPECIMEN_6_6HZ;
    let cfg = PlantConfig { specimen: s.specimen(), ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    let (mut worst7, mut worst5, mut peak) = (0.0_f64, 0.0_f64, 0.0_f64);
    for k in 0..5000 {
        let t = k as f64 * 2e-4;
        pl.step(t, 2e-4, command(t), 0.0);
        let o = pl.outputs(0.0);
        let d7 =
            s.c_b * (o.table_velocity - o.specimen_velocity) + s.k_b * (o.table_displacement - o.specimen_displacement);
        worst7 = worst7.max((d7 - o.specimen_force).abs());
        worst5 = worst5.max(((o.coupling_force - o.specimen_force) / TABLE1.m_t - o.table_acceleration).abs());
        peak = peak.max(o.specimen_force.abs());
    }
    println!("eq 7 residual {:.2e} of peak D = {peak:.1} N; eq 5 residual {worst5:.2e} m/s2", worst7 / peak);
    assert!(worst7 < 1e-12 * peak);
    assert!(worst5 < 1e-12);
}

#[test]
fn external_force_feeds_through_to_acceleration() {
    let cfg = PlantConfig { specimen: Specimen::External, ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    for k in 0..1000 {
        let t = k as f64 * 2e-4;
        pl.step(t, 2e-4, command(t), 500.0);
    }
    let (o0, o1) = (pl.outputs(0.0), pl.outputs(1000.0));
    assert_eq!(o1.specimen_force, 1000.0);
    // Eq (5): D enters Ÿ_t directly with gain −1/M_t.
    let da = o1.table_acceleration - o0.table_acceleration;
    assert!((da + 1000.0 / TABLE1.m_t).abs() < 1e-12);
    assert_eq!((o0.specimen_displacement, o0.specimen_velocity), (0.0, 0.0));
}

#[test]
fn bare_table_has_no_specimen_motion() {
    let mut pl = Plant::new(&PlantConfig::default(), 0.0).unwrap();
    for k in 0..1000 {
        let t = k as f64 * 2e-4;
        pl.step(t, 2e-4, command(t), 1e6);
    }
    let o = pl.outputs(1e6);
    assert_eq!((o.specimen_force, o.specimen_displacement, o.specimen_velocity), (0.0, 0.0, 0.0));
    assert_eq!(pl.state()[7..], [0.0, 0.0]);
    assert!(o.table_velocity.abs() > 0.0);
}
