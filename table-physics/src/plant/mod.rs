//! The plant: configuration, state, time stepping and outputs.

use crate::cache::Cache;
use crate::element::ElementState;
use crate::model::{LinearModel, Vec9, E_B, E_J, N, P_M, Q_V, V_B, V_J, V_T, Y_T};
use crate::param_error::ParamError;
use crate::params::{finite, positive, Limits, PlantParams};
use crate::report::{Events, Outputs, StepReport, StrokeCrossing, Unconverged};
use crate::sensor::{Accelerometer, LoadCell};
use crate::specimen::Specimen;
use integrable::check_integrable;
use serde::{Deserialize, Serialize};
use substep::SubStepOf;

mod integrable;
mod substep;

/// Everything that defines a plant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantConfig {
    /// Table 1 parameters of valve, cylinder, coupling and table.
    pub params: PlantParams,
    /// The specimen model.
    pub specimen: Specimen,
    /// Valve saturation and stroke limit.
    pub limits: Limits,
    /// Accelerometer noise and drift.
    pub sensor: Accelerometer,
    /// Load-cell scale error and noise.
    #[serde(default)]
    pub load_cell: LoadCell,
}

impl Default for PlantConfig {
    /// Table 1, bare table, default limits, ideal accelerometer.
    fn default() -> Self {
        PlantConfig {
            params: PlantParams::default(),
            specimen: Specimen::None,
            limits: Limits::default(),
            sensor: Accelerometer::default(),
            load_cell: LoadCell::default(),
        }
    }
}

impl PlantConfig {
    /// Checks every parameter (see [`Plant::new`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.params.validate()?;
        self.specimen.validate()?;
        self.limits.validate()?;
        self.sensor.validate()?;
        self.load_cell.validate()
    }
}

/// Default largest internal step \[s\]: the controller period of the paper.
pub const DEFAULT_MAX_INTERNAL_STEP: f64 = 2e-4;

/// Kinks of K_b(t) closer than this to a step's ends do not split it \[s\].
const KINK_EPS: f64 = 1e-10;

/// The shaking-table plant. `Clone` and serde make it usable as FMU state;
/// the cached discretisations are not serialised and are rebuilt on demand
/// (deterministically, so a restored plant continues bit for bit).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plant {
    cfg: PlantConfig,
    x: Vec9,
    time: f64,
    beyond_stroke: bool,
    max_step: f64,
    /// Internal state of a Bouc–Wen or energy-degrading specimen.
    #[serde(default)]
    element: ElementState,
    /// The last internal sub-step: a sub-step of another length takes the
    /// path for varying steps (`varying.rs`) instead of a new exponential.
    /// State, so that a restored plant takes the same path, bit for bit.
    last_step: Option<f64>,
    #[serde(skip)]
    model: Option<LinearModel>,
    #[serde(skip)]
    cache: Cache,
}

impl Plant {
    /// A plant at rest at the origin (all states 0) at time `t0` \[s\].
    ///
    /// Validates every parameter (finite; > 0 for masses, stiffnesses, areas,
    /// gains, frequencies and limits; ≥ 0 for damping and leakage;
    /// t_start < t_end). The error names the FMU variable and its value, e.g.
    /// `"M_t = -1 kg must be > 0"`.
    pub fn new(cfg: &PlantConfig, t0: f64) -> Result<Plant, String> {
        cfg.validate()?;
        finite("start_time", t0, "s")?;
        let model = LinearModel::new(&cfg.params, &cfg.specimen);
        check_integrable(cfg, &model, DEFAULT_MAX_INTERNAL_STEP)?;
        Ok(Plant {
            cfg: *cfg,
            x: Vec9::zeros(),
            time: t0,
            beyond_stroke: false,
            max_step: DEFAULT_MAX_INTERNAL_STEP,
            element: ElementState::default(),
            last_step: None,
            model: Some(model),
            cache: Cache::default(),
        })
    }

    /// Back to rest at the origin at time `t0`, keeping the configuration.
    pub fn reset(&mut self, t0: f64) {
        self.x = Vec9::zeros();
        self.time = t0;
        self.beyond_stroke = false;
        self.element = ElementState::default();
        self.last_step = None;
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// Current time of the plant \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The state vector, ordered and defined as the index constants of
    /// [`crate::model`] (relative coordinates for coupling and specimen).
    pub fn state(&self) -> [f64; N] {
        self.x.into()
    }

    /// Largest internal step \[s\] (default [`DEFAULT_MAX_INTERNAL_STEP`]).
    pub fn max_internal_step(&self) -> f64 {
        self.max_step
    }

    /// Sets the largest internal step \[s\]. Longer communication steps are cut
    /// into equal sub-steps no longer than this. The LTI part is exact for
    /// any value; this sets the time resolution of the stroke check and the
    /// accuracy of the degrading specimen (see [`Plant::step`]).
    pub fn set_max_internal_step(&mut self, h: f64) -> Result<(), String> {
        positive("max_internal_step", h, "s")?;
        self.max_step = h;
        Ok(())
    }

    /// Advances from `t` to `t + h`, holding `valve_command` \[V\] (clamped to
    /// ±`valve_command_max`) and `external_force` \[N\] (used only by
    /// [`Specimen::External`]). `t` is authoritative: the plant's time becomes
    /// `t + h` even if it was not `t` before.
    ///
    /// The linear part is integrated exactly (e^{Ah}) for the held inputs, so
    /// the trajectory at common points does not depend on how time is cut into
    /// steps (measured ≤ 2e-12 relative, rounding). A degrading specimen adds the force
    /// ΔK(t)·(Y_t − Y_z), ΔK(t) = K_b(t) − K_b(t_start), integrated with a
    /// cubic Hermite interpolant built from its exact values and derivatives at
    /// both ends of each sub-step, solved implicitly (a 2×2 system): global
    /// error O(h⁴), against an independent fine RK4 reference 2.6e-7, 1.6e-8,
    /// 1.0e-9, 6.3e-11 at h = 2.5, 1.25, 0.625, 0.3125 ms for a drift 50×
    /// faster than docs/scenarios.md#the-degrading-specimen. Over the docs/scenarios.md#the-degrading-specimen drift itself (6.55 → 3.86 Hz,
    /// 8-32 s) at 0.2 ms the specimen force differs from finer runs by
    /// ≤ 5e-11 of its peak, which is accumulated rounding (tests in
    /// `tests/degrading.rs`).
    ///
    /// Steps are cut into sub-steps of at most [`Plant::max_internal_step`]
    /// and at the kinks of K_b(t).
    ///
    /// A Bouc–Wen or energy-degrading specimen adds the force of its internal
    /// state (see [`crate::BoucWen`], [`crate::EnergyDamage`]) to the exact
    /// linear part as a cubic Hermite input, and integrates the state with the
    /// two-point Hermite quadrature, solved by fixed-point iteration; sub-steps
    /// are cut where u̇ or z changes sign (the kinks of the Bouc–Wen law).
    /// Global error O(h⁴) (`tests/bouc_wen.rs`, `tests/damage.rs`).
    ///
    /// h = 0 only sets the time; a non-finite `t`
    /// or `h`, or h < 0, does nothing and reports [`Events::INVALID_STEP`].
    pub fn step(&mut self, t: f64, h: f64, valve_command: f64, external_force: f64) -> StepReport {
        let mut rep = StepReport::default();
        if !(t.is_finite() && h.is_finite() && h >= 0.0) {
            rep.events.insert(Events::INVALID_STEP);
            return rep;
        }
        let v = self.saturate(valve_command, &mut rep);
        let f = match self.cfg.specimen {
            Specimen::External if !external_force.is_finite() => {
                rep.events.insert(Events::NON_FINITE_INPUT);
                0.0
            }
            Specimen::External => external_force,
            _ => 0.0,
        };
        if h > 0.0 {
            self.integrate(t, h, v, f, &mut rep);
        }
        self.time = t + h;
        if self.beyond_stroke {
            rep.events.insert(Events::BEYOND_STROKE);
        }
        rep
    }

    /// Why the specimen's law failed ([`StepReport::unconverged`]): the law,
    /// its parameters (named as the FMU variables) and where.
    pub fn divergence(&self, u: &Unconverged) -> String {
        match self.cfg.specimen {
            Specimen::BoucWen { m_b, k_b, c_b, law } => format!(
                "{} (specimen M_b = {m_b} kg, K_b = {k_b} N/m, C_b = {c_b} N.s/m)",
                law.divergence(u.time, u.piece, "the specimen (bouc_wen_*)")
            ),
            Specimen::EnergyDegrading { m_b, k_b, c_b, damage } => format!(
                "the energy-degrading specimen (M_b = {m_b} kg, K_b = {k_b} N/m, C_b = {c_b} N.s/m, \
                 damage_energy_ref = {} J, damage_max = {}) did not converge at t = {} s within the work allowed for \
                 one step (last piece tried {:e} s): \
                 its dissipated energy grows too fast for the step; use a larger damage_energy_ref or a smaller \
                 communication step",
                damage.energy_ref, damage.damage_max, u.time, u.piece
            ),
            _ => format!("the specimen did not converge at t = {} s", u.time),
        }
    }

    /// `Err` naming the first state that is not a finite number (the
    /// parameters or the inputs drove the model out of range).
    pub fn check_finite(&self) -> Result<(), String> {
        // One pass without a branch per state; the message out of line.
        if self.x.iter().fold(self.element.e.is_finite(), |all, x| all & x.is_finite()) {
            return Ok(());
        }
        self.divergence_of_state()
    }

    /// The error of [`Plant::check_finite`], never built on a step that succeeds.
    #[cold]
    #[inline(never)]
    fn divergence_of_state(&self) -> Result<(), String> {
        const NAMES: [&str; crate::model::N] = [
            "valve flow state q_v",
            "valve flow rate dq_v/dt",
            "cylinder pressure P_m",
            "table displacement Y_t",
            "table velocity dY_t/dt",
            "coupling deflection Y_p - Y_t",
            "coupling rate",
            "specimen deflection Y_t - Y_z",
            "specimen deflection rate",
        ];
        if let Some(i) = (0..crate::model::N).find(|&i| !self.x[i].is_finite()) {
            return Err(format!("the plant's {} is {}: the model diverged", NAMES[i], self.x[i]));
        }
        if !self.element.e.is_finite() {
            return Err(format!("the specimen's internal state is {}: the model diverged", self.element.e));
        }
        Ok(())
    }

    /// Outputs at the current time. `external_force` is the value of the
    /// `specimen_force_external` input now; with [`Specimen::External`] it is
    /// D, and the table acceleration depends on it directly (feedthrough).
    pub fn outputs(&self, external_force: f64) -> Outputs {
        let p = &self.cfg.params;
        let x = &self.x;
        let s = &self.cfg.specimen;
        let n_t = p.c_j * x[V_J] + p.k_j * x[E_J];
        let k_b = s.stiffness_at(self.time);
        let e = self.element.e;
        let d = match *s {
            Specimen::None => 0.0,
            Specimen::External => external_force,
            Specimen::BoucWen { law, .. } => s.damping() * x[V_B] + k_b * x[E_B] + (1.0 - law.alpha) * k_b * e,
            Specimen::EnergyDegrading { .. } => s.damping() * x[V_B] + k_b * (1.0 - self.damage()) * x[E_B],
            _ => s.damping() * x[V_B] + k_b * x[E_B],
        };
        let (stiffness, hysteresis, energy, damage) = match *s {
            Specimen::BoucWen { k_b, law, .. } => {
                (law.tangent_stiffness(k_b, x[E_B], x[V_B], e), law.z(x[E_B], e), 0.0, 0.0)
            }
            Specimen::EnergyDegrading { k_b, .. } => {
                let dmg = self.damage();
                (k_b * (1.0 - dmg), 0.0, e, dmg)
            }
            _ => (k_b, 0.0, 0.0, 0.0),
        };
        let a_t = (n_t - d) / p.m_t;
        let (y_z, v_z) = if s.has_states() { (x[Y_T] - x[E_B], x[V_T] - x[V_B]) } else { (0.0, 0.0) };
        Outputs {
            table_displacement: x[Y_T],
            table_velocity: x[V_T],
            table_acceleration: a_t,
            table_acceleration_sensor: self.cfg.sensor.measure(self.time, a_t),
            piston_displacement: x[Y_T] + x[E_J],
            piston_velocity: x[V_T] + x[V_J],
            cylinder_pressure: x[P_M],
            specimen_force: d,
            specimen_force_sensor: self.cfg.load_cell.measure(self.time, d, self.cfg.sensor.noise_sample_period),
            specimen_displacement: y_z,
            specimen_velocity: v_z,
            specimen_stiffness: stiffness,
            specimen_hysteresis: hysteresis,
            specimen_dissipated_energy: energy,
            specimen_damage: damage,
            coupling_force: n_t,
            valve_flow: x[Q_V] - p.c_al * x[P_M],
        }
    }

    /// The damage d(E) of an energy-degrading specimen (0 for the others):
    /// the value the integrator carries, else from E.
    fn damage(&self) -> f64 {
        match (self.cfg.specimen, self.element.damage) {
            (Specimen::EnergyDegrading { .. }, Some([d, _])) => d,
            (Specimen::EnergyDegrading { damage, .. }, None) => damage.damage(self.element.e).0,
            _ => 0.0,
        }
    }

    /// Clamps the command to the amplifier range and reports it.
    fn saturate(&self, v: f64, rep: &mut StepReport) -> f64 {
        let vmax = self.cfg.limits.valve_command_max;
        let v = if v.is_nan() {
            rep.events.insert(Events::NON_FINITE_INPUT);
            0.0
        } else {
            if v.is_infinite() {
                rep.events.insert(Events::NON_FINITE_INPUT);
            }
            if v.abs() > vmax {
                rep.events.insert(Events::VALVE_SATURATED);
            }
            v.clamp(-vmax, vmax)
        };
        rep.valve_command_applied = v;
        v
    }

    /// Cuts \[t, t+h\] at the kinks of K_b(t) and into sub-steps ≤ max_step.
    fn integrate(&mut self, t: f64, h: f64, v: f64, f: f64, rep: &mut StepReport) {
        let end = t + h;
        let mut cuts = [end; 3];
        let mut n_cuts = 0;
        if let Some(kinks) = self.cfg.specimen.kinks() {
            for k in kinks {
                if k > t + KINK_EPS && k < end - KINK_EPS {
                    cuts[n_cuts] = k;
                    n_cuts += 1;
                }
            }
        }
        if n_cuts == 0 {
            // h itself, not (t + h) − t, which jitters in its last bits with t.
            return self.integrate_segment(t, h, v, f, false, rep);
        }
        let mut a = t;
        for &b in &cuts[..=n_cuts] {
            self.integrate_segment(a, b - a, v, f, true, rep);
            if rep.unconverged.is_some() {
                return;
            }
            a = b;
        }
    }

    /// Equal sub-steps over \[a, a + len\], checking the stroke after each.
    /// `cut`: the segment is a piece of a step cut at a kink of K_b(t), whose
    /// length says nothing of the master's steps: it takes the fixed-step path
    /// and leaves the last step as it was, so a fixed-step master's steps
    /// around a kink stay on the fixed-step path (no allocation, bit for bit
    /// as before).
    fn integrate_segment(&mut self, a: f64, len: f64, v: f64, f: f64, cut: bool, rep: &mut StepReport) {
        // The 1e-9 keeps h = 5 × 0.2 ms (computed as 0.0010000000000000002)
        // at 5 sub-steps instead of 6.
        let n = if len <= self.max_step { 1.0 } else { ((len / self.max_step) - 1e-9).ceil().max(1.0) };
        let hs = len / n;
        let n = n as u64;
        let model = self.model.get_or_insert_with(|| LinearModel::new(&self.cfg.params, &self.cfg.specimen));
        let stroke = self.cfg.limits.stroke_max;
        let law = self.cfg.specimen.law();
        let varying = !cut && self.last_step.is_some_and(|last| last != hs);
        if !cut {
            self.last_step = Some(hs);
        }
        for i in 0..n {
            let ta = a + i as f64 * hs;
            let s = SubStepOf { h: hs, v, f, ta, varying };
            let done = substep::substep(
                model,
                &mut self.cache,
                &self.cfg.specimen,
                law.as_ref(),
                &mut self.x,
                &mut self.element,
                s,
            );
            if let Err(u) = done {
                rep.unconverged = Some(Unconverged { time: ta + u.at, piece: u.piece });
                return;
            }
            let y_p = self.x[Y_T] + self.x[E_J];
            let beyond = y_p.abs() > stroke;
            if beyond && !self.beyond_stroke && rep.stroke_crossing.is_none() {
                rep.events.insert(Events::STROKE_CROSSED);
                rep.stroke_crossing = Some(StrokeCrossing { time: ta + hs, piston_displacement: y_p });
            }
            self.beyond_stroke = beyond;
        }
    }
}
