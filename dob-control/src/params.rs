//! Controller parameters (paper Table 2, DOB section 3), presets and validation.
//!
//! Readings of the OCR'd paper follow docs/paper-reading.md#k_ad: K_ad = 160 V/m (printed
//! 1.60e-2), one filter denominator `d(s) = s² + K1 C s + K1 K2 B`, `A_I` and
//! `V_I` applied once each, `R_s = a_ref/(K1 K2)`, and `g_pm = M_a s² + C_af s`.
//! The two presets of docs/presets.md differ only in `A_I`, `V_I` and `B`.
//!
//! Validation messages name each parameter by its FMU variable name
//! (`K_ad`, …, `Ts`, `omega_l`, …, `dob_A_a`, …) and quote its value, e.g.
//! `"Ts = 0 s must be > 0"`.

use crate::compensator::{CompensatorParams, COMPENSATOR_DEFAULT};
use crate::param_error::{ParamError, Rule};
use core::f64::consts::PI;
use serde::{Deserialize, Serialize};

/// The two feedforward-gain presets of docs/presets.md.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Table 2 as published: A_I = 0.008, V_I = 0.12, B = 0.25.
    Paper,
    /// The default: A_I = 0.0369, V_I = 0.177, B = 0.025, which reproduces
    /// the 0.5–20 Hz spectrum of the bare table (the published gains leave it
    /// about −5 dB at 20 Hz and distort below 2 Hz).
    #[default]
    Tuned,
}

impl Preset {
    /// Every preset, in declaration order.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Tuned];

    /// `(A_I, V_I, B)` of this preset.
    pub const fn feedforward_gains(self) -> (f64, f64, f64) {
        match self {
            Preset::Paper => (0.008, 0.12, 0.25),
            Preset::Tuned => (0.0369, 0.177, 0.025),
        }
    }

    /// The preset's name as used by the FMU and the runner: `"paper"`, `"tuned"`.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Tuned => "tuned",
        }
    }

    /// Parse `"paper"` or `"tuned"`.
    pub fn from_name(s: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == s)
    }
}

/// Nominal plant model and filters of the disturbance observer (section 3).
///
/// The nominal parameters are the DOB's own copy of Table 1, so a mismatch
/// with the simulated plant can be studied. Defaults are Table 1 and the
/// paper's filter corners.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DobParams {
    /// `ω_l` of `G_L = (ω_l/(s+ω_l))³` \[rad/s\] (paper: 2π·250). FMU: `omega_l`.
    pub omega_l: f64,
    /// Lower corner `ω_a` of `G_B` \[rad/s\] (paper: 2π·0.5). FMU: `omega_a`.
    pub omega_a: f64,
    /// Upper corner `ω_b` of `G_B` \[rad/s\] (paper: 2π·500). FMU: `omega_b`.
    pub omega_b: f64,
    /// Piston area `A_a` \[m²\]. FMU: `dob_A_a`.
    pub a_a: f64,
    /// Effective piston mass `M_a` \[kg\]. FMU: `dob_M_a`.
    pub m_a: f64,
    /// Table mass `M_t` \[kg\]. FMU: `dob_M_t`.
    pub m_t: f64,
    /// Piston viscosity `C_af` \[N·s/m\]. FMU: `dob_C_af`.
    pub c_af: f64,
    /// Servo-valve gain `K_sv` \[m³/(s·V)\]. FMU: `dob_K_sv`.
    pub k_sv: f64,
    /// Servo-valve natural frequency `ω_sv` \[rad/s\]. FMU: `dob_omega_sv`.
    pub omega_sv: f64,
    /// Servo-valve damping ratio `ζ_sv` \[-\]. FMU: `dob_zeta_sv`.
    pub zeta_sv: f64,
    /// Oil compressibility `K_a` \[m³/Pa\]. FMU: `dob_K_a`.
    pub k_a: f64,
    /// Leakage coefficient `C_al` \[m³/(s·Pa)\]. FMU: `dob_C_al`.
    pub c_al: f64,
}

/// Table 1 and the paper's filter corners: the DOB's defaults.
pub const DOB_DEFAULT: DobParams = DobParams {
    omega_l: 2.0 * PI * 250.0,
    omega_a: 2.0 * PI * 0.5,
    omega_b: 2.0 * PI * 500.0,
    a_a: 6.18e-3,
    m_a: 190.0,
    m_t: 2700.0,
    c_af: 3.91e3,
    k_sv: 4.01e-4,
    omega_sv: 343.0,
    zeta_sv: 1.42,
    k_a: 1.42e-13,
    c_al: 9.37e-12,
};

impl Default for DobParams {
    /// [`DOB_DEFAULT`].
    fn default() -> Self {
        DOB_DEFAULT
    }
}

/// All controller parameters: Table 2 (read as docs/paper-reading.md says) and the DOB.
///
/// `Default` is the `tuned` preset; [`ControllerParams::from_preset`] gives either.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerParams {
    /// Displacement voltage gain `K_ad` \[V/m\] (read as 160, docs/paper-reading.md#k_ad). FMU: `K_ad`.
    pub k_ad: f64,
    /// Acceleration voltage gain `K_ta` \[V·s²/m\]. FMU: `K_ta`.
    pub k_ta: f64,
    /// Pressure voltage gain `K_pr` \[V/Pa\]. FMU: `K_pr`.
    pub k_pr: f64,
    /// Proportional gain `F_p` \[-\], eq. (10). FMU: `F_p`.
    pub f_p: f64,
    /// Table-velocity feedback gain `F_tv` \[-\] (negative as printed), eq. (10). FMU: `F_tv`.
    pub f_tv: f64,
    /// Table-acceleration feedback gain `F_ta` \[-\], eq. (10). FMU: `F_ta`.
    pub f_ta: f64,
    /// Pressure feedback gain `F_pr` \[-\], eq. (9). FMU: `F_pr`.
    pub f_pr: f64,
    /// Time constant `τ_int` of the pseudo-integrator `1/(1+τ_int s)` \[s\]. FMU: `tau_int`.
    pub tau_int: f64,
    /// Integral-compensator coefficient `K1` \[1/s\] (Fig. 3). FMU: `K1`.
    pub k1: f64,
    /// Integral-compensator coefficient `K2` \[1/s\] (Fig. 3). FMU: `K2`.
    pub k2: f64,
    /// Damping coefficient `C` of the compensator filter \[-\]. FMU: `C`.
    pub c: f64,
    /// Stiffness coefficient `B` of the compensator filter \[-\]. FMU: `B`.
    pub b: f64,
    /// Acceleration gain `A_I` of eq. (8) \[-\]. FMU: `A_I`.
    pub a_i: f64,
    /// Velocity gain `V_I` of eq. (8) \[-\]. FMU: `V_I`.
    pub v_i: f64,
    /// Sampling period `T_s` \[s\]. FMU: `Ts`.
    pub ts: f64,
    /// Disturbance-observer parameters.
    pub dob: DobParams,
    /// Which compensator is added to V_e, and the force compensators' parameters.
    pub compensator: CompensatorParams,
}

impl ControllerParams {
    /// Table 2 with the given preset's `A_I`, `V_I`, `B`, and default DOB.
    pub const fn from_preset(preset: Preset) -> Self {
        let (a_i, v_i, b) = preset.feedforward_gains();
        ControllerParams {
            k_ad: 160.0,
            k_ta: 0.816,
            k_pr: 4.08e-7,
            f_p: 4.0,
            f_tv: -0.1,
            f_ta: 0.035,
            f_pr: 0.09,
            tau_int: 3.18e-2,
            k1: 20.0,
            k2: 10.0,
            c: 0.12,
            b,
            a_i,
            v_i,
            ts: 2e-4,
            dob: DOB_DEFAULT,
            compensator: COMPENSATOR_DEFAULT,
        }
    }

    /// Check every parameter; `Err` names the first offending one by its FMU
    /// variable name and quotes its value and the requirement.
    pub fn validate(&self) -> Result<(), ParamError> {
        let p = self;
        let d = &p.dob;
        // Finite everywhere first, so the comparisons below are meaningful.
        let all: [(&'static str, f64, &'static str); 27] = [
            ("K_ad", p.k_ad, "V/m"),
            ("K_ta", p.k_ta, "V·s²/m"),
            ("K_pr", p.k_pr, "V/Pa"),
            ("F_p", p.f_p, ""),
            ("F_tv", p.f_tv, ""),
            ("F_ta", p.f_ta, ""),
            ("F_pr", p.f_pr, ""),
            ("tau_int", p.tau_int, "s"),
            ("K1", p.k1, "1/s"),
            ("K2", p.k2, "1/s"),
            ("C", p.c, ""),
            ("B", p.b, ""),
            ("A_I", p.a_i, ""),
            ("V_I", p.v_i, ""),
            ("Ts", p.ts, "s"),
            ("omega_l", d.omega_l, "rad/s"),
            ("omega_a", d.omega_a, "rad/s"),
            ("omega_b", d.omega_b, "rad/s"),
            ("dob_A_a", d.a_a, "m²"),
            ("dob_M_a", d.m_a, "kg"),
            ("dob_M_t", d.m_t, "kg"),
            ("dob_C_af", d.c_af, "N·s/m"),
            ("dob_K_sv", d.k_sv, "m³/(s·V)"),
            ("dob_omega_sv", d.omega_sv, "rad/s"),
            ("dob_zeta_sv", d.zeta_sv, ""),
            ("dob_K_a", d.k_a, "m³/Pa"),
            ("dob_C_al", d.c_al, "m³/(s·Pa)"),
        ];
        for (name, v, unit) in all {
            if !v.is_finite() {
                return Err(ParamError::new(name, v, unit, Rule::Finite));
            }
            // Beyond these, products of parameters overflow or underflow and the
            // Tustin coefficients are meaningless; no real controller is near them.
            if v != 0.0 && !(MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&v.abs()) {
                return Err(ParamError::new(name, v, unit, Rule::Magnitude));
            }
        }
        positive("Ts", p.ts, "s")?;
        if p.ts < MIN_TS {
            return Err(ParamError::new("Ts", p.ts, "s", Rule::AtLeast(MIN_TS)));
        }
        let nyquist = PI / p.ts;
        // A corner this far below the sampling rate rounds away in the Tustin
        // coefficients (1 − ω·Ts/2 == 1).
        for (name, rate, unit) in [
            ("tau_int", 1.0 / p.tau_int, "s"),
            ("omega_l", d.omega_l, "rad/s"),
            ("omega_a", d.omega_a, "rad/s"),
            ("omega_b", d.omega_b, "rad/s"),
            ("dob_omega_sv", d.omega_sv, "rad/s"),
            ("B", (p.k1 * p.k2 * p.b).abs().sqrt(), ""),
        ] {
            if rate > 0.0 && rate * p.ts < MIN_RATE_TIMES_TS {
                let value = if name == "tau_int" {
                    p.tau_int
                } else if name == "B" {
                    p.b
                } else {
                    rate
                };
                let rule = Rule::TooSlow { ts: p.ts, rate_times_ts: rate * p.ts };
                return Err(ParamError::new(name, value, unit, rule));
            }
        }
        positive("tau_int", p.tau_int, "s")?;
        positive("K1", p.k1, "1/s")?;
        positive("K2", p.k2, "1/s")?;
        // d(s) = s² + K1 C s + K1 K2 B is Hurwitz iff C > 0 and B > 0 (K1, K2 > 0).
        positive("C", p.c, "")?;
        positive("B", p.b, "")?;
        positive("omega_l", d.omega_l, "rad/s")?;
        below("omega_l", d.omega_l, nyquist)?;
        positive("omega_a", d.omega_a, "rad/s")?;
        if d.omega_a >= d.omega_b {
            let rule = Rule::Below { other: "omega_b", value: d.omega_b, unit: "rad/s" };
            return Err(ParamError::new("omega_a", d.omega_a, "rad/s", rule));
        }
        below("omega_b", d.omega_b, nyquist)?;
        positive("dob_A_a", d.a_a, "m²")?;
        non_negative("dob_M_a", d.m_a, "kg")?;
        positive("dob_M_t", d.m_t, "kg")?;
        non_negative("dob_C_af", d.c_af, "N·s/m")?;
        positive("dob_K_sv", d.k_sv, "m³/(s·V)")?;
        positive("dob_omega_sv", d.omega_sv, "rad/s")?;
        non_negative("dob_zeta_sv", d.zeta_sv, "")?;
        non_negative("dob_K_a", d.k_a, "m³/Pa")?;
        non_negative("dob_C_al", d.c_al, "m³/(s·Pa)")?;
        p.compensator.validate(p.ts)
    }
}

/// Smallest and largest magnitude of a non-zero parameter.
pub const MIN_MAGNITUDE: f64 = 1e-30;
/// See [`MIN_MAGNITUDE`].
pub const MAX_MAGNITUDE: f64 = 1e30;
/// Shortest sample period accepted [s] (1 GHz sampling).
pub const MIN_TS: f64 = 1e-9;
/// Smallest (corner frequency × Ts) whose Tustin section keeps its precision.
pub const MIN_RATE_TIMES_TS: f64 = 1e-12;

impl Default for ControllerParams {
    /// The `tuned` preset.
    fn default() -> Self {
        ControllerParams::from_preset(Preset::Tuned)
    }
}

/// `"name = value unit"`.
pub(crate) fn show(name: &str, v: f64, unit: &str) -> String {
    let v = num(v);
    if unit.is_empty() {
        format!("{name} = {v}")
    } else {
        format!("{name} = {v} {unit}")
    }
}

/// A number for a message: plain decimals in [1e-4, 1e15), else scientific
/// (Rust's `Display` would print 1e-13 with twelve zeros). Both forms are
/// the shortest that round-trip.
pub(crate) fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

pub(crate) fn positive(name: &'static str, v: f64, unit: &'static str) -> Result<(), ParamError> {
    if v > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(name, v, unit, Rule::Positive))
    }
}

pub(crate) fn non_negative(name: &'static str, v: f64, unit: &'static str) -> Result<(), ParamError> {
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(name, v, unit, Rule::NonNegative))
    }
}

fn below(name: &'static str, v: f64, nyquist: f64) -> Result<(), ParamError> {
    if v < nyquist {
        Ok(())
    } else {
        Err(ParamError::new(name, v, "rad/s", Rule::BelowNyquist { nyquist }))
    }
}
