//! Stiffness degradation driven by dissipated energy, for the `degrading`
//! specimen in `energy` mode.
//!
//! ```text
//! K_b(E) = K_b0 (1 − d(E)),   d(E) = d_max (1 − exp(−E / E_ref)),   Ė = C_b δ̇²
//! ```
//!
//! E \[J\] is the energy the specimen's damper has dissipated. In an
//! equivalent-linear specimen C_b stands for the hysteretic losses of the
//! real one, so E plays the part of the cumulative hysteretic energy that
//! energy-based damage indices use (the second term of Park & Ang's index:
//! Y.-J. Park and A. H.-S. Ang, "Mechanistic seismic damage model for
//! reinforced concrete", J. Struct. Eng. 111 (1985) 722–739). The
//! exponential saturation is the usual continuum-damage law with a damage
//! limit d_max < 1 (the specimen does not lose all its stiffness).
//!
//! d rises monotonically with E (E only grows), so K_b only falls; with
//! E_ref → ∞ (allowed here: d ≡ 0) the specimen is linear. Ė = C_b δ̇² is
//! smooth, so this model has no kinks and its integration needs no event
//! location. The plant integrates E together with the linear part (see
//! [`crate::element`]), with the stiffness loss −K_b0 d(E) δ as the extra
//! force.

use crate::param_error::{check, ParamError, Requirement};
use serde::{Deserialize, Serialize};

/// Parameters of the energy damage law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyDamage {
    /// E_ref \[J\] (`damage_energy_ref`): dissipated energy at which
    /// 63 % of the damage has happened. > 0; +∞ turns damage off.
    pub energy_ref: f64,
    /// d_max \[-\] (`damage_max`): the damage reached as E → ∞, in \[0, 1).
    pub damage_max: f64,
}

/// Defaults for the paper's degrading scenario: d_max = 1 − 3.47e5/1e6 =
/// 0.653, so the fully damaged 6.55 Hz specimen ends at 3.86 Hz as in
/// docs/scenarios.md; E_ref = 20 J, against the 35 J (no DOB) and 96 J (DOB) that the
/// linear 6.6 Hz specimen's damper dissipates over the 40 s docs/test-signal.md test.
pub const ENERGY_DAMAGE_DEFAULT: EnergyDamage = EnergyDamage { energy_ref: 20.0, damage_max: 0.653 };

impl Default for EnergyDamage {
    /// [`ENERGY_DAMAGE_DEFAULT`].
    fn default() -> Self {
        ENERGY_DAMAGE_DEFAULT
    }
}

impl EnergyDamage {
    /// Checks the parameters; the error names the FMU variable.
    pub fn validate(&self) -> Result<(), ParamError> {
        // An infinite E_ref (no damage) is accepted; only NaN and <= 0 are not.
        if self.energy_ref.is_nan() || self.energy_ref <= 0.0 {
            return Err(ParamError::new("damage_energy_ref", self.energy_ref, "J", Requirement::Positive));
        }
        check("damage_max", self.damage_max, "", Requirement::HalfOpen(0.0, 1.0))
    }

    /// d(E) and dd/dE. `expm1` keeps d accurate (relative) for E ≪ E_ref.
    pub fn damage(&self, e: f64) -> (f64, f64) {
        let x = -e / self.energy_ref;
        (-self.damage_max * x.exp_m1(), self.damage_max * x.exp() / self.energy_ref)
    }

    /// d(E) and dd/dE from their values `d0`, `dd0` at a nearby E0, without
    /// exponentials when |E − E0| ≤ 2⁻¹⁴ E_ref (every iterate of a sub-step:
    /// E changes by about 5e-6 E_ref there):
    /// d(E) = d0 + (d_max − d0) m and dd/dE = dd0 (1 − m), m = 1 − e^(−(E−E0)/E_ref),
    /// with m from its Taylor series to u⁴ (remainder u⁵/120, below 2⁻⁶² of m).
    pub(crate) fn damage_near(&self, e0: f64, d0: f64, dd0: f64, e: f64) -> (f64, f64) {
        let u = (e - e0) * (1.0 / self.energy_ref);
        let m = if u.abs() <= 1.0 / 16384.0 {
            // 1 − e^(−u) = u − u²/2 + u³/6 − u⁴/24 + …, grouped (Estrin) as
            // u ((1 − u/2) + u² (1/6 − u/24)) to halve the chain of
            // dependent operations that the integrator's iteration waits on.
            u * ((1.0 - 0.5 * u) + (u * u) * (1.0 / 6.0 - u * (1.0 / 24.0)))
        } else {
            -(-u).exp_m1()
        };
        (d0 + (self.damage_max - d0) * m, dd0 * (1.0 - m))
    }

    /// K_b(E) = K_b0 (1 − d(E)) \[N/m\].
    pub fn stiffness(&self, k0: f64, e: f64) -> f64 {
        k0 * (1.0 - self.damage(e).0)
    }
}
