//! The Bouc–Wen hysteretic spring, in its standard normalised form.
//!
//! # Model
//!
//! With the deformation δ (for the specimen on the table δ = Y_t − Y_z, for a
//! storey its drift), the restoring force is
//!
//! ```text
//! D = α K δ + (1 − α) K u_y z + C δ̇
//! u_y ż = δ̇ − β |δ̇| |z|^(n−1) z − γ δ̇ |z|^n            (A = 1)
//! ```
//!
//! Y.-K. Wen, "Method for random vibration of hysteretic systems", J. Eng.
//! Mech. Div. ASCE 102 (1976) 249–263; the normalised form (dimensionless z,
//! yield displacement u_y, A = 1) is the one of M. Ismail, F. Ikhouane and
//! J. Rodellar, "The hysteresis Bouc–Wen model, a survey", Arch. Comput.
//! Methods Eng. 16 (2009) 161–188, §2–3, who show that A is redundant with
//! u_y and (β, γ) and may be fixed to 1.
//!
//! - K \[N/m\]: initial (elastic) stiffness: dD/dδ = K at z = 0, so small
//!   motions see the linear specimen (K, C).
//! - α \[-\]: post-yield stiffness ratio, 0 ≤ α ≤ 1 (α = 1 is linear).
//! - u_y \[m\]: yield displacement. |z| stays below z_max = (β + γ)^(−1/n),
//!   so the hysteretic force saturates at (1 − α) K u_y z_max (= the yield
//!   force F_y = (1 − α) K u_y for β + γ = 1).
//! - β, γ \[-\]: loop shape, with β + γ > 0 and β − γ ≥ 0 (bounded, passive
//!   loops: Ismail et al. §4). β = γ = 0.5 unloads along the elastic slope.
//! - n \[-\] ≥ 1: sharpness of the transition to yield (n → ∞ is bilinear).
//!
//! # The state integrated
//!
//! The integrators carry w = u_y z − δ \[m\], not z: then
//! D = K δ + C δ̇ + (1 − α) K w is the linear specimen plus the extra force
//! (1 − α) K w, and ẇ = −δ̇ (β sgn(δ̇ z) + γ) |z|^n is O(|z|^n) for small
//! motions, so the departure from the linear specimen is computed without
//! cancellation. ẇ has kinks where δ̇ or z changes sign; the integrators stop
//! there (see [`crate::element`]) and use, in between, the smooth branch
//! with the signs of δ̇ and z frozen.

use crate::param_error::{check, ParamError, Requirement};
use crate::params::{finite, positive};
use serde::{Deserialize, Serialize};

/// Parameters of a Bouc–Wen spring in the normalised form (Wen 1976;
/// Ismail, Ikhouane & Rodellar 2009, A = 1):
///
/// ```text
/// D = α K δ + (1 − α) K u_y z + C δ̇
/// u_y ż = δ̇ − β |δ̇| |z|^(n−1) z − γ δ̇ |z|^n
/// ```
///
/// K is the initial stiffness (dD/dδ = K at z = 0); |z| ≤ (β + γ)^(−1/n).
/// The integrators carry w = u_y z − δ, so that D = K δ + C δ̇ + (1 − α) K w
/// is the linear spring plus an extra force that vanishes for small motions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoucWen {
    /// α \[-\]: post-yield to elastic stiffness ratio, in \[0, 1\].
    pub alpha: f64,
    /// u_y \[m\]: yield displacement, > 0.
    pub yield_displacement: f64,
    /// β \[-\]: loop-shape parameter (β + γ > 0, β ≥ γ).
    pub beta: f64,
    /// γ \[-\]: loop-shape parameter.
    pub gamma: f64,
    /// n \[-\] ≥ 1: smoothness of the elastic-plastic transition.
    pub n: f64,
}

/// Defaults for the paper's 6.6 Hz specimen (M_b = 590 kg, K_b = 1e6 N/m).
///
/// Under the docs/test-signal.md test signal the *linear* specimen deflects 3.3 mm RMS
/// and 10.3 mm peak without the DOB, 5.4 mm RMS and 15.0 mm peak with it
/// (closed loop, tuned preset, 40 s). u_y = 2 mm therefore yields it in
/// every run (peak ductility about 5 in the linear estimate), with a yield
/// force (1 − α) K u_y = 1.8 kN against the linear 3.3 kN RMS reaction.
/// α = 0.1, β = γ = 0.5, n = 1 are the usual textbook values (Wen 1976;
/// Ismail et al. 2009 §6): elastic unloading, smooth yield.
pub const BOUC_WEN_DEFAULT: BoucWen = BoucWen { alpha: 0.1, yield_displacement: 2e-3, beta: 0.5, gamma: 0.5, n: 1.0 };

impl Default for BoucWen {
    /// [`BOUC_WEN_DEFAULT`].
    fn default() -> Self {
        BOUC_WEN_DEFAULT
    }
}

impl BoucWen {
    /// Checks the parameters; the error names the FMU variable (`bouc_wen_*`).
    pub fn validate(&self) -> Result<(), ParamError> {
        check("bouc_wen_alpha", self.alpha, "", Requirement::Closed(0.0, 1.0))?;
        positive("bouc_wen_yield_displacement", self.yield_displacement, "m")?;
        finite("bouc_wen_beta", self.beta, "")?;
        finite("bouc_wen_gamma", self.gamma, "")?;
        if !(self.beta + self.gamma > 0.0 && self.beta >= self.gamma) {
            let rule = "beta + gamma > 0 and beta >= gamma (bounded, passive loops)";
            let req = Requirement::Together { other: "bouc_wen_gamma", value: self.gamma, rule };
            return Err(ParamError::new("bouc_wen_beta", self.beta, "", req));
        }
        check("bouc_wen_n", self.n, "", Requirement::Closed(1.0, 100.0))
    }

    /// The message for an iteration that failed at time `t` on pieces of
    /// `piece` seconds: the law and its parameters, named as the FMU variables.
    pub(crate) fn divergence(&self, t: f64, piece: f64, what: &str) -> String {
        format!(
            "the Bouc-Wen law of {what} (alpha = {}, yield displacement = {} m, beta = {}, gamma = {}, n = {}) \
             did not converge at t = {t} s within the work allowed for one step (last piece tried {piece:e} s): its \
             hysteretic state z changes too fast for the step (rate about |du/dt|/u_y); use a larger yield \
             displacement, smaller beta and gamma, or a smaller communication step",
            self.alpha, self.yield_displacement, self.beta, self.gamma, self.n
        )
    }

    /// Largest |z| a loop can reach: (β + γ)^(−1/n).
    pub fn z_max(&self) -> f64 {
        (self.beta + self.gamma).powf(-1.0 / self.n)
    }

    /// z = (δ + w)/u_y for deformation `d` and integrated state `w`.
    pub fn z(&self, d: f64, w: f64) -> f64 {
        (d + w) / self.yield_displacement
    }

    /// Tangent stiffness dD/dδ \[N/m\] of a spring of initial stiffness `k`
    /// at deformation rate `v` and state `w`:
    /// K (α + (1 − α)(1 − (β sgn(δ̇ z) + γ)|z|^n)).
    pub fn tangent_stiffness(&self, k: f64, d: f64, v: f64, w: f64) -> f64 {
        let z = self.z(d, w);
        let sign = if v * z >= 0.0 { 1.0 } else { -1.0 };
        let zn = self.power(z.abs()).0;
        k * (self.alpha + (1.0 - self.alpha) * (1.0 - (self.beta * sign + self.gamma) * zn))
    }

    /// s^n on the branch s = sgn·z ≥ 0, continued smoothly to s < 0 (only
    /// an integrator's trial step past a sign change looks there): the
    /// polynomial for integer n, the odd extension otherwise. Returns
    /// (s^n, d(s^n)/ds).
    fn power(&self, s: f64) -> (f64, f64) {
        let n = self.n;
        if n == 1.0 {
            (s, 1.0)
        } else if n == 2.0 {
            (s * s, 2.0 * s)
        } else if n <= 64.0 && n == f64::from(n as i32) {
            // Integer n, found by a conversion (one instruction). n.round()
            // is a library call on baseline x86-64, and the compiler hoisted
            // it above the n = 1 test: every evaluation paid the call and the
            // spilling of the iteration's registers around it.
            let k = n as i32;
            (s.powi(k), n * s.powi(k - 1))
        } else {
            let a = s.abs();
            (s.signum() * a.powf(n), n * a.powf(n - 1.0))
        }
    }

    /// On the branch where sgn(δ̇) = `sv` and sgn(z) = `sz` (±1): (ẇ, ẅ, z, ż)
    /// for the deformation \[δ, δ̇, δ̈\] = `[d, v, a]` and state `w`.
    pub(crate) fn rates(&self, [d, v, a]: [f64; 3], w: f64, sv: f64, sz: f64) -> (f64, f64, f64, f64) {
        // The reciprocal does not depend on the state, so it is off the
        // critical path of the integrators' iterations; the divisions were on it.
        let inv_uy = 1.0 / self.yield_displacement;
        let z = (d + w) * inv_uy;
        let c = self.beta * sv * sz + self.gamma;
        let (p, dp) = self.power(sz * z);
        let wd = -c * v * p;
        let zd = (v + wd) * inv_uy;
        let wdd = -c * (a * p + v * dp * sz * zd);
        (wd, wdd, z, zd)
    }
}
