//! The specimen on the table: paper eqs (6)-(7) and its variants.

use crate::element::bouc_wen::BoucWen;
use crate::element::damage::EnergyDamage;
use crate::element::Law;
use crate::param_error::{check, ParamError, Requirement};
use crate::params::{finite, non_negative, positive};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The specimen mounted on the table. D is the force of the specimen on the
/// table, positive opposing the table's motion (eqs 5 and 7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Specimen {
    /// Bare table: D = 0. The specimen states stay at 0.
    None,
    /// One-degree-of-freedom specimen, eqs (6)-(7):
    /// M_b Ÿ_z = D, D = C_b (Ẏ_t − Ẏ_z) + K_b (Y_t − Y_z).
    Linear {
        /// `M_b` \[kg\]: specimen mass.
        m_b: f64,
        /// `K_b` \[N/m\]: specimen stiffness.
        k_b: f64,
        /// `C_b` \[N·s/m\]: specimen damping.
        c_b: f64,
    },
    /// Linear specimen whose natural frequency f_n(t) = √(K_b/M_b)/2π drifts
    /// linearly in time from `f_start` to `f_end` between `t_start` and
    /// `t_end`, and is constant outside: K_b(t) = M_b (2π f_n(t))².
    /// This is the "damage" scenario of docs/scenarios.md#the-degrading-specimen (see [`DEGRADING_SCENARIO`]).
    Degrading {
        /// `M_b` \[kg\]: specimen mass.
        m_b: f64,
        /// `C_b` \[N·s/m\]: specimen damping (constant).
        c_b: f64,
        /// `f_start` \[Hz\]: natural frequency up to `t_start`.
        f_start: f64,
        /// `f_end` \[Hz\]: natural frequency from `t_end` on.
        f_end: f64,
        /// `t_start` \[s\]: time since the start at which the drift begins.
        t_start: f64,
        /// `t_end` \[s\]: time since the start at which the drift ends (> `t_start`).
        t_end: f64,
    },
    /// Hysteretic specimen: the mass M_b on a Bouc–Wen spring ([`BoucWen`]):
    /// M_b Ÿ_z = D, D = α K_b u + (1 − α) K_b u_y z + C_b u̇, u = Y_t − Y_z.
    /// For small motions it is the linear specimen (K_b, C_b).
    BoucWen {
        /// `M_b` \[kg\]: specimen mass.
        m_b: f64,
        /// `K_b` \[N/m\]: initial (elastic) stiffness.
        k_b: f64,
        /// `C_b` \[N·s/m\]: viscous damping.
        c_b: f64,
        /// The hysteresis (`bouc_wen_*` parameters).
        law: BoucWen,
    },
    /// Linear specimen whose stiffness falls with the energy its damper has
    /// dissipated ([`EnergyDamage`]): D = K_b (1 − d(E)) u + C_b u̇,
    /// Ė = C_b u̇². The `energy` mode of the `degrading` specimen.
    EnergyDegrading {
        /// `M_b` \[kg\]: specimen mass.
        m_b: f64,
        /// `K_b` \[N/m\]: undamaged stiffness K_b0.
        k_b: f64,
        /// `C_b` \[N·s/m\]: viscous damping (constant).
        c_b: f64,
        /// The damage law (`damage_energy_ref`, `damage_max`).
        damage: EnergyDamage,
    },
    /// The force D comes from outside (input `specimen_force_external`), held
    /// over each step. The specimen states are unused and stay at 0.
    External,
}

impl Default for Specimen {
    /// [`Specimen::None`], the bare table.
    fn default() -> Self {
        Specimen::None
    }
}

/// Parameters of a linear specimen, as in the paper's Table 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearSpecimen {
    /// `M_b` \[kg\].
    pub m_b: f64,
    /// `K_b` \[N/m\].
    pub k_b: f64,
    /// `C_b` \[N·s/m\].
    pub c_b: f64,
}

impl LinearSpecimen {
    /// The corresponding [`Specimen::Linear`].
    pub const fn specimen(self) -> Specimen {
        Specimen::Linear { m_b: self.m_b, k_b: self.k_b, c_b: self.c_b }
    }

    /// Natural frequency √(K_b/M_b)/2π \[Hz\].
    pub fn frequency(&self) -> f64 {
        specimen_frequency(self.m_b, self.k_b)
    }
}

impl From<LinearSpecimen> for Specimen {
    fn from(s: LinearSpecimen) -> Self {
        s.specimen()
    }
}

/// Specimen 1 of Table 1: M_b1, K_b1 = 3.47e5 N/m, C_b1 = 28.61 N·s/m;
/// 3.860 Hz, damping ratio 0.001. The paper's "3.9 Hz" specimen (Fig. 7).
pub const SPECIMEN_3_9HZ: LinearSpecimen = LinearSpecimen { m_b: 590.0, k_b: 3.47e5, c_b: 28.61 };

/// Specimen 2 of Table 1: M_b2, C_b2 = 48.71 N·s/m, with K_b2 = 1.00e6 N/m as
/// read in docs/paper-reading.md#k_b (printed 1.00e8); 6.552 Hz, damping ratio 0.001.
/// The paper's "6.6 Hz" specimen (Figs. 5 and 8).
pub const SPECIMEN_6_6HZ: LinearSpecimen = LinearSpecimen { m_b: 590.0, k_b: 1.00e6, c_b: 48.71 };

/// Specimen 3 of Table 1: M_b3, C_b3 = 97.86 N·s/m, with K_b3 = 4.06e6 N/m as
/// read in docs/paper-reading.md#k_b (printed 4.06e8); 13.203 Hz, damping ratio 0.001.
pub const SPECIMEN_13_2HZ: LinearSpecimen = LinearSpecimen { m_b: 590.0, k_b: 4.06e6, c_b: 97.86 };

/// The degrading specimen of docs/scenarios.md#the-degrading-specimen: 6.55 Hz → 3.86 Hz between 8 s and 32 s,
/// M_b = 590 kg. C_b = 48.71 N·s/m is specimen 2's damping, i.e. a damping
/// ratio C_b/(2 M_b ω_n) of 0.0010 at 6.55 Hz rising to 0.0017 at 3.86 Hz
/// (a damaged specimen is not less damped).
pub const DEGRADING_SCENARIO: Specimen =
    Specimen::Degrading { m_b: 590.0, c_b: 48.71, f_start: 6.55, f_end: 3.86, t_start: 8.0, t_end: 32.0 };

/// Natural frequency √(K_b/M_b)/2π \[Hz\] of a specimen on a fixed base.
pub fn specimen_frequency(m_b: f64, k_b: f64) -> f64 {
    (k_b / m_b).sqrt() / TAU
}

/// Stiffness M_b (2π f)² \[N/m\] that gives natural frequency `f` \[Hz\].
pub fn specimen_stiffness(m_b: f64, f: f64) -> f64 {
    m_b * (TAU * f).powi(2)
}

impl Specimen {
    /// A [`Specimen::Degrading`] given by stiffnesses instead of frequencies:
    /// the stiffness drifts from `k_start` to `k_end` \[N/m\] (the frequency,
    /// not the stiffness, drifts linearly in time). For an FMU parameterised
    /// by `K_b` (start) and an end stiffness.
    pub fn degrading_from_stiffness(
        m_b: f64,
        c_b: f64,
        k_start: f64,
        k_end: f64,
        t_start: f64,
        t_end: f64,
    ) -> Specimen {
        Specimen::Degrading {
            m_b,
            c_b,
            f_start: specimen_frequency(m_b, k_start),
            f_end: specimen_frequency(m_b, k_end),
            t_start,
            t_end,
        }
    }

    /// Checks the parameters; the error names the FMU variable and value.
    pub fn validate(&self) -> Result<(), ParamError> {
        match *self {
            Specimen::None | Specimen::External => Ok(()),
            Specimen::Linear { m_b, k_b, c_b } => {
                positive("M_b", m_b, "kg")?;
                positive("K_b", k_b, "N/m")?;
                non_negative("C_b", c_b, "N.s/m")
            }
            Specimen::Degrading { m_b, c_b, f_start, f_end, t_start, t_end } => {
                positive("M_b", m_b, "kg")?;
                non_negative("C_b", c_b, "N.s/m")?;
                positive("f_start", f_start, "Hz")?;
                positive("f_end", f_end, "Hz")?;
                finite("t_start", t_start, "s")?;
                finite("t_end", t_end, "s")?;
                check("t_start", t_start, "s", Requirement::Below { other: "t_end", value: t_end })
            }
            Specimen::BoucWen { m_b, k_b, c_b, law } => {
                Specimen::Linear { m_b, k_b, c_b }.validate()?;
                law.validate()
            }
            Specimen::EnergyDegrading { m_b, k_b, c_b, damage } => {
                Specimen::Linear { m_b, k_b, c_b }.validate()?;
                damage.validate()
            }
        }
    }

    /// True when the specimen is simulated (has states): all but none and external.
    pub fn has_states(&self) -> bool {
        !matches!(self, Specimen::None | Specimen::External)
    }

    /// Specimen mass M_b, or `None` when there is no simulated specimen.
    pub fn mass(&self) -> Option<f64> {
        match *self {
            Specimen::Linear { m_b, .. }
            | Specimen::Degrading { m_b, .. }
            | Specimen::BoucWen { m_b, .. }
            | Specimen::EnergyDegrading { m_b, .. } => Some(m_b),
            Specimen::None | Specimen::External => None,
        }
    }

    /// Damping C_b (0 without a simulated specimen).
    pub fn damping(&self) -> f64 {
        match *self {
            Specimen::Linear { c_b, .. }
            | Specimen::Degrading { c_b, .. }
            | Specimen::BoucWen { c_b, .. }
            | Specimen::EnergyDegrading { c_b, .. } => c_b,
            Specimen::None | Specimen::External => 0.0,
        }
    }

    /// Stiffness K_b(t) at time `t` since the start (0 without a simulated specimen).
    /// For Bouc–Wen and energy-degrading specimens, whose stiffness depends on
    /// their state, this is the initial K_b (see [`crate::Outputs`] for the
    /// current one).
    pub fn stiffness_at(&self, t: f64) -> f64 {
        self.reference_stiffness() + self.stiffness_change(t)
    }

    /// Natural frequency f_n(t) on a fixed base (0 without a simulated specimen).
    pub fn frequency_at(&self, t: f64) -> f64 {
        match *self {
            Specimen::Linear { m_b, k_b, .. }
            | Specimen::BoucWen { m_b, k_b, .. }
            | Specimen::EnergyDegrading { m_b, k_b, .. } => specimen_frequency(m_b, k_b),
            Specimen::Degrading { .. } => self.drift_frequency(t).0,
            Specimen::None | Specimen::External => 0.0,
        }
    }

    /// The constant stiffness in the LTI part of the model: K_b (the initial
    /// one for Bouc–Wen and energy degrading), or the start stiffness of a
    /// degrading specimen.
    pub(crate) fn reference_stiffness(&self) -> f64 {
        match *self {
            Specimen::Linear { k_b, .. } | Specimen::BoucWen { k_b, .. } | Specimen::EnergyDegrading { k_b, .. } => k_b,
            Specimen::Degrading { m_b, f_start, .. } => specimen_stiffness(m_b, f_start),
            Specimen::None | Specimen::External => 0.0,
        }
    }

    /// The law of the specimen's internal state, for specimens that have one
    /// (Bouc–Wen and energy degrading); it adds its force to D.
    pub(crate) fn law(&self) -> Option<Law> {
        match *self {
            Specimen::BoucWen { k_b, law, .. } => Some(Law::BoucWen { kappa: (1.0 - law.alpha) * k_b, law }),
            Specimen::EnergyDegrading { k_b, c_b, damage, .. } => Some(Law::Damage { k0: k_b, c: c_b, law: damage }),
            _ => None,
        }
    }

    /// ΔK(t) = K_b(t) − reference stiffness (0 unless degrading).
    pub(crate) fn stiffness_change(&self, t: f64) -> f64 {
        match *self {
            Specimen::Degrading { m_b, f_start, .. } => {
                let f = self.drift_frequency(t).0;
                // (f − f0)(f + f0) keeps ΔK accurate when it is small.
                m_b * TAU * TAU * (f - f_start) * (f + f_start)
            }
            _ => 0.0,
        }
    }

    /// dΔK/dt at `t`, taken inside the drift window when `inside` is true
    /// and as 0 otherwise. The caller decides `inside` from a step's midpoint,
    /// so both ends of a step use the same one-sided derivative at the kinks.
    pub(crate) fn stiffness_rate(&self, t: f64, inside: bool) -> f64 {
        match *self {
            Specimen::Degrading { m_b, .. } if inside => {
                let (f, rate) = self.drift_frequency(t);
                m_b * TAU * TAU * 2.0 * f * rate
            }
            _ => 0.0,
        }
    }

    /// The times where K_b(t) has a kink (start and end of the drift).
    pub(crate) fn kinks(&self) -> Option<[f64; 2]> {
        match *self {
            Specimen::Degrading { t_start, t_end, .. } => Some([t_start, t_end]),
            _ => None,
        }
    }

    /// True when `t` lies strictly inside the drift window.
    pub(crate) fn drifting(&self, t: f64) -> bool {
        match *self {
            Specimen::Degrading { t_start, t_end, .. } => t > t_start && t < t_end,
            _ => false,
        }
    }

    /// (f_n(t), df_n/dt inside the window) of a degrading specimen.
    fn drift_frequency(&self, t: f64) -> (f64, f64) {
        match *self {
            Specimen::Degrading { f_start, f_end, t_start, t_end, .. } => {
                let rate = (f_end - f_start) / (t_end - t_start);
                let f = if t <= t_start {
                    f_start
                } else if t >= t_end {
                    f_end
                } else {
                    f_start + rate * (t - t_start)
                };
                (f, rate)
            }
            _ => (0.0, 0.0),
        }
    }
}
