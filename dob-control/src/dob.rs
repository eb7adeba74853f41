//! Disturbance observer (paper section 3, eqs. 17–19, read as docs/paper-reading.md says).
//!
//! ```text
//! D̂      = A_a P_m − (M_a + M_t) Y_ta − C_af ∫Y_ta                (eq. 17, g_pm = M_a s² + C_af s)
//! G_B    = (ω_b s / ((s + ω_a)(s + ω_b)))⁶                          (eq. 19, band-pass)
//! G_L    = (ω_l / (s + ω_l))³                                       (eq. 19, makes it proper)
//! N(s)   = g_sv g_k + g_pr
//!        = (s² + 2ζ_sv ω_sv s + ω_sv²)(K_a s + C_al)/(K_sv ω_sv²) + K_pr F_pr   (eq. 18)
//! disturbance_estimate = G_B · D̂                   [N]
//! dob_command          = G_L · N(s)/A_a · G_B · D̂  [V]   added to V_e (docs/paper-reading.md#dob-sign: + sign)
//! ```
//!
//! The `1/s` of the friction term is never integrated on its own (that would
//! drift with any accelerometer offset). It is folded into the first
//! band-pass section, which therefore has two inputs:
//! `A_a P_m − (M_a+M_t) Y_ta` through `ω_b s/((s+ω_a)(s+ω_b))` and
//! `−C_af Y_ta` through `ω_b/((s+ω_a)(s+ω_b))`. Sections 2–6 are the plain
//! band-pass. `G_L·N/A_a` is one proper third-order section
//! (numerator degree 3 over `(s+ω_l)³`). All sections are Tustin; a ZOH
//! discretisation of the s³-rising `G_L·N/A_a` would be >10 % wrong at 1 Hz
//! (docs/model.md#timing-and-discretisation).
//!
//! The filters always run, whether or not the DOB is switched in: the gate is
//! applied by [`crate::Controller`] to the output only, so switching never
//! makes a filter state jump.

use crate::params::{ControllerParams, DobParams};
use crate::tustin::{Biquad, DualInputBiquad, Section3};
use serde::{Deserialize, Serialize};

/// Continuous band-pass factor `ω_b s/((s+ω_a)(s+ω_b))` as `(num, den)`, highest power first.
pub fn band_pass_section(d: &DobParams) -> ([f64; 3], [f64; 3]) {
    ([0.0, d.omega_b, 0.0], band_pass_denominator(d))
}

/// Continuous band-pass factor times `1/s`: `ω_b/((s+ω_a)(s+ω_b))`, the
/// first section's path for `−C_af Y_ta`.
pub fn band_pass_integrating_section(d: &DobParams) -> ([f64; 3], [f64; 3]) {
    ([0.0, 0.0, d.omega_b], band_pass_denominator(d))
}

fn band_pass_denominator(d: &DobParams) -> [f64; 3] {
    [1.0, d.omega_a + d.omega_b, d.omega_a * d.omega_b]
}

/// `N(s) = (s² + 2ζω_sv s + ω_sv²)(K_a s + C_al)/(K_sv ω_sv²) + k_pr_f_pr`,
/// highest power first. `k_pr_f_pr` is the controller's `K_pr·F_pr` (= g_pr).
pub fn n_polynomial(d: &DobParams, k_pr_f_pr: f64) -> [f64; 4] {
    let w = d.omega_sv;
    let g = 1.0 / (d.k_sv * w * w);
    let (q1, q0) = (2.0 * d.zeta_sv * w, w * w);
    [d.k_a * g, (d.c_al + q1 * d.k_a) * g, (q1 * d.c_al + q0 * d.k_a) * g, q0 * d.c_al * g + k_pr_f_pr]
}

/// Continuous `G_L(s)·N(s)/A_a` as `(num, den)`, highest power first;
/// `den = (s + ω_l)³`.
pub fn compensator_section(d: &DobParams, k_pr_f_pr: f64) -> ([f64; 4], [f64; 4]) {
    let wl = d.omega_l;
    let gain = wl * wl * wl / d.a_a;
    let n = n_polynomial(d, k_pr_f_pr);
    ([n[0] * gain, n[1] * gain, n[2] * gain, n[3] * gain], [1.0, 3.0 * wl, 3.0 * wl * wl, wl * wl * wl])
}

/// The values inside the observer at one sample (computed by [`Dob::evaluate`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DobSignals {
    /// `A_a P_m − (M_a+M_t) Y_ta` \[N\], input of section 1.
    pub force_input: f64,
    /// `−C_af Y_ta` \[N/s\], the friction input of section 1 (its 1/s is in the filter).
    pub friction_input: f64,
    /// Outputs of the six band-pass sections; `[5]` is `G_B·D̂`.
    pub band: [f64; 6],
    /// `G_L·N/A_a·G_B·D̂` \[V\], before the on/off gate.
    pub command: f64,
}

/// Tustin-discretised disturbance observer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dob {
    a_a: f64,
    mass: f64,
    c_af: f64,
    first: DualInputBiquad,
    rest: [Biquad; 5],
    compensator: Section3,
}

impl Dob {
    /// Discretise at `p.ts`. `p` must satisfy [`ControllerParams::validate`].
    pub fn new(p: &ControllerParams) -> Self {
        let d = &p.dob;
        let (nu, den) = band_pass_section(d);
        let (nv, _) = band_pass_integrating_section(d);
        let bp = Biquad::tustin(&nu, &den, p.ts);
        let (cn, cd) = compensator_section(d, p.k_pr * p.f_pr);
        Dob {
            a_a: d.a_a,
            mass: d.m_a + d.m_t,
            c_af: d.c_af,
            first: DualInputBiquad::tustin(&nu, &nv, &den, p.ts),
            rest: [bp; 5],
            compensator: Section3::tustin(&cn, &cd, p.ts),
        }
    }

    /// All observer signals for the current sample; no mutation.
    #[inline(always)]
    pub fn evaluate(&self, cylinder_pressure: f64, table_acceleration: f64) -> DobSignals {
        let force_input = self.a_a * cylinder_pressure - self.mass * table_acceleration;
        let friction_input = -self.c_af * table_acceleration;
        let mut band = [0.0; 6];
        band[0] = self.first.output(force_input, friction_input);
        for i in 0..5 {
            band[i + 1] = self.rest[i].output(band[i]);
        }
        let command = self.compensator.output(band[5]);
        DobSignals { force_input, friction_input, band, command }
    }

    /// Commit the sample whose signals `s` were returned by [`Self::evaluate`].
    #[inline(always)]
    pub fn advance(&mut self, s: &DobSignals) {
        self.first.advance(s.force_input, s.friction_input, s.band[0]);
        for i in 0..5 {
            self.rest[i].advance(s.band[i], s.band[i + 1]);
        }
        self.compensator.advance(s.band[5], s.command);
    }

    /// The first band-pass section (two inputs).
    pub fn first_section(&self) -> &DualInputBiquad {
        &self.first
    }

    /// Band-pass sections 2–6.
    pub fn band_sections(&self) -> &[Biquad; 5] {
        &self.rest
    }

    /// The `G_L·N/A_a` section.
    pub fn compensator(&self) -> &Section3 {
        &self.compensator
    }

    /// Whether every entry of [`Self::states`] is finite, read in place:
    /// building the flattened copy first stalls on its partial stores.
    #[inline]
    pub fn states_finite(&self) -> bool {
        let finite = |s: &[f64]| s.iter().fold(true, |all, x| all & x.is_finite());
        self.rest
            .iter()
            .fold(finite(&self.first.state()) & finite(&self.compensator.state()), |all, b| all & finite(&b.state()))
    }

    /// All filter states, flattened (2 + 5·2 + 3 values), for comparisons.
    #[inline]
    pub fn states(&self) -> [f64; 15] {
        let mut out = [0.0; 15];
        out[..2].copy_from_slice(&self.first.state());
        for (i, s) in self.rest.iter().enumerate() {
            out[2 + 2 * i..4 + 2 * i].copy_from_slice(&s.state());
        }
        out[12..].copy_from_slice(&self.compensator.state());
        out
    }

    /// Zero all states.
    pub fn reset(&mut self) {
        self.first.reset();
        for s in &mut self.rest {
            s.reset();
        }
        self.compensator.reset();
    }
}
