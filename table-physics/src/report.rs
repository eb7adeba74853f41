//! What a step reports and what the plant outputs.

use serde::{Deserialize, Serialize};

/// Set of events seen during a step (a small bit set; `Copy`, no allocation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Events(u8);

impl Events {
    /// No event.
    pub const NONE: Events = Events(0);
    /// |V_e| exceeded `valve_command_max`; the command was clamped.
    pub const VALVE_SATURATED: Events = Events(1);
    /// |Y_p| went from within `stroke_max` to beyond it during the step.
    pub const STROKE_CROSSED: Events = Events(2);
    /// |Y_p| > `stroke_max` at the end of the step (no end-stop is modelled).
    pub const BEYOND_STROKE: Events = Events(4);
    /// An input was NaN or infinite: a NaN command or force was replaced by
    /// 0, an infinite command saturated.
    pub const NON_FINITE_INPUT: Events = Events(8);
    /// t or h was not finite, or h < 0: nothing was done.
    pub const INVALID_STEP: Events = Events(16);

    /// True when every event of `other` is in `self`.
    pub fn contains(self, other: Events) -> bool {
        self.0 & other.0 == other.0
    }
    /// True when no event is set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// Adds the events of `other`.
    pub fn insert(&mut self, other: Events) {
        self.0 |= other.0;
    }
    /// The raw bits.
    pub fn bits(self) -> u8 {
        self.0
    }
}

impl std::fmt::Display for Events {
    /// The names of the events joined by `|` (e.g. `VALVE_SATURATED|BEYOND_STROKE`),
    /// or `NONE`; for log messages.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const NAMES: [(Events, &str); 5] = [
            (Events::VALVE_SATURATED, "VALVE_SATURATED"),
            (Events::STROKE_CROSSED, "STROKE_CROSSED"),
            (Events::BEYOND_STROKE, "BEYOND_STROKE"),
            (Events::NON_FINITE_INPUT, "NON_FINITE_INPUT"),
            (Events::INVALID_STEP, "INVALID_STEP"),
        ];
        if self.is_empty() {
            return f.write_str("NONE");
        }
        let mut sep = "";
        for (e, name) in NAMES {
            if self.contains(e) {
                write!(f, "{sep}{name}")?;
                sep = "|";
            }
        }
        Ok(())
    }
}

impl std::ops::BitOr for Events {
    type Output = Events;
    fn bitor(self, rhs: Events) -> Events {
        Events(self.0 | rhs.0)
    }
}

/// Where the piston first crossed the stroke limit during a step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrokeCrossing {
    /// End of the internal sub-step at which |Y_p| > `stroke_max` was seen \[s\].
    pub time: f64,
    /// Y_p there \[m\].
    pub piston_displacement: f64,
}

/// What happened during a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Events seen.
    pub events: Events,
    /// The valve command actually held over the step \[V\] (after saturation).
    pub valve_command_applied: f64,
    /// The first stroke crossing in the step, if any.
    pub stroke_crossing: Option<StrokeCrossing>,
    /// The specimen's law did not converge: the step stopped there, and
    /// [`crate::Plant::divergence`] says why. The state is the last one reached.
    pub unconverged: Option<Unconverged>,
}

/// Where a specimen's iteration failed in a step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unconverged {
    /// Time of the failed piece's start \[s\].
    pub time: f64,
    /// Length of the shortest piece tried \[s\].
    pub piece: f64,
}

/// Plant outputs at the current time. Accelerations in m/s².
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Y_t \[m\].
    pub table_displacement: f64,
    /// Ẏ_t \[m/s\].
    pub table_velocity: f64,
    /// Ÿ_t = (N_t − D)/M_t, eq (5) (true value).
    pub table_acceleration: f64,
    /// Accelerometer signal: true Ÿ_t plus noise and drift.
    pub table_acceleration_sensor: f64,
    /// Y_p \[m\].
    pub piston_displacement: f64,
    /// Ẏ_p \[m/s\].
    pub piston_velocity: f64,
    /// P_m \[Pa\].
    pub cylinder_pressure: f64,
    /// D \[N\], eq (7): force of the specimen on the table, positive opposing
    /// its motion (the external force for `Specimen::External`).
    pub specimen_force: f64,
    /// Load-cell reading of D \[N\]: (1 + gain error)·D plus noise (equal to D by default).
    pub specimen_force_sensor: f64,
    /// Y_z \[m\] (0 without a simulated specimen).
    pub specimen_displacement: f64,
    /// Ẏ_z \[m/s\] (0 without a simulated specimen).
    pub specimen_velocity: f64,
    /// The specimen's current stiffness \[N/m\] (0 without a simulated
    /// specimen): K_b, K_b(t) when degrading in time, K_b0 (1 − d) when
    /// degrading with energy, the tangent dD/du for Bouc–Wen.
    pub specimen_stiffness: f64,
    /// z \[-\] of a Bouc–Wen specimen (0 otherwise).
    pub specimen_hysteresis: f64,
    /// E \[J\]: energy dissipated by the damper of an energy-degrading
    /// specimen, ∫ C_b u̇² dt (0 otherwise).
    pub specimen_dissipated_energy: f64,
    /// d \[-\]: damage of an energy-degrading specimen, K_b = K_b0 (1 − d) (0 otherwise).
    pub specimen_damage: f64,
    /// N_t \[N\], eq (4): coupling force on the table.
    pub coupling_force: f64,
    /// Q_m = q_v − C_al P_m \[m³/s\], eq (1): flow into the cylinder.
    pub valve_flow: f64,
}
