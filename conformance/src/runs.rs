//! The standard runs shared by the tests: the communication step, the inputs
//! each FMU gets, the controller's quick parameters, and a fresh driven run.

use crate::{is_real, status_name, Fmu, Instance, Status, OK, WARNING};
use fmi_rs::model_description::fmi2::Causality;

/// Communication step of the single-FMU runs: the controller's Ts.
pub const H: f64 = 2e-4;

/// The table motion driving Specimen.fmu in the single-FMU runs: one
/// displacement signal Y(t) = A (sin ω₁t + 0.3 sin ω₂t), 2 mm at 2.3 Hz plus a
/// component at 8.51 Hz (across the default storey's 6.6 Hz), and its exact
/// first and second derivatives, so the three inputs describe one motion.
/// Returns (displacement, velocity, acceleration).
pub fn table_motion(t: f64) -> (f64, f64, f64) {
    use std::f64::consts::TAU;
    const A: f64 = 2e-3;
    let (w1, w2) = (TAU * 2.3, TAU * 2.3 * 3.7);
    let y = A * ((w1 * t).sin() + 0.3 * (w2 * t).sin());
    let v = A * (w1 * (w1 * t).cos() + 0.3 * w2 * (w2 * t).cos());
    let a = -A * (w1 * w1 * (w1 * t).sin() + 0.3 * w2 * w2 * (w2 * t).sin());
    (y, v, a)
}

/// The value of input `name` of FMU `model_identifier` at time `t`: the table
/// motion of [`table_motion`] for Specimen.fmu, [`input_signal`] otherwise.
pub fn input_value(model_identifier: &str, name: &str, t: f64) -> f64 {
    if model_identifier == "Specimen" {
        let (y, v, a) = table_motion(t);
        match name {
            "table_displacement" => return y,
            "table_velocity" => return v,
            "table_acceleration" => return a,
            _ => {}
        }
    }
    input_signal(name, t)
}

/// A deterministic value for input `name` at time `t` (a master-side signal of
/// the size the input has in the closed loop).
pub fn input_signal(name: &str, t: f64) -> f64 {
    use std::f64::consts::TAU;
    let (amp, f) = match name {
        "valve_command" => (0.4, 3.1),
        "specimen_force_external" => (50.0, 5.3),
        "acceleration_reference" => (1.0, 4.7),
        "piston_displacement" => (2e-3, 2.3),
        "table_acceleration" => (1.5, 6.1),
        "cylinder_pressure" => (2e5, 1.7),
        "specimen_force_measured" => (5e3, 3.9),
        _ => (1.0, 1.0),
    };
    amp * ((TAU * f * t).sin() + 0.3 * (TAU * 3.7 * f * t + 0.5).sin())
}

impl Instance {
    /// Parameters that keep the controller's initialization cheap: a 1 s built-in
    /// reference (5000 samples) instead of 40 s. Nothing for the plant.
    pub fn set_quick_params(&self) -> Status {
        if self.fmu.model_identifier != "DobController" {
            return OK;
        }
        let vrs = [self.fmu.vr("reference_duration"), self.fmu.vr("reference_ramp")];
        self.set_reals(&vrs, &[1.0, 0.1])
    }

    /// setupExperiment (no stop time) → enter → quick parameters → exit.
    pub fn init_quick(&mut self) {
        self.init_with(None, |i| assert_eq!(i.set_quick_params(), OK, "{}", i.last()));
    }

    /// The inputs at the current communication point, from [`input_value`].
    pub fn set_inputs(&self) -> Status {
        let (vrs, xs): (Vec<u32>, Vec<f64>) = self
            .fmu
            .variables()
            .filter(|v| v.causality == Causality::Input && is_real(v))
            .map(|v| (v.valueReference, input_value(self.fmu.model_identifier, &v.name, self.time)))
            .unzip();
        self.set_reals(&vrs, &xs)
    }

    /// `steps` steps of H with the inputs of [`input_signal`] set before each;
    /// returns every Real variable's value after the last, as bits.
    pub fn drive(&mut self, steps: u64) -> Vec<u64> {
        let n0 = (self.time / H).round() as u64;
        for n in n0..n0 + steps {
            self.time = n as f64 * H;
            assert_eq!(self.set_inputs(), OK, "fmi2SetReal at t = {}: {}", self.time, self.last());
            let s = self.do_step(self.time, H);
            assert!(s <= WARNING, "fmi2DoStep at t = {}: {} {}", self.time, status_name(s), self.last());
        }
        self.time = (n0 + steps) as f64 * H;
        self.real_bits()
    }
}

/// The result of a fresh instance, quick-initialized and driven `steps` steps.
pub fn fresh_run(fmu: &'static Fmu, steps: u64) -> Vec<u64> {
    let mut i = Instance::new(fmu, "fresh");
    i.init_quick();
    i.drive(steps)
}

/// An initialized instance of `fmu` started at `start`, with `reals` and
/// `ints` (by name) set in initialization mode.
pub fn started(fmu: &'static Fmu, name: &str, start: f64, reals: &[(&str, f64)], ints: &[(&str, i32)]) -> Instance {
    let mut i = Instance::new(fmu, name);
    assert_eq!(i.setup_experiment(None, start, None), OK, "{}", i.last());
    assert_eq!(i.enter_initialization_mode(), OK, "{}", i.last());
    for &(n, x) in ints {
        assert_eq!(i.set_integer(fmu.vr(n), x), OK, "{n} = {x}: {}", i.last());
    }
    for &(n, x) in reals {
        assert_eq!(i.set_real(fmu.vr(n), x), OK, "{n} = {x}: {}", i.last());
    }
    assert_eq!(i.exit_initialization_mode(), OK, "{}", i.last());
    i.time = start;
    i
}
