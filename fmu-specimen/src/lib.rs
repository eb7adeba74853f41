//! Specimen.fmu: a multi-storey shear building behind the generic FMI 2.0
//! shell. The physics is [`table_physics::ShearBuilding`]; this file maps the
//! variable table onto it.
//!
//! Wiring with ShakingTable.fmu (`specimen_model = external`): its
//! `table_displacement`, `table_velocity`, `table_acceleration` → the inputs
//! of the same names; `base_force` → its `specimen_force_external`.
//! `base_force` depends directly on the table's displacement and velocity
//! (not on its acceleration), so this closes no algebraic loop.

pub mod variables;

use fmi2_shell::model_description::read_fields;
use fmi2_shell::{Log, Model, StepTime, Values};
use serde::{Deserialize, Serialize};
use table_physics::{BaseMotion, BoucWen, Building, ShearBuilding, Storey};
use variables::*;

/// One doStep may cover at most this many internal steps, so a huge step
/// is refused instead of hanging the master (as the plant does).
const MAX_SUBSTEPS_PER_STEP: f64 = 1e8;

/// The specimen FMU's model: the building and its fixed-base frequencies.
#[derive(Clone, Serialize, Deserialize)]
pub struct Specimen {
    building: ShearBuilding,
    modes: [f64; MAX_STOREYS],
}

/// The building the parameters describe.
pub fn config(v: &Values) -> Result<Building, String> {
    let n = v.i(STOREYS);
    if !(1..=MAX_STOREYS as i32).contains(&n) {
        return Err(format!("storeys = {n} must be in 1..={MAX_STOREYS}"));
    }
    let bouc_wen = match v.i(STOREY_MODEL) {
        STOREY_LINEAR => false,
        STOREY_BOUC_WEN => true,
        other => return Err(format!("storey_model = {other} is not a known storey model")),
    };
    let mut s = DEFAULTS;
    read_fields(&ROWS, &mut s, |vr| v.r(vr));
    let storeys = s.storeys[..n as usize]
        .iter()
        .zip(s.yield_drift)
        .map(|(storey, yield_displacement)| Storey {
            hysteresis: bouc_wen.then_some(BoucWen { yield_displacement, ..s.bouc_wen }),
            ..*storey
        })
        .collect();
    Ok(Building { storeys })
}

/// The table's motion now, from the inputs.
fn base(v: &Values) -> BaseMotion {
    BaseMotion {
        displacement: v.r(TABLE_DISPLACEMENT),
        velocity: v.r(TABLE_VELOCITY),
        acceleration: v.r(TABLE_ACCELERATION),
    }
}

impl Model for Specimen {
    fn info() -> &'static fmi2_shell::model_description::ModelInfo {
        &INFO
    }

    fn new(values: &Values) -> Result<Self, String> {
        let cfg = config(values)?;
        // The building has no time-dependent behaviour; its clock only dates messages.
        let building = ShearBuilding::new(&cfg, 0.0, base(values))?;
        let mut modes = [0.0; MAX_STOREYS];
        for (m, f) in modes.iter_mut().zip(cfg.mode_frequencies()) {
            *m = f;
        }
        Ok(Specimen { building, modes })
    }

    fn calculate(&mut self, v: &mut Values) {
        let o = self.building.outputs(base(v));
        v.set_r(BASE_FORCE, o.base_force);
        for k in 0..MAX_STOREYS {
            let vr = k as u32;
            v.set_r(STOREY_DRIFT + vr, o.storey_drift[k]);
            v.set_r(STOREY_FORCE + vr, o.storey_force[k]);
            v.set_r(FLOOR_DISPLACEMENT + vr, o.floor_displacement[k]);
            v.set_r(FLOOR_ACCELERATION + vr, o.floor_acceleration[k]);
            v.set_r(STOREY_HYSTERESIS + vr, o.storey_hysteresis[k]);
            v.set_r(MODE_FREQUENCY + vr, self.modes[k]);
        }
    }

    fn do_step(&mut self, at: StepTime, h: f64, v: &Values, _log: &mut dyn Log) -> Result<(), String> {
        let substeps = h / table_physics::BUILDING_MAX_INTERNAL_STEP;
        if substeps > MAX_SUBSTEPS_PER_STEP {
            return Err(format!(
                "communicationStepSize = {h} s spans {substeps:.3e} internal steps of {} s; at most {MAX_SUBSTEPS_PER_STEP:e} per step",
                table_physics::BUILDING_MAX_INTERNAL_STEP
            ));
        }
        self.building.step(at.absolute(), h, base(v))
    }

    fn restored(&mut self, v: &Values) -> Result<(), String> {
        let cfg = config(v)?;
        cfg.validate()?;
        if *self.building.config() != cfg {
            return Err("its building was built from other parameters than the ones it holds".into());
        }
        self.building.check_state()
    }
}

#[cfg(not(feature = "fmi3"))]
fmi2_shell::export_fmu!(Specimen);
#[cfg(feature = "fmi3")]
fmi3_shell::export_fmu3!(Specimen);
