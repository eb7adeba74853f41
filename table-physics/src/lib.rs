//! Plant model of the uni-axial electro-hydraulic shaking table of
//! Iwasaki, Ito, Kawafuku, Hirai, Dozono and Kurosaki, "Disturbance
//! observer-based practical control of shaking tables with nonlinear
//! specimen", IFAC 2005 (equations in docs/model.md#plant,
//! read as docs/paper-reading.md says). This crate knows nothing of FMI.
//!
//! # Equations (SI units)
//!
//! With the valve command V_e \[V\] held over each step:
//!
//! | eq | |
//! |---|---|
//! | (1) servo valve | q̈_v + 2ζ_sv ω_sv q̇_v + ω_sv² q_v = K_sv ω_sv² V_e, Q_m = q_v − C_al P_m |
//! | (2) cylinder | Q_m = A_a Ẏ_p + K_a Ṗ_m |
//! | (3) piston | M_a Ÿ_p = A_a P_m − N_t − C_af Ẏ_p |
//! | (4) coupling | N_t = C_j (Ẏ_p − Ẏ_t) + K_j (Y_p − Y_t) |
//! | (5) table | M_t Ÿ_t = N_t − D |
//! | (6) specimen | M_b Ÿ_z = D |
//! | (7) reaction | D = C_b (Ẏ_t − Ẏ_z) + K_b (Y_t − Y_z) |
//!
//! D is the force of the specimen on the table, positive opposing its motion.
//! The specimen is one of [`Specimen`]: none (D = 0), linear, degrading
//! (K_b(t) = M_b (2π f_n(t))² with f_n drifting linearly), degrading with
//! dissipated energy ([`EnergyDamage`]), hysteretic ([`BoucWen`]), or an
//! external force input. Parameters: [`TABLE1`], [`SPECIMEN_3_9HZ`],
//! [`SPECIMEN_6_6HZ`], [`SPECIMEN_13_2HZ`], [`DEGRADING_SCENARIO`],
//! [`BOUC_WEN_DEFAULT`], [`ENERGY_DAMAGE_DEFAULT`].
//!
//! [`ShearBuilding`] is a specimen of its own: N storeys (linear or
//! Bouc–Wen) driven by the table's motion, whose base force is the D of an
//! external specimen (`Specimen.fmu`).
//!
//! # Numerics
//!
//! For a held V_e the model is linear time-invariant, so [`Plant::step`]
//! advances it with the exact discretisation Φ = e^{Ah}, Γ = ∫₀ʰ e^{Aτ}dτ B,
//! computed once per step size (a few are cached) from a balanced augmented
//! matrix. A step then costs one 9×9 matrix-vector product; the result does
//! not depend on how the time axis is cut into steps. The stiffness change of
//! a degrading specimen is an extra force integrated to fourth order (see
//! [`Plant::step`]); so are the hysteretic force of a Bouc–Wen specimen and
//! the damage of an energy-degrading one, whose extra states are advanced by
//! a fourth-order Hermite scheme that stops at the kinks of the Bouc–Wen law
//! (`element/`). [`BoucWenSpring`] is that scheme alone, under a
//! prescribed deformation.
//!
//! # Limits and sensor
//!
//! The valve amplifier saturates at ±[`Limits::valve_command_max`] and the
//! crossing of [`Limits::stroke_max`] is reported in the [`StepReport`]
//! (there is no end-stop physics). The accelerometer output adds optional
//! noise and drift ([`Accelerometer`]) to the true acceleration.
//!
//! # Example
//!
//! ```
//! use table_physics::{Plant, PlantConfig, SPECIMEN_6_6HZ};
//! let cfg = PlantConfig { specimen: SPECIMEN_6_6HZ.into(), ..Default::default() };
//! let mut plant = Plant::new(&cfg, 0.0).unwrap();
//! let mut t = 0.0;
//! for _ in 0..100 {
//!     let report = plant.step(t, 2e-4, 0.1, 0.0);
//!     assert!(report.events.is_empty());
//!     t += 2e-4;
//! }
//! assert!(plant.outputs(0.0).table_velocity > 0.0);
//! ```

mod building;
mod cache;
mod discretise;
mod element;
mod hermite_series;
mod linalg;
pub mod model;
mod param_error;
mod params;
mod plant;
mod report;
mod sensor;
mod specimen;
mod taylor;
mod varying;

pub use building::{
    BaseMotion, Building, BuildingOutputs, ShearBuilding, Storey, BUILDING_MAX_INTERNAL_STEP, MAX_STOREYS, STOREY_6_6HZ,
};
pub use element::bouc_wen::{BoucWen, BOUC_WEN_DEFAULT};
pub use element::damage::{EnergyDamage, ENERGY_DAMAGE_DEFAULT};
pub use element::BoucWenSpring;
pub use model::{
    coupling_mode, modes, oil_column_mode, oil_column_stiffness, rigid_oil_column_frequency, steady_piston_velocity,
    two_mass_frequencies, LinearModel, Mode,
};
pub use param_error::{ParamError, Requirement, MAX_MAGNITUDE};
pub use params::{Limits, PlantParams, LIMITS_DEFAULT, TABLE1};
pub use plant::{Plant, PlantConfig, DEFAULT_MAX_INTERNAL_STEP};
pub use report::{Events, Outputs, StepReport, StrokeCrossing, Unconverged};
pub use sensor::{standard_normal, Accelerometer, LoadCell, ACCELEROMETER_DEFAULT, LOAD_CELL_DEFAULT};
pub use specimen::{
    specimen_frequency, specimen_stiffness, LinearSpecimen, Specimen, DEGRADING_SCENARIO, SPECIMEN_13_2HZ,
    SPECIMEN_3_9HZ, SPECIMEN_6_6HZ,
};
