//! The complete digital controller: feedforward, state feedback and DOB.
//!
//! ```text
//! R   = (A_I s² + V_I K1 s + K1 K2)/(K1 K2 d(s)) · a_ref                        (eq. 8, Fig. 3)
//! E   = F_p K_ad (R − Y_p) − F_tv K_ta/(1 + τ_int s) · Y_ta − F_ta K_ta Y_ta      (eq. 10)
//! V_e = E − K_pr F_pr P_m  [+ V_c when the compensator is enabled]
//! V_c = G_L N/A_a · G_B D̂   (compensator = dob, eqs. 9, 18–19)
//!     = Q F D̂  or  Q F D_lc  (dob_corrected, load_cell: see [`crate::compensator`])
//! ```
//!
//! Timing follows docs/model.md#timing-and-discretisation: at sample k the controller reads the inputs and
//! its output V_e(k) already depends on them (direct feedthrough).
//! [`Controller::output`] computes sample k from the stored state and the
//! inputs without changing anything, so a master may call it any number of
//! times; [`Controller::advance`] then commits sample k. Both evaluate the same
//! private function, so `output` followed by `advance` gives bit-for-bit the
//! numbers of the fused [`Controller::step`]. No call allocates.

use crate::compensator::{CompensatorKind, ForceCompensator, ForceSignals};
use crate::dob::{Dob, DobSignals};
use crate::feedforward::IntegralCompensator;
use crate::params::ControllerParams;
use crate::tustin::FirstOrder;
use serde::{Deserialize, Serialize};

/// Controller inputs at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Desired table acceleration `a_ref` \[m/s²\].
    pub acceleration_reference: f64,
    /// Piston displacement `Y_p` \[m\].
    pub piston_displacement: f64,
    /// Table acceleration `Y_ta` \[m/s²\] (the accelerometer signal).
    pub table_acceleration: f64,
    /// Cylinder differential pressure `P_m` \[Pa\].
    pub cylinder_pressure: f64,
    /// Measured base force of the specimen `D_lc` \[N\] (load cell), positive
    /// when it pushes on the table against its motion; used by `load_cell` only.
    #[serde(default)]
    pub specimen_force_measured: f64,
}

#[cfg(feature = "plant")]
impl Inputs {
    /// The inputs at one sample from the plant model's outputs, wired as the
    /// FMUs are connected: the piston displacement, the accelerometer's and
    /// the load cell's readings (not the true values) and the pressure. For
    /// closed loops without FMI (tests, benchmarks, design studies).
    pub fn from_plant(acceleration_reference: f64, o: &table_physics::Outputs) -> Inputs {
        Inputs {
            acceleration_reference,
            piston_displacement: o.piston_displacement,
            table_acceleration: o.table_acceleration_sensor,
            cylinder_pressure: o.cylinder_pressure,
            specimen_force_measured: o.specimen_force_sensor,
        }
    }
}

/// Controller outputs at one sample.
///
/// Always `valve_command = feedback_command + dob_command`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Servo-valve command `V_e` \[V\] (eq. 9 plus the DOB term).
    pub valve_command: f64,
    /// Displacement reference `R` \[m\] (eq. 8).
    pub displacement_reference: f64,
    /// `G_B·D̂` \[N\]: band-passed reaction-force estimate (eqs. 17, 19);
    /// computed whether or not the DOB is enabled.
    pub disturbance_estimate: f64,
    /// The compensator's term in `V_e` \[V\]: `dob_filter_output` when enabled, 0 when not.
    pub dob_command: f64,
    /// `E − K_pr F_pr P_m` \[V\]: the state-feedback command of eq. (9) alone.
    pub feedback_command: f64,
    /// The chosen compensator's V_c \[V\] before the on/off gate:
    /// `G_L·N/A_a·G_B·D̂` for `dob`, `Q·F·D` for the force compensators.
    pub dob_filter_output: f64,
}

/// Everything computed at one sample, kept so `advance` can update the
/// states with exactly the values `output` reported.
#[derive(Clone, Copy, Debug, Default)]
struct Evaluation {
    out: Outputs,
    dob: DobSignals,
    force: Option<ForceSignals>,
    velocity_filter_out: f64,
}

/// One sample evaluated by [`Controller::evaluate_into`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Sample {
    u: Inputs,
    dob_enabled: bool,
    ev: Evaluation,
}

impl Sample {
    /// The sample's outputs.
    pub fn outputs(&self) -> &Outputs {
        &self.ev.out
    }

    /// Evaluated for exactly these inputs (bit for bit) and gate.
    #[inline]
    pub fn is_for(&self, u: &Inputs, dob_enabled: bool) -> bool {
        let a = &self.u;
        (a.acceleration_reference.to_bits() == u.acceleration_reference.to_bits())
            & (a.piston_displacement.to_bits() == u.piston_displacement.to_bits())
            & (a.table_acceleration.to_bits() == u.table_acceleration.to_bits())
            & (a.cylinder_pressure.to_bits() == u.cylinder_pressure.to_bits())
            & (a.specimen_force_measured.to_bits() == u.specimen_force_measured.to_bits())
            & (self.dob_enabled == dob_enabled)
    }
}

/// The shaking-table controller with disturbance observer.
///
/// Built once from [`ControllerParams`] (all filter coefficients are computed
/// in [`Controller::new`]); then per sample `output` (pure) and `advance`.
/// `Clone` and serde give a complete snapshot of the state (for FMI
/// get/set-state).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Controller {
    params: ControllerParams,
    feedforward: IntegralCompensator,
    /// `1/(1 + τ_int s)` acting on Y_ta (the "velocity" pseudo-integrator).
    velocity_filter: FirstOrder,
    dob: Dob,
    /// The `dob_corrected` or `load_cell` compensator, when chosen.
    force: Option<ForceCompensator>,
    /// Precomputed gains.
    g_disp: f64,
    g_vel: f64,
    g_acc: f64,
    g_pres: f64,
}

impl Controller {
    /// Validate `p` and compute all filter coefficients; states start at zero.
    ///
    /// `Err` names the offending parameter by its FMU variable name with its
    /// value, e.g. `"Ts = 0 s must be > 0"`; see [`ControllerParams::validate`].
    pub fn new(p: &ControllerParams) -> Result<Self, String> {
        p.validate()?;
        Ok(Controller {
            params: *p,
            feedforward: IntegralCompensator::new(p),
            velocity_filter: FirstOrder::tustin(&[1.0], &[p.tau_int, 1.0], p.ts),
            dob: Dob::new(p),
            force: match p.compensator.kind {
                CompensatorKind::Dob => None,
                _ => Some(ForceCompensator::new(p)?),
            },
            g_disp: p.f_p * p.k_ad,
            g_vel: p.f_tv * p.k_ta,
            g_acc: p.f_ta * p.k_ta,
            g_pres: p.k_pr * p.f_pr,
        })
    }

    #[inline(always)]
    fn evaluate(&self, u: &Inputs, dob_enabled: bool) -> Evaluation {
        let r = self.feedforward.output(u.acceleration_reference);
        let vf = self.velocity_filter.output(u.table_acceleration);
        let e = self.g_disp * (r - u.piston_displacement) - self.g_vel * vf - self.g_acc * u.table_acceleration;
        let feedback = e - self.g_pres * u.cylinder_pressure;
        let dob = self.dob.evaluate(u.cylinder_pressure, u.table_acceleration);
        let force = self.force.as_ref().map(|f| {
            f.evaluate(u.cylinder_pressure, u.piston_displacement, u.table_acceleration, u.specimen_force_measured)
        });
        let filter_output = match &force {
            Some(f) => f.command,
            None => dob.command,
        };
        let dob_command = if dob_enabled { filter_output } else { 0.0 };
        Evaluation {
            out: Outputs {
                valve_command: feedback + dob_command,
                displacement_reference: r,
                disturbance_estimate: dob.band[5],
                dob_command,
                feedback_command: feedback,
                dob_filter_output: filter_output,
            },
            dob,
            force,
            velocity_filter_out: vf,
        }
    }

    #[inline(always)]
    fn commit_evaluation(&mut self, u: &Inputs, ev: &Evaluation) {
        self.feedforward.advance(u.acceleration_reference);
        self.velocity_filter.advance(u.table_acceleration, ev.velocity_filter_out);
        self.dob.advance(&ev.dob);
        if let (Some(f), Some(s)) = (self.force.as_mut(), ev.force.as_ref()) {
            f.advance(s);
        }
    }

    /// Outputs at the current sample for inputs `u`, without changing the
    /// state (may be called repeatedly). `dob_enabled` only gates the
    /// compensator's term; its filters (and the paper DOB's) run either way.
    pub fn output(&self, u: &Inputs, dob_enabled: bool) -> Outputs {
        self.evaluate(u, dob_enabled).out
    }

    /// Commit the current sample with inputs `u` (the same ones given to
    /// `output`); afterwards `output` is for the next sample.
    pub fn advance(&mut self, u: &Inputs, dob_enabled: bool) {
        let ev = self.evaluate(u, dob_enabled);
        self.commit_evaluation(u, &ev);
    }

    /// `output` and `advance` in one call (evaluates once).
    pub fn step(&mut self, u: &Inputs, dob_enabled: bool) -> Outputs {
        let ev = self.evaluate(u, dob_enabled);
        self.commit_evaluation(u, &ev);
        ev.out
    }

    /// The sample for inputs `u`, evaluated into `out` without changing the
    /// state: its outputs, and what [`Controller::commit`] needs to commit it
    /// later without evaluating again.
    #[inline]
    pub fn evaluate_into(&self, u: &Inputs, dob_enabled: bool, out: &mut Sample) {
        out.u = *u;
        out.dob_enabled = dob_enabled;
        out.ev = self.evaluate(u, dob_enabled);
    }

    /// Commit `s`, evaluated on this state (no sample committed since): bit
    /// for bit `step(s.inputs(), s.dob_enabled())`.
    #[inline]
    pub fn commit(&mut self, s: &Sample) -> Outputs {
        self.commit_evaluation(&s.u, &s.ev);
        s.ev.out
    }

    /// Zero every filter state (back to the state after `new`).
    pub fn reset(&mut self) {
        self.feedforward.reset();
        self.velocity_filter.reset();
        self.dob.reset();
        if let Some(f) = self.force.as_mut() {
            f.reset();
        }
    }

    /// The parameters this controller was built from.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// The integral compensator (feedforward), e.g. for its R_a, R_v, R_d.
    pub fn feedforward(&self) -> &IntegralCompensator {
        &self.feedforward
    }

    /// The `1/(1 + τ_int s)` section on Y_ta.
    pub fn velocity_filter(&self) -> &FirstOrder {
        &self.velocity_filter
    }

    /// The disturbance observer.
    pub fn dob(&self) -> &Dob {
        &self.dob
    }

    /// What each entry of [`Controller::states`] is, for messages.
    pub const STATE_NAMES: [&'static str; 18] = [
        "feedforward, state 1",
        "feedforward, state 2",
        "velocity filter 1/(1 + tau_int s)",
        "G_B section 1, state 1",
        "G_B section 1, state 2",
        "G_B section 2, state 1",
        "G_B section 2, state 2",
        "G_B section 3, state 1",
        "G_B section 3, state 2",
        "G_B section 4, state 1",
        "G_B section 4, state 2",
        "G_B section 5, state 1",
        "G_B section 5, state 2",
        "G_B section 6, state 1",
        "G_B section 6, state 2",
        "G_L N/A_a, state 1",
        "G_L N/A_a, state 2",
        "G_L N/A_a, state 3",
    ];

    /// The force compensator (`dob_corrected`, `load_cell`), if chosen.
    pub fn force_compensator(&self) -> Option<&ForceCompensator> {
        self.force.as_ref()
    }

    /// Whether every entry of [`Controller::states`] is finite, read in place
    /// (no copy): the check after every step.
    #[inline]
    pub fn states_finite(&self) -> bool {
        let ff = self.feedforward.state();
        ff[0].is_finite() & ff[1].is_finite() & self.velocity_filter.state()[0].is_finite() & self.dob.states_finite()
    }

    /// Every filter state, flattened (2 feedforward + 1 velocity + 15 DOB),
    /// for continuity checks.
    #[inline]
    pub fn states(&self) -> [f64; 18] {
        let mut s = [0.0; 18];
        s[..2].copy_from_slice(&self.feedforward.state());
        s[2] = self.velocity_filter.state()[0];
        s[3..].copy_from_slice(&self.dob.states());
        s
    }
}
