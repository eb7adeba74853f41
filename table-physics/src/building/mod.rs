//! A multi-storey shear building on the table: the specimen of
//! `Specimen.fmu`, driven by the table's motion, pushing back on it.
//!
//! # Equations
//!
//! Floor i = 1..N has mass m_i and absolute displacement x_i; storey i joins
//! floor i−1 (floor 0 is the table, x_0 = Y_t) to floor i. With the drift
//! δ_i = x_i − x_{i−1}, the storey shear is
//!
//! ```text
//! V_i = k_i δ_i + c_i δ̇_i                                  (linear storey)
//! V_i = α k_i δ_i + (1 − α) k_i u_y,i z_i + c_i δ̇_i        (Bouc–Wen storey, see BoucWen)
//! m_i ẍ_i = V_{i+1} − V_i            (V_{N+1} = 0)
//! D = −V_1                           (force on the table, positive opposing its motion)
//! ```
//!
//! One storey with (m, k, c) = (M_b, K_b, C_b) is the plant's specimen of
//! eqs (6)-(7): D = C_b (Ẏ_t − Ẏ_z) + K_b (Y_t − Y_z).
//!
//! # Numerics
//!
//! The building is integrated in coordinates relative to the table,
//! u_i = x_i − Y_t, where the table enters only as the inertial load
//! −m_i Ÿ_t. Over a communication step from t_k the table's motion is
//! taken as the quadratic that matches the inputs at t_k,
//! Y_t(t_k + τ) = Y_k + Ẏ_k τ + Ÿ_k τ²/2 (held acceleration); the absolute
//! state is re-anchored on the inputs at every communication point, so
//! floors do not drift from the table. For this motion the linear building
//! is integrated exactly (matrix exponential). Bouc–Wen storeys add their
//! hysteretic force like the plant's Bouc–Wen specimen (see
//! [`crate::element`]): fourth order, cut at the sign changes of each
//! storey's δ̇ and z. The outputs (drifts, forces, D) use the inputs at
//! the communication point itself, so D depends directly on the table's
//! displacement and velocity.

use crate::discretise::canonical;
use crate::element::{self, ElementState};
use crate::params::{finite, positive};
use serde::{Deserialize, Serialize};
use step::{BuildingModel, BuildingSystem, StepCache};

pub use config::{Building, Storey, STOREY_6_6HZ};

mod config;
mod disc;
mod short;
mod step;
mod varying;

/// Largest number of storeys.
pub const MAX_STOREYS: usize = 10;

/// The table's motion at a communication point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BaseMotion {
    /// Y_t \[m\].
    pub displacement: f64,
    /// Ẏ_t \[m/s\].
    pub velocity: f64,
    /// Ÿ_t \[m/s²\].
    pub acceleration: f64,
}

/// What the building outputs; storeys beyond N are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildingOutputs {
    /// D = −V_1 \[N\]: base force on the table, positive opposing its motion.
    pub base_force: f64,
    /// δ_i = x_i − x_{i−1} \[m\].
    pub storey_drift: [f64; MAX_STOREYS],
    /// V_i \[N\]: storey shear (positive when the storey pulls its floor back).
    pub storey_force: [f64; MAX_STOREYS],
    /// z_i of Bouc–Wen storeys \[-\].
    pub storey_hysteresis: [f64; MAX_STOREYS],
    /// x_i \[m\]: absolute floor displacement.
    pub floor_displacement: [f64; MAX_STOREYS],
    /// ẋ_i \[m/s\].
    pub floor_velocity: [f64; MAX_STOREYS],
    /// ẍ_i \[m/s²\]: absolute floor acceleration (what a floor accelerometer reads).
    pub floor_acceleration: [f64; MAX_STOREYS],
}

/// Most internal steps one `ShearBuilding::step` takes (a bound against a
/// corrupted internal step, e.g. from a restored FMU state).
pub const MAX_INTERNAL_STEPS_PER_CALL: f64 = 1e7;

/// Default largest internal step \[s\], as the plant's.
pub const BUILDING_MAX_INTERNAL_STEP: f64 = 2e-4;

/// The building and its state: absolute floor displacements and velocities,
/// and the hysteretic state of each storey. `Clone` and serde for FMU state
/// (the discretisation cache is rebuilt on demand).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShearBuilding {
    cfg: Building,
    x: [f64; MAX_STOREYS],
    xd: [f64; MAX_STOREYS],
    el: [ElementState; MAX_STOREYS],
    time: f64,
    max_step: f64,
    /// The last internal sub-step: one whose canonical length differs takes
    /// the path for varying steps (`varying.rs`). State, so that a restored
    /// building takes the same path, bit for bit.
    #[serde(default)]
    last_step: Option<f64>,
    #[serde(skip)]
    model: Option<BuildingModel>,
    #[serde(skip)]
    cache: StepCache,
}

impl ShearBuilding {
    /// The building at rest relative to the table (floors at its
    /// displacement, moving with its velocity, z = 0) at time `t0`.
    pub fn new(cfg: &Building, t0: f64, base: BaseMotion) -> Result<ShearBuilding, String> {
        cfg.validate()?;
        finite("start_time", t0, "s")?;
        let model = BuildingModel::new(cfg)?;
        let mut b = ShearBuilding {
            cfg: cfg.clone(),
            x: [0.0; MAX_STOREYS],
            xd: [0.0; MAX_STOREYS],
            el: [ElementState::default(); MAX_STOREYS],
            time: t0,
            max_step: BUILDING_MAX_INTERNAL_STEP,
            last_step: None,
            model: Some(model),
            cache: StepCache::default(),
        };
        b.reset(t0, base);
        Ok(b)
    }

    /// Back to rest relative to the table at time `t0`.
    pub fn reset(&mut self, t0: f64, base: BaseMotion) {
        let n = self.cfg.storeys.len();
        for i in 0..MAX_STOREYS {
            (self.x[i], self.xd[i]) = if i < n { (base.displacement, base.velocity) } else { (0.0, 0.0) };
        }
        self.el = [ElementState::default(); MAX_STOREYS];
        self.time = t0;
        self.last_step = None;
    }

    /// The configuration.
    pub fn config(&self) -> &Building {
        &self.cfg
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Largest internal step \[s\]; the linear building is exact for any, the
    /// Bouc–Wen storeys' accuracy depends on it.
    pub fn set_max_internal_step(&mut self, h: f64) -> Result<(), String> {
        positive("max_internal_step", h, "s")?;
        self.max_step = h;
        Ok(())
    }

    /// Advances from `t` to `t + h` under the table motion `base` given at
    /// `t` (extrapolated as a quadratic, see the module documentation).
    pub fn step(&mut self, t: f64, h: f64, base: BaseMotion) -> Result<(), String> {
        if !(t.is_finite() && h.is_finite() && h >= 0.0) {
            return Err(format!("step from t = {t} s by h = {h} s: both must be finite, h >= 0"));
        }
        for (name, v) in [
            ("table_displacement", base.displacement),
            ("table_velocity", base.velocity),
            ("table_acceleration", base.acceleration),
        ] {
            finite(name, v, "")?;
        }
        // A state restored from bytes (FMU state) has no model yet and may carry
        // any configuration and internal step: check them here, not by a panic
        // or an endless loop in `integrate`.
        if self.model.is_none() {
            self.cfg.validate()?;
            self.model = Some(BuildingModel::new(&self.cfg)?);
        }
        let subs = h / self.max_step;
        if !(self.max_step.is_finite() && self.max_step > 0.0 && subs <= MAX_INTERNAL_STEPS_PER_CALL) {
            return Err(format!(
                "step by h = {h} s with an internal step of {} s: {subs:e} internal steps, at most {MAX_INTERNAL_STEPS_PER_CALL:e}",
                self.max_step
            ));
        }
        if h > 0.0 {
            if let Err(u) = self.integrate(h, base) {
                return Err(self.divergence(t + u.at, u.piece));
            }
        }
        self.time = t + h;
        self.check_finite(t + h)
    }

    /// The message for a storey law that did not converge.
    fn divergence(&self, t: f64, piece: f64) -> String {
        let yields: Vec<String> = (self.cfg.storeys.iter().enumerate())
            .filter_map(|(i, s)| s.hysteresis.map(|l| format!("yield_drift_{} = {} m", i + 1, l.yield_displacement)))
            .collect();
        match self.cfg.storeys.iter().find_map(|s| s.hysteresis) {
            Some(law) => format!(
                "{} ({})",
                law.divergence(t, piece, "the storeys (bouc_wen_*, yield_drift_*)"),
                yields.join(", ")
            ),
            None => format!("the building did not converge at t = {t} s"),
        }
    }

    /// `Err` naming the first floor whose state is not a finite number.
    pub fn check_state(&self) -> Result<(), String> {
        self.check_finite(self.time)
    }

    fn check_finite(&self, t: f64) -> Result<(), String> {
        let n = self.cfg.storeys.len();
        for i in 0..n {
            for (what, x) in [("displacement", self.x[i]), ("velocity", self.xd[i]), ("hysteretic state", self.el[i].e)]
            {
                if !x.is_finite() {
                    return Err(format!("at t = {t} s the {what} of floor {} is {x}: the model diverged", i + 1));
                }
            }
        }
        Ok(())
    }

    /// Relative state over the step, then re-anchored absolute state.
    fn integrate(&mut self, h: f64, base: BaseMotion) -> Result<(), element::Unconverged> {
        let n = self.cfg.storeys.len();
        let model = self.model.get_or_insert_with(|| BuildingModel::new(&self.cfg).expect("validated in new"));
        let mut u = model.relative(&self.x, &self.xd, base.displacement, base.velocity);
        let subs = ((h / self.max_step) - 1e-9).ceil().max(1.0);
        let hs = h / subs;
        // Jitter of a few ulps (h as a difference of times) keeps the
        // canonical length, and with it the fixed-step path.
        let varying = self.last_step.is_some_and(|last| canonical(last) != canonical(hs));
        self.last_step = Some(hs);
        for k in 0..subs as u64 {
            let mut sys = BuildingSystem::new(model, &mut self.cache, hs, base.acceleration, varying);
            if model.hysteretic() {
                element::advance(&mut sys, &model.laws, &mut u, &mut self.el, hs)
                    .map_err(|e| element::Unconverged { at: k as f64 * hs + e.at, piece: e.piece })?;
            } else {
                u = sys.linear_step(&u);
            }
        }
        let (y, v) = (
            base.displacement + base.velocity * h + 0.5 * base.acceleration * h * h,
            base.velocity + base.acceleration * h,
        );
        for i in 0..n {
            self.x[i] = u[i] + y;
            self.xd[i] = u[MAX_STOREYS + i] + v;
        }
        Ok(())
    }

    /// Outputs at the current time, for the table motion `base` now.
    pub fn outputs(&self, base: BaseMotion) -> BuildingOutputs {
        let s = &self.cfg.storeys;
        let n = s.len();
        let mut o = BuildingOutputs::default();
        for (i, st) in s.iter().enumerate() {
            let (below, below_v) =
                if i == 0 { (base.displacement, base.velocity) } else { (self.x[i - 1], self.xd[i - 1]) };
            let (d, v) = (self.x[i] - below, self.xd[i] - below_v);
            let mut f = st.stiffness * d + st.damping * v;
            if let Some(law) = &st.hysteresis {
                f += (1.0 - law.alpha) * st.stiffness * self.el[i].e;
                o.storey_hysteresis[i] = law.z(d, self.el[i].e);
            }
            o.storey_drift[i] = d;
            o.storey_force[i] = f;
            o.floor_displacement[i] = self.x[i];
            o.floor_velocity[i] = self.xd[i];
        }
        for (i, st) in s.iter().enumerate() {
            let above = if i + 1 < n { o.storey_force[i + 1] } else { 0.0 };
            o.floor_acceleration[i] = (above - o.storey_force[i]) / st.mass;
        }
        o.base_force = -o.storey_force[0];
        o
    }
}
