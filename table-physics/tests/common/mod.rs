//! Shared test helpers: an independent right-hand side of eqs (1)-(7) in
//! absolute coordinates, written straight from the paper (not from the
//! crate's state-space matrices), an RK4 integrator for it, and inputs.
#![allow(dead_code)]

use std::f64::consts::TAU;
use table_physics::{Plant, PlantParams, Specimen};

/// The crate's plant with specimen `spec` at internal steps of `h`, driven by
/// 5·[`command`] held over each of `chunks` chunks of `chunk` s (an integer
/// number of steps): `read` of the plant at the end of every chunk.
pub fn at_chunk_ends<T>(spec: Specimen, h: f64, chunk: f64, chunks: usize, read: impl Fn(&Plant) -> T) -> Vec<T> {
    let cfg = table_physics::PlantConfig { specimen: spec, ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    pl.set_max_internal_step(h).unwrap();
    let n = (chunk / h).round() as usize;
    let mut t = 0.0;
    (0..chunks)
        .map(|k| {
            for _ in 0..n {
                pl.step(t, h, 5.0 * command(k as f64 * chunk), 0.0);
                t += h;
            }
            read(&pl)
        })
        .collect()
}

/// Absolute state: [q_v, q̇_v, P_m, Y_p, Ẏ_p, Y_t, Ẏ_t, Y_z, Ẏ_z].
pub type Abs = [f64; 9];

/// K_b(t) written independently of the crate: f_n drifts linearly.
pub fn k_b(s: &Specimen, t: f64) -> f64 {
    match *s {
        Specimen::Linear { k_b, .. } => k_b,
        Specimen::Degrading { m_b, f_start, f_end, t_start, t_end, .. } => {
            let tc = t.clamp(t_start, t_end);
            let f = f_start + (f_end - f_start) * (tc - t_start) / (t_end - t_start);
            m_b * (TAU * f).powi(2)
        }
        _ => 0.0,
    }
}

/// ż for eqs (1)-(7) with command `v` and external force `f` (External only).
pub fn rhs(p: &PlantParams, s: &Specimen, t: f64, z: &Abs, v: f64, f: f64) -> Abs {
    let [q, dq, pm, yp, vp, yt, vt, yz, vz] = *z;
    let w = p.omega_sv;
    let n_t = p.c_j * (vp - vt) + p.k_j * (yp - yt); // eq (4)
    let (d, m_b) = match *s {
        Specimen::None => (0.0, 1.0),
        Specimen::External => (f, 1.0),
        Specimen::Linear { m_b, c_b, .. } | Specimen::Degrading { m_b, c_b, .. } => {
            (c_b * (vt - vz) + k_b(s, t) * (yt - yz), m_b) // eq (7)
        }
        // These carry an extra state; their references are in their own tests.
        Specimen::BoucWen { .. } | Specimen::EnergyDegrading { .. } => {
            unimplemented!("rhs: use the reference in tests/bouc_wen.rs or tests/damage.rs")
        }
    };
    let specimen = s.has_states();
    [
        dq,
        p.k_sv * w * w * v - w * w * q - 2.0 * p.zeta_sv * w * dq, // eq (1)
        (q - p.c_al * pm - p.a_a * vp) / p.k_a,                    // eqs (1)-(2)
        vp,
        (p.a_a * pm - n_t - p.c_af * vp) / p.m_a, // eq (3)
        vt,
        (n_t - d) / p.m_t, // eq (5)
        if specimen { vz } else { 0.0 },
        if specimen { d / m_b } else { 0.0 }, // eq (6)
    ]
}

/// One classical RK4 step of length h from t.
pub fn rk4(p: &PlantParams, s: &Specimen, t: f64, z: &Abs, h: f64, v: f64, f: f64) -> Abs {
    let add = |a: &Abs, b: &Abs, c: f64| -> Abs { std::array::from_fn(|i| a[i] + c * b[i]) };
    let k1 = rhs(p, s, t, z, v, f);
    let k2 = rhs(p, s, t + h / 2.0, &add(z, &k1, h / 2.0), v, f);
    let k3 = rhs(p, s, t + h / 2.0, &add(z, &k2, h / 2.0), v, f);
    let k4 = rhs(p, s, t + h, &add(z, &k3, h), v, f);
    std::array::from_fn(|i| z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The plant's state in absolute coordinates.
pub fn absolute(pl: &Plant) -> Abs {
    let x = pl.state();
    let o = pl.outputs(0.0);
    [
        x[0],
        x[1],
        o.cylinder_pressure,
        o.piston_displacement,
        o.piston_velocity,
        o.table_displacement,
        o.table_velocity,
        o.specimen_displacement,
        o.specimen_velocity,
    ]
}

/// A zero-mean multisine command (1-20 Hz, ≈ 0.35 V RMS) at time t [V]:
/// bounded displacements, broadband excitation of every mode.
pub fn command(t: f64) -> f64 {
    (0..12)
        .map(|i| {
            let f = 1.0 + 1.7 * i as f64;
            0.15 * (TAU * f * t + 0.7 * (i * i) as f64).sin()
        })
        .sum()
}

/// Largest error of `b` against `a` over a trajectory, each component scaled
/// by its own largest magnitude in `a` (components that stay 0 are skipped).
pub fn rel_err(a: &[Abs], b: &[Abs]) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..9 {
        let scale = a.iter().map(|z| z[i].abs()).fold(0.0, f64::max);
        if scale == 0.0 {
            continue;
        }
        let e = a.iter().zip(b).map(|(x, y)| (x[i] - y[i]).abs()).fold(0.0, f64::max);
        worst = worst.max(e / scale);
    }
    worst
}

/// "1.23e-4, 5.6e-7, ..." for printing measured numbers.
pub fn sci(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(", ")
}
