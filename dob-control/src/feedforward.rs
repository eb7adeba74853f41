//! Integral compensation (paper Fig. 3, eq. 8): acceleration reference → displacement reference R.
//!
//! Read as in docs/paper-reading.md#compensator-filter, Fig. 3 is a two-integrator filter driven by
//! `R_s = a_ref/(K1 K2)`:
//!
//! ```text
//! R_a = R_s − C·R_v − B·R_d,   dR_v/dt = K1·R_a,   dR_d/dt = K2·R_v
//! ⇒ R_a = s²/d · R_s,  R_v = K1 s/d · R_s,  R_d = K1 K2/d · R_s,  d(s) = s² + K1 C s + K1 K2 B
//! R = A_I R_a + V_I R_v + R_d = (A_I s² + V_I K1 s + K1 K2)/(K1 K2 · d(s)) · a_ref      (eq. 8)
//! ```
//!
//! It is realised as that two-state system, x = [R_v, R_d], discretised with
//! the bilinear transform in state-space form (`A_d = (I−hA)⁻¹(I+hA)`,
//! `B_d = Ts (I−hA)⁻¹ B`, `C_d = C (I−hA)⁻¹`, `D_d = D + h C (I−hA)⁻¹ B`,
//! h = Ts/2), whose transfer functions are exactly the Tustin images of the
//! ones above. Two reasons for this rather than a biquad for R:
//! all of R, R_a, R_v, R_d come from the same two states at no extra cost,
//! and the state is updated in *delta form*, `x ← x + (A_d − I) x + B_d u`
//! with `A_d − I = Ts (I−hA)⁻¹ A` computed directly. The poles sit at
//! |z| ≈ 0.9998 (tuned: s = −1.2 ± j1.9 rad/s), where a biquad's
//! coefficients `1 + a1 + a2 ≈ 2e-7` cancel: measured, a TDF-II biquad
//! settles to the static R = 1/(K1 K2 B) with a 1.1e-9 relative error (tuned),
//! this form with 6e-14 (the limit is the increment falling below half an ulp
//! of the state, ≈ ulp/(2·Ts·|s_pole|) ≈ 2.5e-13).

use crate::complex::Complex;
use crate::params::ControllerParams;
use serde::{Deserialize, Serialize};

/// The compensator's internal signals (Fig. 3), all in metres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompensatorSignals {
    /// `R_a = s²/d · R_s` ("acceleration" channel).
    pub r_a: f64,
    /// `R_v = K1 s/d · R_s` ("velocity" channel).
    pub r_v: f64,
    /// `R_d = K1 K2/d · R_s` ("displacement" channel).
    pub r_d: f64,
    /// `R = A_I R_a + V_I R_v + R_d`, the displacement reference (eq. 8).
    pub r: f64,
}

/// Tustin-discretised integral compensator (two states, delta-form update).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IntegralCompensator {
    /// `A_d − I`.
    a_delta: [[f64; 2]; 2],
    /// `B_d`.
    b_d: [f64; 2],
    /// Output rows `C_d` for R_a, R_v, R_d, R.
    c_d: [[f64; 2]; 4],
    /// Feedthrough `D_d` for R_a, R_v, R_d, R.
    d_d: [f64; 4],
    /// State.
    x: [f64; 2],
    ts: f64,
}

/// Continuous `R/a_ref = (A_I s² + V_I K1 s + K1 K2)/(K1 K2 d(s))` as
/// `(num, den)`, highest power first.
pub fn r_transfer_function(p: &ControllerParams) -> ([f64; 3], [f64; 3]) {
    let kk = p.k1 * p.k2;
    ([p.a_i / kk, p.v_i * p.k1 / kk, 1.0], compensator_denominator(p))
}

/// `d(s) = s² + K1 C s + K1 K2 B`, highest power first.
pub fn compensator_denominator(p: &ControllerParams) -> [f64; 3] {
    [1.0, p.k1 * p.c, p.k1 * p.k2 * p.b]
}

impl IntegralCompensator {
    /// Discretise at `p.ts`. `p` must satisfy [`ControllerParams::validate`].
    pub fn new(p: &ControllerParams) -> Self {
        let (k1, k2, c, b, ts) = (p.k1, p.k2, p.c, p.b, p.ts);
        let h = ts / 2.0;
        // Continuous system, input a_ref: K1·R_s = a_ref/K2.
        let a = [[-k1 * c, -k1 * b], [k2, 0.0]];
        let bc = [1.0 / k2, 0.0];
        let kk = k1 * k2;
        let cc = [[-c, -b], [1.0, 0.0], [0.0, 1.0], [p.v_i - p.a_i * c, 1.0 - p.a_i * b]];
        let dc = [1.0 / kk, 0.0, 0.0, p.a_i / kk];

        // M = (I − hA)⁻¹, written out for 2×2.
        let i_ha = [[1.0 - h * a[0][0], -h * a[0][1]], [-h * a[1][0], 1.0 - h * a[1][1]]];
        let det = i_ha[0][0] * i_ha[1][1] - i_ha[0][1] * i_ha[1][0];
        let m = [[i_ha[1][1] / det, -i_ha[0][1] / det], [-i_ha[1][0] / det, i_ha[0][0] / det]];
        let mul = |x: [[f64; 2]; 2], y: [[f64; 2]; 2]| {
            let mut r = [[0.0; 2]; 2];
            for i in 0..2 {
                for j in 0..2 {
                    r[i][j] = x[i][0] * y[0][j] + x[i][1] * y[1][j];
                }
            }
            r
        };
        let ma = mul(m, a);
        let a_delta = [[ts * ma[0][0], ts * ma[0][1]], [ts * ma[1][0], ts * ma[1][1]]];
        let mb = [m[0][0] * bc[0] + m[0][1] * bc[1], m[1][0] * bc[0] + m[1][1] * bc[1]];
        let b_d = [ts * mb[0], ts * mb[1]];
        let mut c_d = [[0.0; 2]; 4];
        let mut d_d = [0.0; 4];
        for k in 0..4 {
            c_d[k] = [cc[k][0] * m[0][0] + cc[k][1] * m[1][0], cc[k][0] * m[0][1] + cc[k][1] * m[1][1]];
            d_d[k] = dc[k] + h * (cc[k][0] * mb[0] + cc[k][1] * mb[1]);
        }
        IntegralCompensator { a_delta, b_d, c_d, d_d, x: [0.0; 2], ts }
    }

    /// Displacement reference R(k) \[m\] for `a_ref`(k) \[m/s²\]; no mutation.
    #[inline(always)]
    pub fn output(&self, a_ref: f64) -> f64 {
        self.c_d[3][0] * self.x[0] + self.c_d[3][1] * self.x[1] + self.d_d[3] * a_ref
    }

    /// All internal signals R_a, R_v, R_d and R at the current sample; no mutation.
    pub fn signals(&self, a_ref: f64) -> CompensatorSignals {
        let y = |k: usize| self.c_d[k][0] * self.x[0] + self.c_d[k][1] * self.x[1] + self.d_d[k] * a_ref;
        CompensatorSignals { r_a: y(0), r_v: y(1), r_d: y(2), r: self.output(a_ref) }
    }

    /// Commit the sample with input `a_ref`.
    #[inline(always)]
    pub fn advance(&mut self, a_ref: f64) {
        let [x0, x1] = self.x;
        let ad = &self.a_delta;
        self.x[0] = x0 + (ad[0][0] * x0 + ad[0][1] * x1 + self.b_d[0] * a_ref);
        self.x[1] = x1 + (ad[1][0] * x0 + ad[1][1] * x1 + self.b_d[1] * a_ref);
    }

    /// State vector (a linear transform of [R_v, R_d]).
    pub fn state(&self) -> [f64; 2] {
        self.x
    }

    /// Zero the state.
    pub fn reset(&mut self) {
        self.x = [0.0; 2];
    }

    /// Discrete response `R/a_ref` at `z = e^{jωTs}`.
    pub fn response(&self, omega: f64) -> Complex {
        self.response_row(3, omega)
    }

    /// Discrete responses `(R_a, R_v, R_d)/a_ref` at `z = e^{jωTs}`.
    pub fn response_signals(&self, omega: f64) -> [Complex; 3] {
        [self.response_row(0, omega), self.response_row(1, omega), self.response_row(2, omega)]
    }

    /// `C_k ((z−1)I − A_δ)⁻¹ B_d + D_k`.
    fn response_row(&self, k: usize, omega: f64) -> Complex {
        let zm1 = Complex::cis(omega * self.ts) - Complex::ONE;
        let ad = &self.a_delta;
        let m00 = zm1 - Complex::new(ad[0][0], 0.0);
        let m01 = Complex::new(-ad[0][1], 0.0);
        let m10 = Complex::new(-ad[1][0], 0.0);
        let m11 = zm1 - Complex::new(ad[1][1], 0.0);
        let det = m00 * m11 - m01 * m10;
        let (b0, b1) = (Complex::new(self.b_d[0], 0.0), Complex::new(self.b_d[1], 0.0));
        let x0 = (m11 * b0 - m01 * b1) / det;
        let x1 = (m00 * b1 - m10 * b0) / det;
        x0 * self.c_d[k][0] + x1 * self.c_d[k][1] + Complex::new(self.d_d[k], 0.0)
    }
}
