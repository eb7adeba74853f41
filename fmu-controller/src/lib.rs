//! DobController.fmu: the controller of Iwasaki et al. (2005) behind the generic
//! FMI 2.0 shell. This file maps the variable table onto [`dob_control`] and runs
//! the controller's sample clock.
//!
//! # Timing
//! Sample k is at t_k = t_start + k·Ts. At a communication point that is a
//! sample instant, the outputs are computed from the inputs set there (direct
//! feedthrough). `fmi2DoStep(t, h)` commits every sample instant in [t, t+h),
//! so after it the controller has produced its output for every sample instant
//! in (t, t+h]. A sample instant inside the step (h > Ts) uses the inputs last
//! set, held. Between sample instants the outputs hold the last sample's value,
//! as a digital controller's output does.

pub mod variables;

use dob_control::signal::{self, SignalParams};
use dob_control::{CompensatorKind, CompensatorParams, Controller, ControllerParams, DobParams, Inputs, Outputs};
use fmi2_shell::{Log, Model, Values};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use variables::*;

/// A communication point within this fraction of Ts of a sample instant is that instant.
const SAMPLE_TOL: f64 = 1e-6;
/// One doStep may cover at most this many samples (about 5.6 h at 0.2 ms), so a
/// huge step is refused instead of hanging the master.
const MAX_SAMPLES_PER_STEP: f64 = 1e8;

#[derive(Clone, Serialize, Deserialize)]
pub struct DobController {
    ctrl: Controller,
    ts: f64,
    start_time: f64,
    /// Index of the next sample to commit.
    k_next: u64,
    /// The current time (last communication point).
    time: f64,
    /// Outputs of the last committed sample, held between sample instants.
    held: Outputs,
    /// The built-in reference, generated once; shared by saved FMU states.
    builtin: Option<Arc<Vec<f64>>>,
}

/// The controller parameters the variables describe; `Err` for an unknown
/// `compensator` value.
pub fn params(v: &Values) -> Result<ControllerParams, String> {
    Ok(ControllerParams {
        k_ad: v.r(K_AD),
        k_ta: v.r(K_TA),
        k_pr: v.r(K_PR),
        f_p: v.r(F_P),
        f_tv: v.r(F_TV),
        f_ta: v.r(F_TA),
        f_pr: v.r(F_PR),
        tau_int: v.r(TAU_INT),
        k1: v.r(K1),
        k2: v.r(K2),
        c: v.r(C),
        b: v.r(B),
        a_i: v.r(A_I),
        v_i: v.r(V_I),
        ts: v.r(TS),
        dob: DobParams {
            omega_l: v.r(OMEGA_L),
            omega_a: v.r(OMEGA_A),
            omega_b: v.r(OMEGA_B),
            a_a: v.r(DOB_A_A),
            m_a: v.r(DOB_M_A),
            m_t: v.r(DOB_M_T),
            c_af: v.r(DOB_C_AF),
            k_sv: v.r(DOB_K_SV),
            omega_sv: v.r(DOB_OMEGA_SV),
            zeta_sv: v.r(DOB_ZETA_SV),
            k_a: v.r(DOB_K_A),
            c_al: v.r(DOB_C_AL),
        },
        compensator: compensator_params(v)?,
    })
}

fn compensator_params(v: &Values) -> Result<CompensatorParams, String> {
    Ok(CompensatorParams {
        kind: CompensatorKind::from_value(v.i(COMPENSATOR))?,
        c_j: v.r(DOB_C_J),
        k_j: v.r(DOB_K_J),
        // The variable's range (0..=10) is checked by the shell on set.
        delay_samples: v.i(COMPENSATOR_DELAY_SAMPLES).max(0) as u32,
        load_cell_q_f1: v.r(LOAD_CELL_Q_F1),
        load_cell_q_f2: v.r(LOAD_CELL_Q_F2),
        corrected_q_f: v.r(DOB_CORRECTED_Q_F),
        corrected_piston_pole_hz: v.r(DOB_CORRECTED_PISTON_POLE),
    })
}

/// The built-in signal's parameters the variables describe.
pub fn signal_params(v: &Values) -> SignalParams {
    SignalParams {
        seed: v.i(REFERENCE_SEED),
        rms: v.r(REFERENCE_RMS),
        duration: v.r(REFERENCE_DURATION),
        f_low: v.r(REFERENCE_F_LOW),
        f1: v.r(REFERENCE_F1),
        f2: v.r(REFERENCE_F2),
        f_high: v.r(REFERENCE_F_HIGH),
        ramp: v.r(REFERENCE_RAMP),
        ts: v.r(TS),
    }
}

impl DobController {
    fn inputs(&self, v: &Values, k: u64) -> Inputs {
        let a_ref = match &self.builtin {
            Some(sig) => sig.get(k as usize).copied().unwrap_or(0.0),
            None => v.r(ACCELERATION_REFERENCE),
        };
        Inputs {
            acceleration_reference: a_ref,
            piston_displacement: v.r(PISTON_DISPLACEMENT),
            table_acceleration: v.r(TABLE_ACCELERATION),
            cylinder_pressure: v.r(CYLINDER_PRESSURE),
            specimen_force_measured: v.r(SPECIMEN_FORCE_MEASURED),
        }
    }

    /// Sample position of `t`, in sample periods from the start.
    fn samples_at(&self, t: f64) -> f64 {
        (t - self.start_time) / self.ts
    }

    fn at_sample_instant(&self) -> bool {
        (self.samples_at(self.time) - self.k_next as f64).abs() < SAMPLE_TOL
    }
}

fn write(v: &mut Values, o: &Outputs, a_ref: f64) {
    v.set_r(VALVE_COMMAND, o.valve_command);
    v.set_r(DISPLACEMENT_REFERENCE, o.displacement_reference);
    v.set_r(DISTURBANCE_ESTIMATE, o.disturbance_estimate);
    v.set_r(DOB_COMMAND, o.dob_command);
    v.set_r(FEEDBACK_COMMAND, o.feedback_command);
    v.set_r(ACCELERATION_REFERENCE_USED, a_ref);
}

impl Model for DobController {
    fn info() -> &'static fmi2_shell::model_description::ModelInfo {
        &INFO
    }

    fn new(v: &Values, start_time: f64) -> Result<Self, String> {
        let p = params(v)?;
        let ctrl = Controller::new(&p)?;
        let builtin = match v.i(REFERENCE_SOURCE) {
            SOURCE_BUILTIN => Some(Arc::new(signal::generate(&signal_params(v))?)),
            SOURCE_EXTERNAL => None,
            other => return Err(format!("reference_source = {other} is not a known source")),
        };
        let mut c = DobController {
            ctrl,
            ts: p.ts,
            start_time,
            k_next: 0,
            time: start_time,
            held: Outputs::default(),
            builtin,
        };
        c.held = c.ctrl.output(&c.inputs(v, 0), v.b(DOB_ENABLED));
        Ok(c)
    }

    fn calculate(&mut self, v: &mut Values) {
        if self.at_sample_instant() {
            let u = self.inputs(v, self.k_next);
            let o = self.ctrl.output(&u, v.b(DOB_ENABLED));
            write(v, &o, u.acceleration_reference);
        } else {
            let a_ref = self.builtin.as_ref().map_or(v.r(ACCELERATION_REFERENCE_USED), |s| {
                s.get(self.k_next.saturating_sub(1) as usize).copied().unwrap_or(0.0)
            });
            write(v, &self.held, a_ref);
        }
    }

    fn do_step(&mut self, t: f64, h: f64, v: &Values, _log: &mut dyn Log) -> Result<(), String> {
        let end = t + h;
        // Samples k with t_k < end (less a tolerance) are committed in this
        // step: k < ceil(x) is k < x for an integer k, so no ceil is needed.
        let x = self.samples_at(end) - SAMPLE_TOL;
        if x - self.k_next as f64 > MAX_SAMPLES_PER_STEP {
            return Err(format!(
                "communicationStepSize = {h} s spans {:.3e} controller samples of Ts = {} s; at most {MAX_SAMPLES_PER_STEP:e} per step",
                x.ceil() - self.k_next as f64,
                self.ts
            ));
        }
        let dob = v.b(DOB_ENABLED);
        while (self.k_next as f64) < x {
            let u = self.inputs(v, self.k_next);
            // `step` is `output` then `advance` with one evaluation (bit for bit the same).
            self.held = self.ctrl.step(&u, dob);
            self.k_next += 1;
        }
        self.time = end;
        Ok(())
    }

    fn tune(&mut self, vr: u32, _v: &Values) -> Result<(), String> {
        match vr {
            DOB_ENABLED => Ok(()),
            _ => Err("only dob_enabled is tunable".into()),
        }
    }
}

fmi2_shell::export_fmu!(DobController);
