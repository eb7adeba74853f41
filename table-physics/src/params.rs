//! Table 1 parameters of the table and actuator, the physical limits, and the
//! checks that refuse unphysical values.

use crate::param_error::{check, ParamError, Requirement};
use serde::{Deserialize, Serialize};

/// Parameters of the servo valve, cylinder, coupling and table: paper eqs (1)-(5).
///
/// Field names follow the paper's symbols (lower-cased); the FMU variable name
/// of each field is given in its doc and is the name used in error messages.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantParams {
    /// `K_sv` \[m³/(s·V)\]: servo-valve flow gain (gain of the power amplifier), eq (1).
    pub k_sv: f64,
    /// `omega_sv` \[rad/s\]: natural frequency ω_sv of the second-order servo-valve model, eq (1).
    pub omega_sv: f64,
    /// `zeta_sv` \[-\]: damping ratio ζ of the servo-valve model, eq (1).
    pub zeta_sv: f64,
    /// `C_al` \[m³/(Pa·s)\]: leakage coefficient of the cylinder, eq (1).
    pub c_al: f64,
    /// `A_a` \[m²\]: piston area, eqs (2)-(3).
    pub a_a: f64,
    /// `K_a` \[m³/Pa\]: oil compliance of cylinder and piping ("stiffness of piston"), eq (2).
    pub k_a: f64,
    /// `M_t` \[kg\]: table mass, eq (5).
    pub m_t: f64,
    /// `M_a` \[kg\]: effective piston mass, eq (3).
    pub m_a: f64,
    /// `C_af` \[N·s/m\]: viscous friction of the piston, eq (3).
    pub c_af: f64,
    /// `C_j` \[N·s/m\]: damping of the hydrostatic coupling, eq (4).
    pub c_j: f64,
    /// `K_j` \[N/m\]: stiffness of the hydrostatic coupling, eq (4).
    pub k_j: f64,
}

/// The paper's Table 1 values (Iwasaki et al. 2005). The unit of `C_al` is
/// printed as m³·Pa/s; it is read as m³/(Pa·s), the only unit that makes eq (1)
/// consistent.
pub const TABLE1: PlantParams = PlantParams {
    k_sv: 4.01e-4,
    omega_sv: 3.43e2,
    zeta_sv: 1.42,
    c_al: 9.37e-12,
    a_a: 6.18e-3,
    k_a: 1.42e-13,
    m_t: 2.70e3,
    m_a: 1.90e2,
    c_af: 3.91e3,
    c_j: 5.83e4,
    k_j: 4.13e8,
};

impl Default for PlantParams {
    /// [`TABLE1`].
    fn default() -> Self {
        TABLE1
    }
}

impl PlantParams {
    /// Checks every parameter. The error names the field as the FMU variable,
    /// with its value and unit, e.g. `"M_t = -1 kg must be > 0"`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("K_sv", self.k_sv, "m3/(s.V)")?;
        positive("omega_sv", self.omega_sv, "rad/s")?;
        positive("zeta_sv", self.zeta_sv, "")?;
        non_negative("C_al", self.c_al, "m3/(Pa.s)")?;
        positive("A_a", self.a_a, "m2")?;
        positive("K_a", self.k_a, "m3/Pa")?;
        positive("M_t", self.m_t, "kg")?;
        positive("M_a", self.m_a, "kg")?;
        non_negative("C_af", self.c_af, "N.s/m")?;
        non_negative("C_j", self.c_j, "N.s/m")?;
        positive("K_j", self.k_j, "N/m")?;
        Ok(())
    }
}

/// Physical limits that the model reports (it has no end-stop physics).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// `valve_command_max` \[V\]: the servo amplifier saturates at |V_e| = this.
    ///
    /// Default 10 V, the usual ±10 V servo-amplifier range. The docs/test-signal.md test
    /// signal (1 m/s² RMS, 0.5-20 Hz) needs a table velocity of about
    /// 0.036 m/s RMS; at steady flow V_e = v (A_a + C_al C_af / A_a) / K_sv
    /// = 15.4 V·s/m · v, i.e. about 0.56 V RMS and about 2.5 V peak (crest
    /// factor ≈ 4), so the default is never reached in the paper's tests.
    pub valve_command_max: f64,
    /// `stroke_max` \[m\]: the piston stroke end |Y_p|. Default 0.25 m, far above
    /// the ≈ 4 mm RMS table displacement of the docs/test-signal.md signal. Crossing it is
    /// only reported.
    pub stroke_max: f64,
}

/// The default limits (see [`Limits`]).
pub const LIMITS_DEFAULT: Limits = Limits { valve_command_max: 10.0, stroke_max: 0.25 };

impl Default for Limits {
    /// [`LIMITS_DEFAULT`].
    fn default() -> Self {
        LIMITS_DEFAULT
    }
}

impl Limits {
    /// Checks both limits are finite and > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("valve_command_max", self.valve_command_max, "V")?;
        positive("stroke_max", self.stroke_max, "m")
    }
}

/// Requires a finite value within ±[`MAX_MAGNITUDE`].
pub(crate) fn finite(name: &'static str, value: f64, unit: &'static str) -> Result<(), ParamError> {
    check(name, value, unit, Requirement::Finite)
}

/// Requires a finite value > 0.
pub(crate) fn positive(name: &'static str, value: f64, unit: &'static str) -> Result<(), ParamError> {
    check(name, value, unit, Requirement::Positive)
}

/// Requires a finite value ≥ 0.
pub(crate) fn non_negative(name: &'static str, value: f64, unit: &'static str) -> Result<(), ParamError> {
    check(name, value, unit, Requirement::NonNegative)
}
