//! Force compensators beyond the paper's DOB: the load-cell feedforward and
//! the corrected disturbance observer. Both add `V_c = Q(s) F(s) D` to the
//! valve command, where D is the specimen's base force and F (see [`design`])
//! the command that keeps the table's motion unchanged under it.
//!
//! ```text
//! load_cell:      D = D_lc (measured),                                 Q = B(450 Hz; 7, 2)·B(700 Hz; 3, 1)
//! dob_corrected:  D̂ = A_a P_m − g_pm (ω_e/(s+ω_e))² Y_p − M_t Y_ta,  Q = B(120 Hz; 9, 4),  ω_e = 2π·1500
//! ```
//!
//! D̂ is exact for the plant's equations (A_a P_m = g_pm Y_p + N_t and
//! N_t = M_t Ÿ_t + D), unlike the paper's eq. (17), which replaces the piston
//! by the table. The two poles at ω_e make the s² of g_pm proper.
//!
//! Q·F and the Y_p channel are discretised by Tustin (prewarped at
//! [`PREWARP_OMEGA`]), factor by factor, in second-order sections (a zero-order-hold image of the s⁵-rising F would be
//! wrong in band). The filters run whether or not the compensator is switched
//! in, so switching makes no state jump.

pub mod design;
pub mod poly;

use crate::param_error::{ParamError, Rule};
use crate::params::{non_negative, positive, ControllerParams};
use crate::tustin::{bilinear, Biquad};
use crate::Complex;
use core::f64::consts::PI;
use serde::{Deserialize, Serialize};

/// Which compensation the controller adds to V_e.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompensatorKind {
    /// The paper's disturbance observer, eqs. (17)–(19) (FMU value 1).
    #[default]
    Dob,
    /// The corrected observer D̂ with Q·F (FMU value 2).
    DobCorrected,
    /// Feedforward of the measured base force through Q·F (FMU value 3).
    LoadCell,
}

impl CompensatorKind {
    /// Every kind, in the order of their FMU values 1, 2, 3.
    pub const ALL: [CompensatorKind; 3] =
        [CompensatorKind::Dob, CompensatorKind::DobCorrected, CompensatorKind::LoadCell];

    /// `"dob"`, `"dob_corrected"`, `"load_cell"`.
    pub fn name(self) -> &'static str {
        match self {
            CompensatorKind::Dob => "dob",
            CompensatorKind::DobCorrected => "dob_corrected",
            CompensatorKind::LoadCell => "load_cell",
        }
    }

    /// Parse a name of [`Self::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }

    /// The FMU enumeration value (1, 2, 3).
    pub fn value(self) -> i32 {
        match self {
            CompensatorKind::Dob => 1,
            CompensatorKind::DobCorrected => 2,
            CompensatorKind::LoadCell => 3,
        }
    }

    /// From an FMU enumeration value.
    pub fn from_value(v: i32) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.value() == v)
            .ok_or_else(|| format!("compensator = {v} is not one of 1 (dob), 2 (dob_corrected), 3 (load_cell)"))
    }
}

/// Parameters of the force compensators (used by `dob_corrected` and `load_cell`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompensatorParams {
    /// The compensator. FMU: `compensator`.
    pub kind: CompensatorKind,
    /// Nominal coupling damping `C_j` of g_c \[N·s/m\]. FMU: `dob_C_j`.
    pub c_j: f64,
    /// Nominal coupling stiffness `K_j` of g_c \[N/m\]. FMU: `dob_K_j`.
    pub k_j: f64,
    /// Samples n_d between sampling the inputs and the command acting on the
    /// plant: 0 when the master feeds the controller's output back in the same
    /// step (Gauss–Seidel), 1 for a clean one-sample computation delay.
    /// FMU: `compensator_delay_samples`.
    pub delay_samples: u32,
    /// First corner of the load-cell Q, B(f; 7, 2) \[Hz\]. FMU: `load_cell_q_f1`.
    pub load_cell_q_f1: f64,
    /// Second corner of the load-cell Q, B(f; 3, 1) \[Hz\]. FMU: `load_cell_q_f2`.
    pub load_cell_q_f2: f64,
    /// Corner of the corrected observer's Q, B(f; 9, 4) \[Hz\]. FMU: `dob_corrected_q_f`.
    /// Default 120 Hz: the in-band error of Q at 20 Hz is then −1.4 % in gain
    /// and −0.16° in phase, and the observer loop has a gain margin of 8 dB on
    /// the bare table (the design study's B(150 Hz; 8, 3) had a +0.97° lead at
    /// 20 Hz, worth about −1.5 dB per degree there; see docs/compensators.md).
    pub corrected_q_f: f64,
    /// Double pole on the corrected observer's Y_p channel \[Hz\]. FMU: `dob_corrected_piston_pole`.
    pub corrected_piston_pole_hz: f64,
}

/// The compensators' defaults: the paper's DOB, Table 1's coupling, and the
/// Q corners of docs/compensators.md.
pub const COMPENSATOR_DEFAULT: CompensatorParams = CompensatorParams {
    kind: CompensatorKind::Dob,
    c_j: 5.83e4,
    k_j: 4.13e8,
    delay_samples: 0,
    load_cell_q_f1: 450.0,
    load_cell_q_f2: 700.0,
    corrected_q_f: 120.0,
    corrected_piston_pole_hz: 1500.0,
};

impl Default for CompensatorParams {
    /// [`COMPENSATOR_DEFAULT`].
    fn default() -> Self {
        COMPENSATOR_DEFAULT
    }
}

/// Largest accepted `compensator_delay_samples`: the lead 1 + τ_d s is a
/// first-order stand-in for e^{τ_d s}, good only for delays far below the
/// 20 Hz band's period.
pub const MAX_DELAY_SAMPLES: u32 = 10;

impl CompensatorParams {
    /// Check the parameters for sampling period `ts`; `Err` names the FMU variable and value.
    pub fn validate(&self, ts: f64) -> Result<(), ParamError> {
        let nyquist = 0.5 / ts;
        for (name, v, unit) in [("dob_C_j", self.c_j, "N·s/m"), ("dob_K_j", self.k_j, "N/m")] {
            if !v.is_finite() {
                return Err(ParamError::new(name, v, unit, Rule::Finite));
            }
        }
        non_negative("dob_C_j", self.c_j, "N·s/m")?;
        positive("dob_K_j", self.k_j, "N/m")?;
        if self.delay_samples > MAX_DELAY_SAMPLES {
            let rule = Rule::AtMost(MAX_DELAY_SAMPLES as f64);
            return Err(ParamError::new("compensator_delay_samples", self.delay_samples as f64, "", rule));
        }
        for (name, f) in [
            ("load_cell_q_f1", self.load_cell_q_f1),
            ("load_cell_q_f2", self.load_cell_q_f2),
            ("dob_corrected_q_f", self.corrected_q_f),
            ("dob_corrected_piston_pole", self.corrected_piston_pole_hz),
        ] {
            if !(f.is_finite() && f > 0.0 && f < nyquist) {
                return Err(ParamError::new(name, f, "Hz", Rule::InBand { nyquist }));
            }
        }
        // The coupling pole −K_j/C_j maps to z = ∞ at s = −2/Ts.
        if self.c_j > 0.0 && (self.k_j / self.c_j - 2.0 / ts).abs() < 1e-9 * self.k_j / self.c_j {
            return Err(ParamError::new("dob_C_j", self.c_j, "N·s/m", Rule::PoleAtInfinity));
        }
        Ok(())
    }
}

/// (k, m) of the corrected observer's Q = B(f; k, m). k − m = 5 is the least
/// roll-off that keeps Q·F proper (F rises as s⁵); m = 4 makes 1 − Q of order
/// s⁵, whose leading term is a phase error that the 20 Hz specimen tolerates,
/// where m = 3 leaves an s⁴ term of 2 % at 20 Hz with a 150 Hz corner.
pub const CORRECTED_Q_ORDER: (usize, usize) = (9, 4);

/// The low-pass of each design as (corner Hz, k, m) binomial factors.
pub fn q_factors(c: &CompensatorParams) -> Vec<(f64, usize, usize)> {
    match c.kind {
        CompensatorKind::LoadCell => vec![(c.load_cell_q_f1, 7, 2), (c.load_cell_q_f2, 3, 1)],
        _ => vec![(c.corrected_q_f, CORRECTED_Q_ORDER.0, CORRECTED_Q_ORDER.1)],
    }
}

/// Most sections a Q·F cascade has (load cell: 6; corrected DOB: 5).
pub const MAX_SECTIONS: usize = 8;

/// The values inside a force compensator at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceSignals {
    /// The force D entering Q·F \[N\]: D_lc, or D̂.
    pub force: f64,
    /// `g_pm (ω_e/(s+ω_e))² Y_p` \[N\] (corrected observer; 0 for the load cell).
    pub piston_force: f64,
    /// Y_p, the input of the piston channel \[m\].
    pub piston_displacement: f64,
    /// Inputs of the sections; `stage[len]` is V_c.
    pub stage: [f64; MAX_SECTIONS + 1],
    /// `V_c = Q F D` \[V\], before the on/off gate.
    pub command: f64,
}

/// A Tustin-discretised force compensator (`dob_corrected` or `load_cell`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceCompensator {
    kind: CompensatorKind,
    gain: f64,
    sections: [Biquad; MAX_SECTIONS],
    len: usize,
    piston: Biquad,
    a_a: f64,
    m_t: f64,
}

/// Frequency at which the force compensators' Tustin maps are prewarped
/// \[rad/s\]: 2π·20/√2 Hz.
///
/// With `s = K (z−1)/(z+1)` and `K = ω₀/tan(ω₀Ts/2)`, the discrete filter
/// equals the continuous one at `ω' = K tan(ωTs/2)`, whose relative error
/// `ω'/ω − 1 ≈ ((ωTs/2)² − (ω₀Ts/2)²)/3` is smallest over 0–20 Hz (±2.6e-5)
/// for ω₀ = ω_max/√2. Plain Tustin (ω₀ → 0) gives 5.3e-5 at 20 Hz, which the
/// s²-rising Y_p channel and the steep F turn into 1.04e-4 of response error.
pub const PREWARP_OMEGA: f64 = 2.0 * PI * 20.0 / core::f64::consts::SQRT_2;

/// The Tustin constant `K = ω₀/tan(ω₀Ts/2)` of [`PREWARP_OMEGA`] (→ 2/Ts for small ω₀Ts).
pub fn tustin_constant(ts: f64) -> f64 {
    PREWARP_OMEGA / libm::tan(PREWARP_OMEGA * ts / 2.0)
}

/// Continuous frequency whose response a force-compensator section gives at
/// the discrete frequency `omega`: `K tan(ωTs/2)`.
pub fn warped(omega: f64, ts: f64) -> f64 {
    tustin_constant(ts) * libm::tan(omega * ts / 2.0)
}

/// Prewarped Tustin image of a section of degree 1 or 2, as a biquad (a
/// first-order section has b2 = a2 = 0, so its second state stays 0).
fn section(num: &[f64], den: &[f64], ts: f64) -> Biquad {
    // `bilinear` maps with 2/t; t = 2/K gives the prewarped map. The section
    // keeps the true period for its response.
    let t = 2.0 / tustin_constant(ts);
    if den.len() == 3 {
        let (b, a) = bilinear::<3>(num, den, t);
        Biquad::from_coefficients(b, a, ts)
    } else {
        let (b, a) = bilinear::<2>(num, den, t);
        Biquad::from_coefficients([b[0], b[1], 0.0], [1.0, a[1], 0.0], ts)
    }
}

impl ForceCompensator {
    /// Design and discretise the compensator `p.compensator.kind` (which
    /// must not be [`CompensatorKind::Dob`]). `p` must satisfy
    /// [`ControllerParams::validate`].
    pub fn new(p: &ControllerParams) -> Result<Self, String> {
        let c = &p.compensator;
        if c.kind == CompensatorKind::Dob {
            return Err(
                "ForceCompensator::new: compensator = dob is the paper's observer, not a force compensator".into()
            );
        }
        let (gain, designs) = design::q_times_f_sections(p, &q_factors(c))?;
        if designs.len() > MAX_SECTIONS {
            return Err(format!("compensator: Q·F needs {} sections, more than {MAX_SECTIONS}", designs.len()));
        }
        let mut sections = [Biquad::from_coefficients([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], p.ts); MAX_SECTIONS];
        for (s, d) in sections.iter_mut().zip(&designs) {
            *s = section(&d.num, &d.den, p.ts);
        }
        let (pn, pd) = design::piston_channel(p);
        Ok(ForceCompensator {
            kind: c.kind,
            gain,
            sections,
            len: designs.len(),
            piston: section(&pn, &pd, p.ts),
            a_a: p.dob.a_a,
            m_t: p.dob.m_t,
        })
    }

    /// All signals for the current sample; no mutation.
    #[inline(always)]
    pub fn evaluate(&self, p_m: f64, y_p: f64, y_ta: f64, measured_force: f64) -> ForceSignals {
        let mut s = ForceSignals { piston_displacement: y_p, ..ForceSignals::default() };
        s.force = match self.kind {
            CompensatorKind::LoadCell => measured_force,
            _ => {
                s.piston_force = self.piston.output(y_p);
                self.a_a * p_m - s.piston_force - self.m_t * y_ta
            }
        };
        s.stage[0] = self.gain * s.force;
        for i in 0..self.len {
            s.stage[i + 1] = self.sections[i].output(s.stage[i]);
        }
        s.command = s.stage[self.len];
        s
    }

    /// Commit the sample whose signals `s` [`Self::evaluate`] returned.
    #[inline(always)]
    pub fn advance(&mut self, s: &ForceSignals) {
        if self.kind == CompensatorKind::DobCorrected {
            self.piston.advance(s.piston_displacement, s.piston_force);
        }
        for i in 0..self.len {
            self.sections[i].advance(s.stage[i], s.stage[i + 1]);
        }
    }

    /// Which design this is.
    pub fn kind(&self) -> CompensatorKind {
        self.kind
    }

    /// The discrete response of Q·F, D → V_c, at `omega` \[rad/s\].
    pub fn response(&self, omega: f64) -> Complex {
        self.sections[..self.len].iter().fold(Complex::new(self.gain, 0.0), |acc, s| acc * s.response(omega))
    }

    /// The discrete response of the Y_p channel `g_pm (ω_e/(s+ω_e))²` at `omega`.
    pub fn piston_response(&self, omega: f64) -> Complex {
        self.piston.response(omega)
    }

    /// Number of second-order sections of Q·F.
    pub fn section_count(&self) -> usize {
        self.len
    }

    /// The sections of Q·F.
    pub fn sections(&self) -> &[Biquad] {
        &self.sections[..self.len]
    }

    /// All states (Q·F sections, then the piston channel), for continuity checks.
    pub fn states(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.sections[..self.len].iter().flat_map(|s| s.state()).collect();
        v.extend(self.piston.state());
        v
    }

    /// Zero all states.
    pub fn reset(&mut self) {
        for s in &mut self.sections {
            s.reset();
        }
        self.piston.reset();
    }
}

/// ω = 2π f.
pub fn rad(f_hz: f64) -> f64 {
    2.0 * PI * f_hz
}
