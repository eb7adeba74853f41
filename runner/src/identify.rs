//! Least-squares identification of the actuator's K_sv, K_a and C_al from its
//! own signals (valve command V_e, piston displacement Y_p, cylinder pressure
//! P_m), whatever stands on the table.
//!
//! The flow balance of the cylinder (valve model, eq. 1, and continuity, eq. 2)
//!
//! ```text
//! A_a s Y_p = K_sv · ω_sv²/(s² + 2ζ_sv ω_sv s + ω_sv²) · V_e − K_a s P_m − C_al P_m
//! ```
//!
//! is linear in (K_sv, K_a, C_al) once A_a, ω_sv and ζ_sv are known. Every
//! signal is filtered by the same L(s) = (ω_f/(s + ω_f))³, ω_f = 2π·100 Hz,
//! which makes the derivatives proper and removes what the sampling cannot
//! represent. The filters are discretised exactly for how each signal
//! behaves between samples: V_e is held by the master (zero-order hold, exact),
//! Y_p and P_m are samples of smooth signals and are interpolated linearly
//! (first-order hold, error (ωT)²/12 ≈ 1.3e-5 at 10 Hz). The regression is
//! solved by QR (modified Gram–Schmidt on RMS-scaled columns).

/// What the identification takes as known.
#[derive(Clone, Copy, Debug)]
pub struct Known {
    /// Sample period of the record \[s\].
    pub ts: f64,
    /// Piston area A_a \[m²\].
    pub a_a: f64,
    /// Servo-valve natural frequency ω_sv \[rad/s\].
    pub omega_sv: f64,
    /// Servo-valve damping ratio ζ_sv.
    pub zeta_sv: f64,
    /// Corner of the triple low-pass L(s) \[Hz\].
    pub filter_hz: f64,
}

/// Identified parameters with their standard errors.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    /// K_sv \[m³/(s·V)\], K_a \[m³/Pa\], C_al \[m³/(s·Pa)\].
    pub value: [f64; 3],
    /// Standard errors of `value`, from the residual variance and (XᵀX)⁻¹
    /// (white-residual assumption; the filtered residual is coloured, so read
    /// them as a lower bound).
    pub std_error: [f64; 3],
    /// RMS of the residual over RMS of A_a s L Y_p.
    pub residual: f64,
    /// Samples used.
    pub samples: usize,
}

type Mat = Vec<Vec<f64>>;

fn mat_mul(a: &Mat, b: &Mat) -> Mat {
    let n = a.len();
    let m = b[0].len();
    let k = b.len();
    (0..n).map(|i| (0..m).map(|j| (0..k).map(|l| a[i][l] * b[l][j]).sum()).collect()).collect()
}

/// e^M by scaling and squaring with a 20-term Taylor series (‖M/2^s‖ < 0.5:
/// truncation below 1e-20).
fn expm(m: &Mat) -> Mat {
    let n = m.len();
    let norm = m.iter().map(|r| r.iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max);
    let s = if norm > 0.5 { (norm / 0.5).log2().ceil() as i32 } else { 0 };
    let scale = 0.5f64.powi(s);
    let a: Mat = m.iter().map(|r| r.iter().map(|x| x * scale).collect()).collect();
    let mut result: Mat = (0..n).map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
    let mut term = result.clone();
    for k in 1..=20 {
        term = mat_mul(&term, &a);
        for r in term.iter_mut() {
            for x in r.iter_mut() {
                *x /= k as f64;
            }
        }
        for i in 0..n {
            for j in 0..n {
                result[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        result = mat_mul(&result, &result);
    }
    result
}

/// A continuous single-input system discretised exactly for a held (ZOH) or
/// linearly interpolated (FOH) input: x⁺ = Φx + Γ₀u_n + Γ₁(u_{n+1} − u_n).
struct Discrete {
    phi: Mat,
    g0: Vec<f64>,
    g1: Vec<f64>,
}

impl Discrete {
    /// From (A, B) at period `ts`, via the exponential of the augmented matrix
    /// [[A, B, 0], [0, 0, 1/T], [0, 0, 0]]·T.
    fn new(a: &Mat, b: &[f64], ts: f64) -> Self {
        let n = a.len();
        let mut m: Mat = vec![vec![0.0; n + 2]; n + 2];
        for i in 0..n {
            for j in 0..n {
                m[i][j] = a[i][j] * ts;
            }
            m[i][n] = b[i] * ts;
        }
        m[n][n + 1] = 1.0;
        let e = expm(&m);
        Discrete {
            phi: (0..n).map(|i| e[i][..n].to_vec()).collect(),
            g0: (0..n).map(|i| e[i][n]).collect(),
            g1: (0..n).map(|i| e[i][n + 1]).collect(),
        }
    }

    /// States at every sample for input `u` (from rest); `foh` selects the interpolation.
    fn run(&self, u: &[f64], foh: bool) -> Vec<Vec<f64>> {
        let n = self.phi.len();
        let mut x = vec![0.0; n];
        let mut out = Vec::with_capacity(u.len());
        for k in 0..u.len() {
            out.push(x.clone());
            let du = if foh && k + 1 < u.len() { u[k + 1] - u[k] } else { 0.0 };
            let next: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| self.phi[i][j] * x[j]).sum::<f64>() + self.g0[i] * u[k] + self.g1[i] * du)
                .collect();
            x = next;
        }
        out
    }
}

/// L(s) = (w/(s+w))³ as a chain x₀' = −w x₀ + w u, x₁' = −w x₁ + w x₀, x₂' = −w x₂ + w x₁;
/// output x₂, derivative w (x₁ − x₂).
fn low_pass(w: f64) -> (Mat, Vec<f64>) {
    (vec![vec![-w, 0.0, 0.0], vec![w, -w, 0.0], vec![0.0, w, -w]], vec![w, 0.0, 0.0])
}

/// Identify (K_sv, K_a, C_al) from the three records (equal lengths, at `k.ts`),
/// fitting the samples `fit` (the filters run over the whole record from rest).
pub fn identify(
    v_e: &[f64],
    y_p: &[f64],
    p_m: &[f64],
    k: &Known,
    fit: std::ops::Range<usize>,
) -> Result<Estimate, String> {
    let n = v_e.len();
    if y_p.len() != n || p_m.len() != n {
        return Err(format!("identify: records of {n}, {} and {} samples must be equally long", y_p.len(), p_m.len()));
    }
    if fit.end > n || fit.len() < 1000 {
        return Err(format!("identify: fitting samples {fit:?} of {n}: at least 1000, within the record"));
    }
    let wf = 2.0 * std::f64::consts::PI * k.filter_hz;
    let (al, bl) = low_pass(wf);
    // Valve then filter: q'' = −2ζω q' − ω² q + ω² V, then L on q (5 states).
    let w = k.omega_sv;
    let mut av: Mat = vec![vec![0.0; 5]; 5];
    av[0][1] = 1.0;
    av[1][0] = -w * w;
    av[1][1] = -2.0 * k.zeta_sv * w;
    for i in 0..3 {
        for j in 0..3 {
            av[2 + i][2 + j] = al[i][j];
        }
    }
    av[2][0] = wf; // L's input is q
    let bv = vec![0.0, w * w, 0.0, 0.0, 0.0];
    let lp = Discrete::new(&al, &bl, k.ts);
    let valve = Discrete::new(&av, &bv, k.ts);
    let xv = valve.run(v_e, false);
    let xy = lp.run(y_p, true);
    let xp = lp.run(p_m, true);
    let y: Vec<f64> = xy[fit.clone()].iter().map(|x| k.a_a * wf * (x[1] - x[2])).collect();
    let cols: [Vec<f64>; 3] = [
        xv[fit.clone()].iter().map(|x| x[4]).collect(),
        xp[fit.clone()].iter().map(|x| -wf * (x[1] - x[2])).collect(),
        xp[fit].iter().map(|x| -x[2]).collect(),
    ];
    least_squares(&cols, &y)
}

/// min ‖y − Σ θ_i c_i‖ by modified Gram–Schmidt on RMS-scaled columns.
fn least_squares(cols: &[Vec<f64>; 3], y: &[f64]) -> Result<Estimate, String> {
    let n = y.len();
    let rms = |c: &[f64]| (c.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
    let scale: Vec<f64> = cols.iter().map(|c| rms(c)).collect();
    if scale.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err("identify: a regressor is zero or not finite; the record does not excite the actuator".into());
    }
    let mut q: Vec<Vec<f64>> = cols.iter().zip(&scale).map(|(c, s)| c.iter().map(|x| x / s).collect()).collect();
    let mut r = [[0.0; 3]; 3];
    for j in 0..3 {
        for i in 0..j {
            let d: f64 = q[i].iter().zip(&q[j]).map(|(a, b)| a * b).sum();
            r[i][j] = d;
            let qi = q[i].clone();
            for (x, a) in q[j].iter_mut().zip(&qi) {
                *x -= d * a;
            }
        }
        let norm = q[j].iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm < 1e-9 * (n as f64).sqrt() {
            return Err(format!("identify: regressor {} is (nearly) a combination of the others", j + 1));
        }
        r[j][j] = norm;
        for x in q[j].iter_mut() {
            *x /= norm;
        }
    }
    let qty: Vec<f64> = (0..3).map(|i| q[i].iter().zip(y).map(|(a, b)| a * b).sum()).collect();
    let mut theta = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|j| r[i][j] * theta[j]).sum();
        theta[i] = (qty[i] - s) / r[i][i];
    }
    let resid: Vec<f64> =
        (0..n).map(|t| y[t] - (0..3).map(|i| theta[i] * cols[i][t] / scale[i]).sum::<f64>()).collect();
    let sigma2 = resid.iter().map(|x| x * x).sum::<f64>() / (n - 3) as f64;
    // (RᵀR)⁻¹ diagonal: rows of R⁻¹ squared and summed.
    let mut rinv = [[0.0; 3]; 3];
    for j in 0..3 {
        rinv[j][j] = 1.0 / r[j][j];
        for i in (0..j).rev() {
            let s: f64 = (i + 1..=j).map(|l| r[i][l] * rinv[l][j]).sum();
            rinv[i][j] = -s / r[i][i];
        }
    }
    let mut value = [0.0; 3];
    let mut std_error = [0.0; 3];
    for i in 0..3 {
        value[i] = theta[i] / scale[i];
        let var: f64 = (0..3).map(|j| rinv[i][j] * rinv[i][j]).sum::<f64>() * sigma2;
        std_error[i] = var.sqrt() / scale[i];
    }
    Ok(Estimate { value, std_error, residual: rms(&resid) / rms(y), samples: n })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_rotation_and_a_decay() {
        // e^{[[0, t], [−t, 0]]} = [[cos t, sin t], [−sin t, cos t]]; e^{−3} exactly to rounding.
        let t = 2.5;
        let e = expm(&vec![vec![0.0, t], vec![-t, 0.0]]);
        assert!((e[0][0] - t.cos()).abs() < 1e-14 && (e[0][1] - t.sin()).abs() < 1e-14);
        let d = expm(&vec![vec![-3.0]]);
        assert!((d[0][0] / (-3.0f64).exp() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn exact_linear_data_gives_the_parameters_back() {
        // Columns of independent signals and y their exact combination: QR
        // recovers θ to rounding (1e-12 relative for these scalings).
        let n = 5000;
        let c0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.01).sin() * 1e-3).collect();
        let c1: Vec<f64> = (0..n).map(|i| (i as f64 * 0.037).cos() * 1e4).collect();
        let c2: Vec<f64> = (0..n).map(|i| ((i as f64 * 0.0051).sin() + 0.2) * 1e6).collect();
        let theta = [4.01e-4, 1.42e-13, 9.37e-12];
        let y: Vec<f64> = (0..n).map(|i| theta[0] * c0[i] + theta[1] * c1[i] + theta[2] * c2[i]).collect();
        let e = least_squares(&[c0, c1, c2], &y).unwrap();
        for (i, (v, t)) in e.value.iter().zip(theta).enumerate() {
            assert!((v / t - 1.0).abs() < 1e-12, "θ{i} = {v:e}");
        }
        assert!(e.residual < 1e-12);
    }
}
