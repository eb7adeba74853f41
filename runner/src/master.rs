//! The co-simulation master: two FMUs, five connections, a fixed
//! communication step h, and t = n·h at every point (never accumulated).
//!
//! Connections (plant → controller, and back):
//!   plant.piston_displacement       → controller.piston_displacement
//!   plant.table_acceleration_sensor → controller.table_acceleration
//!   plant.cylinder_pressure         → controller.cylinder_pressure
//!   plant.specimen_force_sensor     → controller.specimen_force_measured
//!   controller.valve_command        → plant.valve_command
//!
//! The load cell's reading is always connected; only `compensator = load_cell`
//! uses it, so the other compensators run exactly as without it.
//!
//! Gauss–Seidel (default): at t_n read the plant's outputs, set them on the
//! controller, read the controller's outputs (direct feedthrough: they already
//! reflect the inputs just set), set the valve command on the plant, then step
//! both. Zero delay, as the real digital controller samples and acts at t_k.
//!
//! Jacobi: at t_n read both FMUs' outputs as they stand (the controller's still
//! computed from the inputs of t_{n−1}), then set both sides' inputs, then step
//! both. The controller's command reaches the plant one sample late.
//!
//! With an external reference, the master sets `acceleration_reference` first at
//! every point: it is the test's input, known at t_n, not a coupling signal.
//!
//! Optionally a third FMU, the specimen (`Specimen.fmu`; the plant then has
//! `specimen_model = external`), with four more connections:
//!   plant.table_displacement  → specimen.table_displacement
//!   plant.table_velocity      → specimen.table_velocity
//!   plant.table_acceleration  → specimen.table_acceleration
//!   specimen.base_force       → plant.specimen_force_external
//! `base_force` depends only on the table's displacement and velocity, while
//! the plant's `table_acceleration`, `table_acceleration_sensor`,
//! `specimen_force` and `specimen_force_sensor` depend directly on
//! `specimen_force_external`. Gauss–Seidel
//! at t_n: plant outputs → specimen displacement, velocity → specimen
//! base_force → plant force; plant acceleration, sensors and force again →
//! specimen acceleration; then the controller as above; step plant,
//! controller, specimen. Jacobi: all three FMUs' outputs as they stand, then
//! every input, then step all three. The force is held over each step either
//! way (explicit coupling: a splitting error of order h).

use crate::fmu::{Fmu, Instance, Value};
use anyhow::{Context, Result};
use clap::ValueEnum;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MasterKind {
    GaussSeidel,
    Jacobi,
}

impl MasterKind {
    pub fn name(self) -> &'static str {
        match self {
            MasterKind::GaussSeidel => "gauss-seidel",
            MasterKind::Jacobi => "jacobi",
        }
    }
}

/// Plant outputs read at every point; the first four feed the controller.
pub const PLANT_OUTPUTS: [&str; 7] = [
    "piston_displacement",
    "table_acceleration_sensor",
    "cylinder_pressure",
    "specimen_force_sensor",
    "table_acceleration",
    "specimen_force",
    "table_displacement",
];
/// Extra plant output read when a specimen FMU is connected.
pub const PLANT_VELOCITY: &str = "table_velocity";
/// Specimen outputs read at every point; the first feeds the plant.
pub const SPECIMEN_OUTPUTS: [&str; 1] = ["base_force"];
/// Controller inputs, fed from `PLANT_OUTPUTS[0..4]` in this order.
pub const CONTROLLER_INPUTS: [&str; 4] =
    ["piston_displacement", "table_acceleration", "cylinder_pressure", "specimen_force_measured"];
/// Controller outputs read at every point; the first feeds the plant.
pub const CONTROLLER_OUTPUTS: [&str; 5] =
    ["valve_command", "displacement_reference", "disturbance_estimate", "dob_command", "acceleration_reference_used"];

/// What one run needs: the FMUs, the typed parameter values to set before
/// initialization, and the time grid.
pub struct Setup<'a> {
    pub plant: &'a Fmu,
    pub controller: &'a Fmu,
    pub plant_params: &'a [(u32, Value)],
    pub controller_params: &'a [(u32, Value)],
    /// A third FMU, the specimen, and its parameters; the plant must have
    /// `specimen_model = external`.
    pub specimen: Option<(&'a Fmu, &'a [(u32, Value)])>,
    /// Communication step, s.
    pub h: f64,
    /// Number of steps: the run ends at steps·h.
    pub steps: usize,
    pub kind: MasterKind,
    /// An external reference sampled every `.1` seconds (zero after its end);
    /// the master feeds it at each point from its nearest sample.
    pub reference: Option<(&'a [f64], f64)>,
    /// Print every FMI call to stderr.
    pub trace: bool,
    /// Distinguishes the instances of parallel runs in messages.
    pub label: &'a str,
}

/// One recorded signal.
pub struct Column {
    /// `plant.<variable>`, `controller.<variable>` or `specimen.<variable>`.
    pub name: String,
    pub values: Vec<f64>,
}

/// Every recorded signal at every communication point t_n = n·h, n = 0..=steps.
pub struct Recording {
    pub time: Vec<f64>,
    pub columns: Vec<Column>,
    /// Warnings the FMUs logged.
    pub warnings: Vec<String>,
    /// Wall time of the stepping loop.
    pub wall: Duration,
    /// What the FMUs report, after initialization, for the settings the run
    /// is named by ([`READ_BACK`]): ("plant.K_b", value), ...
    pub settings: Vec<(String, Value)>,
}

/// The settings read back from the FMUs after initialization: the run's name
/// and title are made from these, not from what the command line asked for.
pub const READ_BACK: [(&str, &str); 12] = [
    ("plant", "specimen_model"),
    ("plant", "M_b"),
    ("plant", "K_b"),
    ("plant", "C_b"),
    ("plant", "K_b_end"),
    ("plant", "degrading_mode"),
    ("plant", "degrading_t_start"),
    ("plant", "degrading_t_end"),
    ("controller", "dob_enabled"),
    ("controller", "A_I"),
    ("controller", "V_I"),
    ("controller", "B"),
];

fn read_back(plant: (&Fmu, &Instance), ctrl: (&Fmu, &Instance)) -> Result<Vec<(String, Value)>> {
    READ_BACK
        .iter()
        .map(|&(side, name)| {
            let (f, inst) = if side == "plant" { plant } else { ctrl };
            let like = f.start_value(name)?;
            Ok((format!("{side}.{name}"), inst.get(f.vr(name)?, like)?))
        })
        .collect()
}

impl Recording {
    /// The column called `name` (e.g. "plant.table_acceleration").
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().find(|c| c.name == name).map(|c| c.values.as_slice())
    }
}

fn start(fmu: &Fmu, name: &str, params: &[(u32, Value)], stop: f64, trace: bool) -> Result<Instance> {
    let inst = fmu.instantiate(name, trace)?;
    inst.setup_experiment(0.0, stop)?;
    for &(vr, v) in params {
        let var = fmu.description.modelVariables.iter().find(|x| x.valueReference == vr).map(|x| x.name.as_str());
        inst.set(vr, v).with_context(|| format!("setting {}.{} = {v}", fmu.model_identifier, var.unwrap_or("?")))?;
    }
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode()?;
    Ok(inst)
}

/// Runs the co-simulation. `progress` is told how many steps were done, in chunks.
pub fn simulate(s: &Setup, progress: &dyn Fn(u64)) -> Result<Recording> {
    let stop = s.steps as f64 * s.h;
    let plant = start(s.plant, &format!("plant[{}]", s.label), s.plant_params, stop, s.trace)?;
    let ctrl = start(s.controller, &format!("controller[{}]", s.label), s.controller_params, stop, s.trace)?;
    let spec = match s.specimen {
        Some((f, params)) => Some(start(f, &format!("specimen[{}]", s.label), params, stop, s.trace)?),
        None => None,
    };
    let settings = read_back((s.plant, &plant), (s.controller, &ctrl))?;

    // Value references once, buffers once: the loop below allocates nothing.
    let mut plant_names: Vec<&str> = PLANT_OUTPUTS.to_vec();
    if spec.is_some() {
        plant_names.push(PLANT_VELOCITY); // index 7, after table_displacement (6)
    }
    let n_p = plant_names.len();
    let p_out = s.plant.vrs(&plant_names)?;
    let p_in = [s.plant.vr("valve_command")?];
    let c_in = s.controller.vrs(&CONTROLLER_INPUTS)?;
    let c_ref = [s.controller.vr("acceleration_reference")?];
    let c_out = s.controller.vrs(&CONTROLLER_OUTPUTS)?;
    let mut y_p = [0.0; PLANT_OUTPUTS.len() + 1];
    let mut y_c = [0.0; CONTROLLER_OUTPUTS.len()];
    let mut y_s = [0.0; SPECIMEN_OUTPUTS.len()];
    // The specimen's connections, when there is one (else unused).
    let (s_pos, s_acc, s_out, p_force, p_sensor, p_acc_force) = match s.specimen {
        Some((f, _)) => (
            f.vrs(&["table_displacement", "table_velocity"])?,
            [f.vr("table_acceleration")?],
            f.vrs(&SPECIMEN_OUTPUTS)?,
            [s.plant.vr("specimen_force_external")?],
            [s.plant.vr("table_acceleration_sensor")?],
            s.plant.vrs(&["specimen_force_sensor", "table_acceleration", "specimen_force"])?,
        ),
        None => (vec![], [0], vec![], [0], [0], vec![]),
    };
    // y_p holds PLANT_OUTPUTS in order: [1] sensor, [3] load cell, [4] acceleration,
    // [5] force, [6] displacement, [7] velocity; the specimen's inputs are [6..8] and [4].
    debug_assert_eq!(&PLANT_OUTPUTS[1], &"table_acceleration_sensor");
    debug_assert_eq!(
        &PLANT_OUTPUTS[3..7],
        &["specimen_force_sensor", "table_acceleration", "specimen_force", "table_displacement"]
    );

    let rows = s.steps + 1;
    let mut time = Vec::with_capacity(rows);
    let mut columns: Vec<Column> = plant_names
        .iter()
        .map(|n| format!("plant.{n}"))
        .chain(CONTROLLER_OUTPUTS.iter().map(|n| format!("controller.{n}")))
        .chain(SPECIMEN_OUTPUTS.iter().filter(|_| spec.is_some()).map(|n| format!("specimen.{n}")))
        .map(|name| Column { name, values: Vec::with_capacity(rows) })
        .collect();
    let n_s = if spec.is_some() { y_s.len() } else { 0 };

    const CHUNK: usize = 4096;
    let began = Instant::now();
    for n in 0..=s.steps {
        let t = n as f64 * s.h;
        if let Some((r, ts)) = s.reference {
            let a = r.get((t / ts).round() as usize).copied().unwrap_or(0.0);
            ctrl.set_real(&c_ref, &[a])?;
        }
        match (s.kind, &spec) {
            (MasterKind::GaussSeidel, None) => {
                plant.get_real(&p_out, &mut y_p[..n_p])?;
                ctrl.set_real(&c_in, &y_p[..4])?;
                ctrl.get_real(&c_out, &mut y_c)?;
                plant.set_real(&p_in, &y_c[..1])?;
            }
            (MasterKind::Jacobi, None) => {
                plant.get_real(&p_out, &mut y_p[..n_p])?;
                ctrl.get_real(&c_out, &mut y_c)?;
                ctrl.set_real(&c_in, &y_p[..4])?;
                plant.set_real(&p_in, &y_c[..1])?;
            }
            (MasterKind::GaussSeidel, Some(sp)) => {
                plant.get_real(&p_out, &mut y_p[..n_p])?;
                sp.set_real(&s_pos, &y_p[6..8])?;
                sp.get_real(&s_out, &mut y_s)?;
                plant.set_real(&p_force, &y_s[..1])?;
                // These depend directly on the force just set.
                plant.get_real(&p_sensor, &mut y_p[1..2])?;
                plant.get_real(&p_acc_force, &mut y_p[3..6])?;
                sp.set_real(&s_acc, &y_p[4..5])?;
                ctrl.set_real(&c_in, &y_p[..4])?;
                ctrl.get_real(&c_out, &mut y_c)?;
                plant.set_real(&p_in, &y_c[..1])?;
            }
            (MasterKind::Jacobi, Some(sp)) => {
                plant.get_real(&p_out, &mut y_p[..n_p])?;
                ctrl.get_real(&c_out, &mut y_c)?;
                sp.get_real(&s_out, &mut y_s)?;
                sp.set_real(&s_pos, &y_p[6..8])?;
                sp.set_real(&s_acc, &y_p[4..5])?;
                plant.set_real(&p_force, &y_s[..1])?;
                ctrl.set_real(&c_in, &y_p[..4])?;
                plant.set_real(&p_in, &y_c[..1])?;
            }
        }
        time.push(t);
        for (c, &v) in columns.iter_mut().zip(y_p[..n_p].iter().chain(y_c.iter()).chain(y_s[..n_s].iter())) {
            c.values.push(v);
        }
        if n < s.steps {
            plant.do_step(t, s.h).with_context(|| format!("step {n} of {}", s.steps))?;
            ctrl.do_step(t, s.h).with_context(|| format!("step {n} of {}", s.steps))?;
            if let Some(sp) = &spec {
                sp.do_step(t, s.h).with_context(|| format!("specimen, step {n} of {}", s.steps))?;
            }
        }
        if n % CHUNK == CHUNK - 1 {
            progress(CHUNK as u64);
        }
    }
    progress((rows % CHUNK) as u64);
    let wall = began.elapsed();
    plant.terminate()?;
    ctrl.terminate()?;
    if let Some(sp) = &spec {
        sp.terminate()?;
    }
    let warnings =
        plant.warnings().into_iter().chain(ctrl.warnings()).chain(spec.iter().flat_map(|sp| sp.warnings())).collect();
    Ok(Recording { time, columns, warnings, wall, settings })
}
