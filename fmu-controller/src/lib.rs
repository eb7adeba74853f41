//! DobController.fmu: the controller of Iwasaki et al. (2005) behind the generic
//! FMI 2.0 shell. This file maps the variable table onto [`dob_control`] and runs
//! the controller's sample clock.
//!
//! # Timing
//! Sample k is at t_k = startTime + k·Ts, counted by the integer k on the
//! time since the start (the exact sum of the step sizes, see
//! [`fmi2_shell::StepTime`]), so the sample clock does not depend on the
//! start time. At a communication point that is a
//! sample instant, the outputs are computed from the inputs set there (direct
//! feedthrough). `fmi2DoStep(t, h)` commits every sample instant in [t, t+h),
//! so after it the controller has produced its output for every sample instant
//! in (t, t+h]. A sample instant inside the step (h > Ts) uses the inputs last
//! set, held. Between sample instants the outputs hold the last sample's value,
//! as a digital controller's output does.

pub mod variables;

use dob_control::signal::{self, SignalParams};
use dob_control::{CompensatorKind, Controller, ControllerParams, Inputs, Outputs, Sample};
use fmi2_shell::model_description::read_fields;
use fmi2_shell::{cold, Log, Model, StepTime, Values};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex, Weak};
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
    /// Index of the next sample to commit.
    k_next: u64,
    /// The current time since the start (last communication point).
    elapsed: f64,
    /// Outputs of the last committed sample, held between sample instants.
    held: Outputs,
    /// The built-in reference, generated once and shared by the in-memory
    /// FMU states; a serialized state leaves it out (it is a function of the
    /// parameters, regenerated on restore).
    #[serde(skip)]
    builtin: Option<Arc<Vec<f64>>>,
    /// The sample `calculate` evaluated for a get, at sample index
    /// `pending_k` (`u64::MAX`: none); the step commits it if its inputs are
    /// still the same, instead of evaluating the sample again.
    #[serde(skip)]
    pending: Sample,
    #[serde(skip, default = "no_sample")]
    pending_k: u64,
}

fn no_sample() -> u64 {
    u64::MAX
}

/// The built-in references alive in this process, by their parameters, so
/// that instances and restored states with the same signal share one copy
/// (a signal is dropped with its last user).
static SIGNALS: Mutex<Vec<(SignalParams, Weak<Vec<f64>>)>> = Mutex::new(Vec::new());

/// The signal generated last, kept after its last user: a sweep frees one
/// run's instance and instantiates the next with the same signal, which would
/// otherwise be generated again (a fifth of a 40 s run's CPU). One signal, so
/// memory stays bounded however many instances come and go.
static LAST_SIGNAL: Mutex<Option<Arc<Vec<f64>>>> = Mutex::new(None);

fn builtin_signal(p: &SignalParams) -> Result<Arc<Vec<f64>>, String> {
    let mut cache = SIGNALS.lock().unwrap_or_else(|e| e.into_inner());
    cache.retain(|(_, w)| w.strong_count() > 0);
    if let Some(sig) = cache.iter().find(|(q, _)| q == p).and_then(|(_, w)| w.upgrade()) {
        return Ok(sig);
    }
    let sig = Arc::new(signal::generate(p)?);
    cache.push((*p, Arc::downgrade(&sig)));
    *LAST_SIGNAL.lock().unwrap_or_else(|e| e.into_inner()) = Some(sig.clone());
    Ok(sig)
}

/// The Real parameters with a field, read into dob-control's structs; the
/// signal's sample period is the controller's `Ts`.
pub fn settings(v: &Values) -> Settings {
    let mut s = DEFAULTS;
    read_fields(&ROWS, &mut s, |vr| v.r(vr));
    s.signal.ts = s.ctrl.ts;
    s
}

/// The controller parameters the variables describe; `Err` for an unknown
/// `compensator` value.
pub fn params(v: &Values) -> Result<ControllerParams, String> {
    let mut p = settings(v).ctrl;
    p.compensator.kind = CompensatorKind::from_value(v.i(COMPENSATOR))?;
    // The variable's range (0..=10) is checked by the shell on set.
    p.compensator.delay_samples = v.i(COMPENSATOR_DELAY_SAMPLES).max(0) as u32;
    Ok(p)
}

/// The built-in signal's parameters the variables describe.
pub fn signal_params(v: &Values) -> SignalParams {
    SignalParams { seed: v.i(REFERENCE_SEED), ..settings(v).signal }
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

    /// Sample position of `elapsed` (time since the start), in sample periods.
    fn samples_at(&self, elapsed: f64) -> f64 {
        elapsed / self.ts
    }

    fn at_sample_instant(&self) -> bool {
        (self.samples_at(self.elapsed) - self.k_next as f64).abs() < SAMPLE_TOL
    }

    /// The first non-finite filter state, as an error: a state that is not a
    /// number is never stepped on with fmi2OK.
    fn check_finite(&self, at: f64) -> Result<(), String> {
        if self.ctrl.states_finite() {
            return Ok(());
        }
        // The position only for the message.
        cold(|| {
            let states = self.ctrl.states();
            match states.iter().position(|x| !x.is_finite()) {
                None => Ok(()),
                Some(i) => Err(format!(
                    "at t = {at} s the controller state {i} of 18 ({}) is {}; the inputs or the parameters drive it out of range",
                    Controller::STATE_NAMES[i],
                    states[i]
                )),
            }
        })
    }
}

/// The built-in reference the parameters ask for, if any.
fn reference(v: &Values) -> Result<Option<Arc<Vec<f64>>>, String> {
    match v.i(REFERENCE_SOURCE) {
        SOURCE_BUILTIN => builtin_signal(&signal_params(v)).map(Some),
        SOURCE_EXTERNAL => Ok(None),
        other => Err(format!("reference_source = {other} is not a known source")),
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

    fn new(v: &Values) -> Result<Self, String> {
        let p = params(v)?;
        let ctrl = Controller::new(&p)?;
        let mut c = DobController {
            ctrl,
            ts: p.ts,
            k_next: 0,
            elapsed: 0.0,
            held: Outputs::default(),
            builtin: reference(v)?,
            pending: Sample::default(),
            pending_k: u64::MAX,
        };
        c.held = c.ctrl.output(&c.inputs(v, 0), v.b(DOB_ENABLED));
        Ok(c)
    }

    fn calculate(&mut self, v: &mut Values) {
        if self.at_sample_instant() {
            let u = self.inputs(v, self.k_next);
            self.ctrl.evaluate_into(&u, v.b(DOB_ENABLED), &mut self.pending);
            self.pending_k = self.k_next;
            write(v, self.pending.outputs(), u.acceleration_reference);
        } else {
            let a_ref = self.builtin.as_ref().map_or(v.r(ACCELERATION_REFERENCE_USED), |s| {
                s.get(self.k_next.saturating_sub(1) as usize).copied().unwrap_or(0.0)
            });
            write(v, &self.held, a_ref);
        }
    }

    fn do_step(&mut self, at: StepTime, h: f64, v: &Values, _log: &mut dyn Log) -> Result<(), String> {
        let end = at.elapsed + h;
        // Samples k with t_k < end (less a tolerance) are committed in this
        // step: k < ceil(x) is k < x for an integer k, so no ceil is needed.
        let x = self.samples_at(end) - SAMPLE_TOL;
        if x - self.k_next as f64 > MAX_SAMPLES_PER_STEP {
            return Err(cold(|| {
                format!(
                    "communicationStepSize = {h} s spans {:.3e} controller samples of Ts = {} s; at most {MAX_SAMPLES_PER_STEP:e} per step",
                    x.ceil() - self.k_next as f64,
                    self.ts
                )
            }));
        }
        let dob = v.b(DOB_ENABLED);
        while (self.k_next as f64) < x {
            let u = self.inputs(v, self.k_next);
            // `commit` of the kept sample and `step` give the same bits.
            self.held = if self.pending_k == self.k_next && self.pending.is_for(&u, dob) {
                self.ctrl.commit(&self.pending)
            } else {
                self.ctrl.step(&u, dob)
            };
            self.k_next += 1;
        }
        self.pending_k = u64::MAX;
        self.elapsed = end;
        self.check_finite(at.absolute() + h).map_err(|e| {
            cold(|| {
                let u = self.inputs(v, self.k_next);
                format!(
                    "{e} (inputs: acceleration_reference = {:e} m/s2, piston_displacement = {:e} m, \
                     table_acceleration = {:e} m/s2, cylinder_pressure = {:e} Pa)",
                    u.acceleration_reference, u.piston_displacement, u.table_acceleration, u.cylinder_pressure
                )
            })
        })
    }

    fn restored(&mut self, v: &Values) -> Result<(), String> {
        let p = params(v)?;
        p.validate()?;
        if *self.ctrl.params() != p {
            return Err("its controller was built from other parameters than the ones it holds".into());
        }
        if !(self.elapsed.is_finite() && self.elapsed >= 0.0)
            || self.k_next as f64 > self.samples_at(self.elapsed) + 1.0
        {
            return Err(format!(
                "its sample clock (sample {}, {} s since the start) is inconsistent",
                self.k_next, self.elapsed
            ));
        }
        self.check_finite(self.elapsed)?;
        self.builtin = reference(v)?;
        Ok(())
    }

    fn tune(&mut self, vr: u32, _v: &Values) -> Result<(), String> {
        match vr {
            DOB_ENABLED => Ok(()),
            _ => Err("only dob_enabled is tunable".into()),
        }
    }
}

#[cfg(not(feature = "fmi3"))]
fmi2_shell::export_fmu!(DobController);
#[cfg(feature = "fmi3")]
fmi3_shell::export_fmu3!(DobController);

#[cfg(test)]
mod tests {
    use super::*;

    /// A sweep's runs follow one another in a worker: the next instance of the
    /// same signal gets the one generated for the last, even after that
    /// instance's last user is gone; another signal replaces it.
    #[test]
    fn the_last_signal_outlives_its_instance() {
        let p = SignalParams { duration: 8.0, ..SignalParams::default() };
        let kept = |q: &SignalParams| {
            let cache = SIGNALS.lock().unwrap();
            cache.iter().find(|(c, _)| c == q).map_or(0, |(_, w)| w.strong_count())
        };
        let first = builtin_signal(&p).unwrap();
        drop(first);
        // Only the process's last signal holds it now; the next instance shares it.
        assert_eq!(kept(&p), 1, "the signal died with its instance");
        let again = builtin_signal(&p).unwrap();
        assert_eq!(kept(&p), 2);
        drop(again);
        let other = builtin_signal(&SignalParams { seed: 2, ..p }).unwrap();
        assert_eq!(kept(&p), 0, "a replaced signal without users stays alive");
        drop(other);
    }
}
