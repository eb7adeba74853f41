//! ShakingTable.fmu: the plant of Iwasaki et al. (2005) behind the generic FMI
//! 2.0 shell. This file only maps the variable table onto [`table_physics`].

pub mod variables;

use fmi2_shell::model_description::{read_fields, variable_of_field};
use fmi2_shell::{cold, Log, Model, StepTime, Values};
use serde::{Deserialize, Serialize};
use table_physics::{Accelerometer, Events, LinearSpecimen, LoadCell, ParamError, Plant, PlantConfig, Specimen};
use variables::*;

/// One doStep may cover at most this many internal steps (about 5.6 h at
/// 0.2 ms), so a huge step is refused instead of hanging the master.
const MAX_SUBSTEPS_PER_STEP: f64 = 1e8;

/// The plant FMU's model: the physics and the time it has reached.
#[derive(Clone, Serialize, Deserialize)]
pub struct ShakingTable {
    plant: Plant,
    /// The calculated parameters, fixed once the model is built.
    specimen_frequency: f64,
    oil_column_frequency: f64,
    /// The valve command was saturated in the last step: warn once per episode.
    saturated: bool,
    /// Steps taken (the first step of an external specimen checks its input).
    steps: u64,
}

/// The Real parameters with a field, read into the physics' structs.
pub fn settings(v: &Values) -> Settings {
    let mut s = DEFAULTS;
    read_fields(&ROWS, &mut s, |vr| v.r(vr));
    s
}

/// The physics configuration the parameters describe.
pub fn config(v: &Values) -> Result<PlantConfig, String> {
    let s = settings(v);
    let LinearSpecimen { m_b, k_b, c_b } = s.specimen;
    let specimen = match v.i(SPECIMEN_MODEL) {
        SPECIMEN_NONE => Specimen::None,
        SPECIMEN_LINEAR => s.specimen.specimen(),
        SPECIMEN_DEGRADING if v.i(DEGRADING_MODE) == DEGRADING_ENERGY => {
            Specimen::EnergyDegrading { m_b, k_b, c_b, damage: s.damage }
        }
        SPECIMEN_DEGRADING => {
            // The start and end frequencies come from these; refuse them by
            // their own names, not as frequencies.
            for (name, x) in [("K_b", k_b), ("K_b_end", s.k_b_end), ("M_b", m_b)] {
                if !(x > 0.0) {
                    return Err(format!("{name} = {x} must be > 0 for the degrading specimen"));
                }
            }
            Specimen::degrading_from_stiffness(m_b, c_b, k_b, s.k_b_end, s.t_start, s.t_end)
        }
        SPECIMEN_BOUC_WEN => Specimen::BoucWen { m_b, k_b, c_b, law: s.bouc_wen },
        SPECIMEN_EXTERNAL => Specimen::External,
        other => return Err(format!("specimen_model = {other} is not a known specimen model")),
    };
    // The table's min of 0 keeps the seeds non-negative.
    let sensor = Accelerometer { seed: v.i(NOISE_SEED).max(0) as u64, ..s.sensor };
    let load_cell = LoadCell { seed: v.i(LOAD_CELL_SEED).max(0) as u64, ..s.load_cell };
    let cfg = PlantConfig { params: s.table, specimen, limits: s.limits, sensor, load_cell };
    cfg.validate().map_err(|e| fmu_message(&e))?;
    Ok(cfg)
}

/// A physics error in the FMU's words: every parameter it names is renamed to
/// the FMU variable whose row reads that field (so that "t_start = 8 s must be
/// < t_end = 1 s" names degrading_t_start and degrading_t_end).
pub fn fmu_message(e: &ParamError) -> String {
    let name = |field| match variable_of_field(&ROWS, field) {
        Some(variable) => variable.to_string(),
        // The degrading specimen's frequencies have no row: they come from K_b, K_b_end and M_b.
        None if field == "f_start" => "K_b (as the start frequency f_start)".into(),
        None if field == "f_end" => "K_b_end (as the end frequency f_end)".into(),
        None => field.to_string(),
    };
    e.message_with(&name)
}

impl Model for ShakingTable {
    fn info() -> &'static fmi2_shell::model_description::ModelInfo {
        &INFO
    }

    fn new(values: &Values) -> Result<Self, String> {
        let cfg = config(values)?;
        // Time 0 is the start: the degrading window and the accelerometer's
        // drift and noise run on the time since the start.
        // `config` has validated the parameters: what is left to refuse names no field.
        let plant = Plant::new(&cfg, 0.0)?;
        let specimen_frequency = match cfg.specimen {
            Specimen::Linear { m_b, k_b, .. }
            | Specimen::BoucWen { m_b, k_b, .. }
            | Specimen::EnergyDegrading { m_b, k_b, .. } => table_physics::specimen_frequency(m_b, k_b),
            Specimen::Degrading { f_start, .. } => f_start,
            Specimen::None | Specimen::External => 0.0,
        };
        let oil_column_frequency =
            table_physics::oil_column_mode(&cfg.params, &cfg.specimen).map_or(0.0, |m| m.frequency);
        Ok(ShakingTable { plant, specimen_frequency, oil_column_frequency, saturated: false, steps: 0 })
    }

    fn calculate(&mut self, v: &mut Values) {
        let o = self.plant.outputs(v.r(SPECIMEN_FORCE_EXTERNAL));
        v.set_r(TABLE_DISPLACEMENT, o.table_displacement);
        v.set_r(TABLE_VELOCITY, o.table_velocity);
        v.set_r(TABLE_ACCELERATION, o.table_acceleration);
        v.set_r(TABLE_ACCELERATION_SENSOR, o.table_acceleration_sensor);
        v.set_r(PISTON_DISPLACEMENT, o.piston_displacement);
        v.set_r(PISTON_VELOCITY, o.piston_velocity);
        v.set_r(CYLINDER_PRESSURE, o.cylinder_pressure);
        v.set_r(SPECIMEN_FORCE, o.specimen_force);
        v.set_r(SPECIMEN_FORCE_SENSOR, o.specimen_force_sensor);
        v.set_r(SPECIMEN_DISPLACEMENT, o.specimen_displacement);
        v.set_r(VALVE_FLOW, o.valve_flow);
        v.set_r(SPECIMEN_STIFFNESS, o.specimen_stiffness);
        v.set_r(SPECIMEN_HYSTERESIS, o.specimen_hysteresis);
        v.set_r(SPECIMEN_DISSIPATED_ENERGY, o.specimen_dissipated_energy);
        v.set_r(SPECIMEN_DAMAGE, o.specimen_damage);
        v.set_r(SPECIMEN_FREQUENCY, self.specimen_frequency);
        v.set_r(OIL_COLUMN_FREQUENCY, self.oil_column_frequency);
    }

    fn do_step(&mut self, at: StepTime, h: f64, v: &Values, log: &mut dyn Log) -> Result<(), String> {
        let t = at.absolute();
        if self.steps == 0
            && matches!(self.plant.config().specimen, Specimen::External)
            && !v.was_set_after_init(SPECIMEN_FORCE_EXTERNAL)
        {
            log.warning(&cold(|| {
                format!(
                    "t = {t} s: specimen_model = external, but specimen_force_external has not been set since \
                     initialization; the table runs with the force {} N held (connect the specimen's base force)",
                    v.r(SPECIMEN_FORCE_EXTERNAL)
                )
            }));
        }
        self.steps += 1;
        let substeps = h / self.plant.max_internal_step();
        if substeps > MAX_SUBSTEPS_PER_STEP {
            return Err(cold(|| {
                format!(
                    "communicationStepSize = {h} s spans {substeps:.3e} internal steps of {} s; at most {MAX_SUBSTEPS_PER_STEP:e} per step",
                    self.plant.max_internal_step()
                )
            }));
        }
        let command = v.r(VALVE_COMMAND);
        let report = self.plant.step(at.elapsed, h, command, v.r(SPECIMEN_FORCE_EXTERNAL));
        if let Some(u) = report.unconverged {
            let u = table_physics::Unconverged { time: at.start + u.time, ..u };
            return Err(cold(|| self.plant.divergence(&u)));
        }
        let saturated = report.events.contains(Events::VALVE_SATURATED);
        if saturated && !self.saturated {
            log.warning(&cold(|| {
                format!(
                    "t = {t} s: valve_command = {command} V exceeds valve_command_max = {} V; the servo amplifier saturates",
                    v.r(VALVE_COMMAND_MAX)
                )
            }));
        } else if !saturated && self.saturated {
            log.event(&cold(|| format!("t = {t} s: valve_command back within valve_command_max")));
        }
        self.saturated = saturated;
        if let Some(c) = report.stroke_crossing {
            log.warning(&cold(|| {
                format!(
                    "t = {} s: piston_displacement = {} m crossed stroke_max = {} m (no end stop is modelled)",
                    at.start + c.time,
                    c.piston_displacement,
                    v.r(STROKE_MAX)
                )
            }));
        }
        self.plant.check_finite().map_err(|e| {
            cold(|| {
                format!(
                    "t = {} s: {e} (inputs: valve_command = {command:e} V, specimen_force_external = {:e} N)",
                    t + h,
                    v.r(SPECIMEN_FORCE_EXTERNAL)
                )
            })
        })
    }

    fn restored(&mut self, v: &Values) -> Result<(), String> {
        let cfg = config(v)?;
        if *self.plant.config() != cfg {
            return Err("its plant was built from other parameters than the ones it holds".into());
        }
        self.plant.check_finite()
    }
}

#[cfg(not(feature = "fmi3"))]
fmi2_shell::export_fmu!(ShakingTable);
#[cfg(feature = "fmi3")]
fmi3_shell::export_fmu3!(ShakingTable);
