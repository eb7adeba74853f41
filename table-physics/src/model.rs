//! The linear state-space model ẋ = A x + b_v V_e + b_f F of eqs (1)-(7),
//! and its natural frequencies.
//!
//! Positions and velocities are kept *relative* where the forces need them:
//! the coupling deflection Y_p − Y_t and the specimen deflection Y_t − Y_z are
//! states, so N_t (eq 4) and D (eq 7) are computed without cancellation even
//! when the table has moved far (the model has a free rigid-body position).

use crate::params::PlantParams;
use crate::specimen::Specimen;
use nalgebra::{SMatrix, SVector};
use std::f64::consts::TAU;

/// Number of states.
pub const N: usize = 9;
/// 9×9 real matrix.
pub type Mat = SMatrix<f64, N, N>;
/// 9-vector.
pub type Vec9 = SVector<f64, N>;

/// State index: valve flow state q_v \[m³/s\] (eq 1; Q_m = q_v − C_al P_m).
pub const Q_V: usize = 0;
/// State index: dq_v/dt \[m³/s²\].
pub const DQ_V: usize = 1;
/// State index: cylinder differential pressure P_m \[Pa\].
pub const P_M: usize = 2;
/// State index: table displacement Y_t \[m\].
pub const Y_T: usize = 3;
/// State index: table velocity Ẏ_t \[m/s\].
pub const V_T: usize = 4;
/// State index: coupling deflection Y_p − Y_t \[m\].
pub const E_J: usize = 5;
/// State index: coupling deflection rate Ẏ_p − Ẏ_t \[m/s\].
pub const V_J: usize = 6;
/// State index: specimen deflection Y_t − Y_z \[m\] (0 without a simulated specimen).
pub const E_B: usize = 7;
/// State index: specimen deflection rate Ẏ_t − Ẏ_z \[m/s\].
pub const V_B: usize = 8;

/// ẋ = A x + b_v V_e + b_f F, where F is an extra force added to D (the
/// external specimen force, or the stiffness change of a degrading specimen).
/// States are ordered as the index constants of this module.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearModel {
    /// System matrix, with the specimen at its reference stiffness.
    pub a: Mat,
    /// Input vector of the valve command V_e \[V\].
    pub b_v: Vec9,
    /// Input vector of an extra specimen force F \[N\] (acts like D).
    pub b_f: Vec9,
}

impl LinearModel {
    /// Builds the model; a degrading specimen enters at its start stiffness.
    pub fn new(p: &PlantParams, s: &Specimen) -> LinearModel {
        let e = |i: usize| Vec9::ith(i, 1.0).transpose();
        // N_t = C_j (Ẏ_p − Ẏ_t) + K_j (Y_p − Y_t), eq (4).
        let n_t = e(V_J) * p.c_j + e(E_J) * p.k_j;
        // D = C_b (Ẏ_t − Ẏ_z) + K_b (Y_t − Y_z), eq (7).
        let (d, m_b) = match s.mass() {
            Some(m_b) => (e(V_B) * s.damping() + e(E_B) * s.reference_stiffness(), m_b),
            None => (e(V_B) * 0.0, f64::INFINITY),
        };
        // Ÿ_t = (N_t − D)/M_t, eq (5); Ÿ_p = (A_a P_m − N_t − C_af Ẏ_p)/M_a, eq (3).
        let acc_t = (n_t - d) / p.m_t;
        let acc_p = (e(P_M) * p.a_a - n_t - (e(V_T) + e(V_J)) * p.c_af) / p.m_a;
        let w2 = p.omega_sv * p.omega_sv;

        let mut a = Mat::zeros();
        // Eq (1): q̈_v + 2ζω q̇_v + ω² q_v = K_sv ω² V_e.
        a[(Q_V, DQ_V)] = 1.0;
        a[(DQ_V, Q_V)] = -w2;
        a[(DQ_V, DQ_V)] = -2.0 * p.zeta_sv * p.omega_sv;
        // Eq (2): K_a Ṗ_m = q_v − C_al P_m − A_a Ẏ_p.
        a.set_row(P_M, &((e(Q_V) - e(P_M) * p.c_al - (e(V_T) + e(V_J)) * p.a_a) / p.k_a));
        a[(Y_T, V_T)] = 1.0;
        a.set_row(V_T, &acc_t);
        a[(E_J, V_J)] = 1.0;
        a.set_row(V_J, &(acc_p - acc_t));
        let mut b_f = Vec9::zeros();
        b_f[V_T] = -1.0 / p.m_t;
        b_f[V_J] = 1.0 / p.m_t;
        if s.has_states() {
            // Ÿ_z = D/M_b, eq (6).
            a[(E_B, V_B)] = 1.0;
            a.set_row(V_B, &(acc_t - d / m_b));
            b_f[V_B] = -1.0 / p.m_t - 1.0 / m_b;
        }
        let mut b_v = Vec9::zeros();
        b_v[DQ_V] = p.k_sv * w2;
        LinearModel { a, b_v, b_f }
    }
}

/// M x, summed over the columns in order (as nalgebra does), written out:
/// fewer instructions than nalgebra's generic product for this size.
///
/// Where the CPU has AVX the same sums run four rows at a time: the products
/// and additions are the same IEEE operations in the same order (AVX without
/// FMA, and Rust never contracts a multiply and an add), so the result is
/// bit for bit the baseline's, on any x86-64. This product is most of the
/// plant's step.
#[inline]
pub(crate) fn mat_vec(m: &Mat, x: &Vec9) -> Vec9 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, checked just above.
        return unsafe { mat_vec_avx(m, x) };
    }
    mat_vec_baseline(m, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline(never)]
unsafe fn mat_vec_avx(m: &Mat, x: &Vec9) -> Vec9 {
    mat_vec_in_order(m, x)
}

#[inline(never)]
fn mat_vec_baseline(m: &Mat, x: &Vec9) -> Vec9 {
    mat_vec_in_order(m, x)
}

/// [`mat_vec`] inlined, without AVX: for a product whose result a chain of
/// dependent operations takes up at once (the series of a varying step).
/// There the AVX call cost 3–9 ns more than it saved: its result is stored
/// four lanes wide and read back one value at a time.
#[inline(always)]
pub(crate) fn mat_vec_in_order(m: &Mat, x: &Vec9) -> Vec9 {
    let a = m.as_slice();
    let mut y = [0.0; N];
    for (j, col) in a.chunks_exact(N).enumerate() {
        let xj = x[j];
        for i in 0..N {
            y[i] += col[i] * xj;
        }
    }
    Vec9::from(y)
}

/// The columns each row of A can hold, by [`LinearModel::new`]'s equations:
/// 21 of the 81 entries. [`flow`] multiplies through these only.
const PATTERN: [&[usize]; N] = [
    &[DQ_V],
    &[Q_V, DQ_V],
    &[Q_V, P_M, V_T, V_J],
    &[V_T],
    &[E_J, V_J, E_B, V_B],
    &[V_J],
    &[P_M, V_T, E_J, V_J, E_B, V_B],
    &[V_B],
    &[E_J, V_J, E_B, V_B],
];

/// True when every nonzero of `a` lies in [`PATTERN`], so [`flow`] is A x.
pub(crate) fn fits_pattern(a: &Mat) -> bool {
    (0..N).all(|i| (0..N).all(|j| a[(i, j)] == 0.0 || PATTERN[i].contains(&j)))
}

/// A x through the nonzeros of [`PATTERN`] (a quarter of [`mat_vec`]'s work),
/// for a matrix that [`fits_pattern`]; written out so that it compiles to
/// straight-line code.
#[inline(always)]
pub(crate) fn flow(a: &Mat, x: &Vec9) -> Vec9 {
    let e = |i: usize, j: usize| a[(i, j)] * x[j];
    Vec9::from([
        e(Q_V, DQ_V),
        e(DQ_V, Q_V) + e(DQ_V, DQ_V),
        e(P_M, Q_V) + e(P_M, P_M) + e(P_M, V_T) + e(P_M, V_J),
        e(Y_T, V_T),
        e(V_T, E_J) + e(V_T, V_J) + e(V_T, E_B) + e(V_T, V_B),
        e(E_J, V_J),
        e(V_J, P_M) + e(V_J, V_T) + e(V_J, E_J) + e(V_J, V_J) + e(V_J, E_B) + e(V_J, V_B),
        e(E_B, V_B),
        e(V_B, E_J) + e(V_B, V_J) + e(V_B, E_B) + e(V_B, V_B),
    ])
}

/// One oscillatory mode (complex pole pair) or real pole of the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Undamped natural frequency |λ|/2π \[Hz\].
    pub frequency: f64,
    /// Damping ratio −Re λ/|λ| (1 for a real stable pole).
    pub damping_ratio: f64,
    /// True for a complex pair, false for a real pole.
    pub oscillatory: bool,
}

/// All poles of the plant (eigenvalues of A, balanced first because its
/// entries span 17 decades), one [`Mode`] per complex pair or real pole,
/// sorted by frequency. Zero eigenvalues (free table position) are omitted.
pub fn modes(p: &PlantParams, s: &Specimen) -> Vec<Mode> {
    let (ab, _) = crate::linalg::balance(&LinearModel::new(p, s).a);
    let scale = ab.abs().max();
    let mut out: Vec<Mode> = ab
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im >= 0.0 && l.norm() > 1e-12 * scale)
        .map(|l| Mode {
            frequency: l.norm() / TAU,
            damping_ratio: -l.re / l.norm(),
            // Real eigenvalues come out with |Im| at rounding level.
            oscillatory: l.im > 1e-9 * l.norm(),
        })
        .collect();
    out.sort_by(|x, y| x.frequency.total_cmp(&y.frequency));
    out
}

/// The coupling mode: the piston oscillating between the oil column and the
/// coupling spring (≈ 301 Hz with Table 1). Taken as the highest oscillatory
/// mode of [`modes`] (`None` if there is no oscillatory mode).
pub fn coupling_mode(p: &PlantParams, s: &Specimen) -> Option<Mode> {
    let m: Vec<Mode> = modes(p, s).into_iter().filter(|m| m.oscillatory).collect();
    m.last().copied()
}

/// The oil-column mode: table and piston together on the oil column in series
/// with the coupling (≈ 37.8 Hz with Table 1). Taken as the second-highest
/// oscillatory mode of [`modes`], so it is valid while the specimen resonance
/// lies below it (true for all the paper's specimens). `None` if there are
/// fewer than two oscillatory modes.
pub fn oil_column_mode(p: &PlantParams, s: &Specimen) -> Option<Mode> {
    let m: Vec<Mode> = modes(p, s).into_iter().filter(|m| m.oscillatory).collect();
    m.len().checked_sub(2).map(|i| m[i])
}

/// Hydraulic stiffness of the oil column A_a²/K_a \[N/m\]: with the valve flow
/// held, eq (2) makes the oil a spring between cylinder and piston.
pub fn oil_column_stiffness(p: &PlantParams) -> f64 {
    p.a_a * p.a_a / p.k_a
}

/// Classical oil-column frequency √(K_h/(M_a+M_t))/2π \[Hz\] for a rigid
/// coupling (48.6 Hz with Table 1). With Table 1, K_j is only 1.5·K_h, so the
/// coupling is not rigid and [`two_mass_frequencies`] is the right estimate.
pub fn rigid_oil_column_frequency(p: &PlantParams) -> f64 {
    (oil_column_stiffness(p) / (p.m_a + p.m_t)).sqrt() / TAU
}

/// Undamped natural frequencies \[Hz\] of the two-mass model with the valve
/// flow held and no specimen: piston M_a on the oil spring K_h = A_a²/K_a,
/// table M_t on the coupling K_j. Returns \[oil-column mode, coupling mode\],
/// the roots of M_a M_t ω⁴ − (M_a K_j + M_t (K_h + K_j)) ω² + K_h K_j = 0.
pub fn two_mass_frequencies(p: &PlantParams) -> [f64; 2] {
    let kh = oil_column_stiffness(p);
    let a = p.m_a * p.m_t;
    let b = p.m_a * p.k_j + p.m_t * (kh + p.k_j);
    let c = kh * p.k_j;
    let disc = (b * b - 4.0 * a * c).sqrt();
    // Stable pair of roots: the large one directly, the small one via c/(a·big).
    let w2_high = (b + disc) / (2.0 * a);
    let w2_low = c / (a * w2_high);
    [w2_low.sqrt() / TAU, w2_high.sqrt() / TAU]
}

/// Steady piston (and table) velocity \[m/s\] under a constant command V_e with
/// no specimen force. At steady velocity v nothing accelerates, so eq (5)
/// gives N_t = 0, eq (3) gives A_a P_m = C_af v, eq (1) gives q_v = K_sv V_e
/// and eq (2) with Ṗ_m = 0 gives q_v = A_a v + C_al P_m. Hence
/// v = K_sv V_e / (A_a + C_al C_af / A_a).
pub fn steady_piston_velocity(p: &PlantParams, v_e: f64) -> f64 {
    p.k_sv * v_e / (p.a_a + p.c_al * p.c_af / p.a_a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Entries over the magnitudes A and Φ hold (1e-5 .. 1e13), of both signs,
    /// with subnormals and zeros among them: the AVX product must round each
    /// sum as the baseline does, so every bit agrees.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx_product_is_the_baseline_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("no AVX on this CPU: only the baseline product runs here");
            return;
        }
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            match seed % 11 {
                0 => 0.0,
                1 => 1e-310 * u,
                _ => (if seed & 1 == 0 { 1.0 } else { -1.0 }) * 10f64.powf(-5.0 + 18.0 * u),
            }
        };
        for _ in 0..2000 {
            let m = Mat::from_fn(|_, _| next());
            let x = Vec9::from_fn(|_, _| next());
            // SAFETY: AVX is present, checked above.
            let avx = unsafe { mat_vec_avx(&m, &x) };
            let base = mat_vec_baseline(&m, &x);
            for i in 0..N {
                assert_eq!(avx[i].to_bits(), base[i].to_bits(), "row {i}: {} against {}", avx[i], base[i]);
            }
        }
    }
}
