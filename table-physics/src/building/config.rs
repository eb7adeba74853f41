//! The building's configuration: its storeys and their laws.

use super::MAX_STOREYS;
use crate::element::bouc_wen::BoucWen;
use crate::param_error::{check, ParamError, Requirement};
use crate::specimen::SPECIMEN_6_6HZ;
use serde::{Deserialize, Serialize};

/// One storey: the floor above it, and the columns (spring and damper)
/// between that floor and the one below.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Storey {
    /// m_i \[kg\]: mass of the floor above the storey.
    pub mass: f64,
    /// k_i \[N/m\]: storey stiffness (initial, for Bouc–Wen).
    pub stiffness: f64,
    /// c_i \[N·s/m\]: storey damping.
    pub damping: f64,
    /// The storey's hysteresis, or `None` for a linear storey.
    pub hysteresis: Option<BoucWen>,
}

/// The paper's 6.6 Hz specimen as one storey: M_b = 590 kg, K_b = 1e6 N/m,
/// C_b = 48.71 N·s/m (Table 1, specimen 2, as docs/paper-reading.md#k_b reads it).
pub const STOREY_6_6HZ: Storey =
    Storey { mass: SPECIMEN_6_6HZ.m_b, stiffness: SPECIMEN_6_6HZ.k_b, damping: SPECIMEN_6_6HZ.c_b, hysteresis: None };

/// The building: its storeys from the table up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Building {
    /// Storeys 1..N, N ≤ [`MAX_STOREYS`].
    pub storeys: Vec<Storey>,
}

impl Building {
    /// N identical storeys.
    pub fn uniform(n: usize, storey: Storey) -> Building {
        Building { storeys: vec![storey; n] }
    }

    /// Checks the parameters. Errors name the FMU variable of the storey
    /// (`m_3`, `k_3`, `c_3`, `yield_drift_3`, `bouc_wen_*`).
    pub fn validate(&self) -> Result<(), ParamError> {
        let n = self.storeys.len();
        check("storeys", n as f64, "", Requirement::Count(1, MAX_STOREYS))?;
        for (i, s) in self.storeys.iter().enumerate() {
            let storey = |field, value, unit, req| {
                check(field, value, unit, req).map_err(|e| ParamError { index: Some(i + 1), ..e })
            };
            storey("m", s.mass, "kg", Requirement::Positive)?;
            storey("k", s.stiffness, "N/m", Requirement::Positive)?;
            storey("c", s.damping, "N.s/m", Requirement::NonNegative)?;
            if let Some(law) = &s.hysteresis {
                storey("yield_drift", law.yield_displacement, "m", Requirement::Positive)?;
                law.validate()?;
            }
        }
        Ok(())
    }

    /// Undamped natural frequencies \[Hz\] on a fixed base, ascending: the
    /// eigenvalues of M^(−1/2) K M^(−1/2).
    pub fn mode_frequencies(&self) -> Vec<f64> {
        let n = self.storeys.len();
        let s = &self.storeys;
        let k_at = |i: usize| if i < n { s[i].stiffness } else { 0.0 };
        let km = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            let k = if i == j {
                k_at(i) + k_at(i + 1)
            } else if j == i + 1 {
                -k_at(j)
            } else if i == j + 1 {
                -k_at(i)
            } else {
                0.0
            };
            k / (s[i].mass * s[j].mass).sqrt()
        });
        let mut w: Vec<f64> =
            km.symmetric_eigenvalues().iter().map(|l| l.max(0.0).sqrt() / std::f64::consts::TAU).collect();
        w.sort_by(f64::total_cmp);
        w
    }
}
