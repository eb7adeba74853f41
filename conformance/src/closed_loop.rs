//! The closed loop of the two FMUs, coupled Gauss–Seidel at a fixed
//! communication step, with the runner's connections: at each point t_n the
//! plant's sensor outputs (the load cell's too) go to the controller, the controller's valve command (direct feedthrough at a sample
//! instant) goes to the plant, then both step to t_n + h. t_n = n·h.

use crate::{Fmu, Instance, OK, WARNING};

/// The communication step of every closed-loop test: the controller's Ts.
pub const H: f64 = 2e-4;

/// Plant output → controller input, by name: the connections of the runner's
/// table (`runner::coupling`, read from `ssp/ThreeFmu/SystemStructure.ssd`).
pub fn sensors() -> Vec<(&'static str, &'static str)> {
    runner::coupling::sensors().unwrap_or_else(|e| panic!("{e}"))
}

/// Controller output → plant input: the valve command.
pub fn command() -> (&'static str, &'static str) {
    runner::coupling::command().unwrap_or_else(|e| panic!("{e}"))
}

/// Parameters of one closed-loop run, set in initialization mode.
#[derive(Clone, Debug)]
pub struct Variant {
    /// Plant: specimen_model (2 = linear) and K_b.
    pub specimen_model: i32,
    pub k_b: f64,
    /// Controller: seed of the built-in reference.
    pub reference_seed: i32,
    /// Controller: duration of the built-in reference (short keeps init cheap).
    pub reference_duration: f64,
    /// Controller: reference ramp (must be < duration / 2).
    pub reference_ramp: f64,
    /// Controller: take the reference from the master ([`crate::input_signal`])
    /// instead of the built-in signal.
    pub external_reference: bool,
}

impl Variant {
    /// The k-th of a family of distinct runs.
    pub fn nth(k: u32) -> Variant {
        Variant {
            specimen_model: 2,
            k_b: 3.47e5 + 1.0e5 * k as f64,
            reference_seed: 1 + k as i32,
            reference_duration: 5.0,
            reference_ramp: 0.2,
            external_reference: false,
        }
    }

    /// The long-run setup: degrading specimen (its stiffness kinks at 8 s and
    /// 32 s), reference from the master so that it never ends.
    pub fn long_run() -> Variant {
        Variant { specimen_model: 3, external_reference: true, ..Variant::nth(0) }
    }
}

pub struct ClosedLoop {
    pub plant: Instance,
    pub ctrl: Instance,
    sensors_out: Vec<u32>,
    sensors_in: Vec<u32>,
    valve_out: u32,
    valve_in: u32,
    reference_in: Option<u32>,
    /// Steps taken.
    pub n: u64,
    /// A running hash of every output at every communication point.
    pub trace: u64,
}

fn mix(h: u64, x: u64) -> u64 {
    // FNV-1a over the 8 bytes of x.
    let mut h = h;
    for b in x.to_le_bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

impl ClosedLoop {
    pub fn new(name: &str, v: &Variant) -> ClosedLoop {
        let (p, c) = (Fmu::plant(), Fmu::controller());
        let mut plant = Instance::new(p, &format!("{name}-plant"));
        let mut ctrl = Instance::new(c, &format!("{name}-ctrl"));
        plant.init_with(None, |i| {
            assert_eq!(i.set_integer(p.vr("specimen_model"), v.specimen_model), OK, "{}", i.last());
            assert_eq!(i.set_real(p.vr("K_b"), v.k_b), OK, "{}", i.last());
        });
        ctrl.init_with(None, |i| {
            if v.external_reference {
                assert_eq!(i.set_integer(c.vr("reference_source"), 1), OK, "{}", i.last());
            }
            assert_eq!(i.set_integer(c.vr("reference_seed"), v.reference_seed), OK, "{}", i.last());
            assert_eq!(i.set_real(c.vr("reference_duration"), v.reference_duration), OK, "{}", i.last());
            assert_eq!(i.set_real(c.vr("reference_ramp"), v.reference_ramp), OK, "{}", i.last());
        });
        let (sensors, (valve_out, valve_in)) = (sensors(), command());
        ClosedLoop {
            sensors_out: sensors.iter().map(|(o, _)| p.vr(o)).collect(),
            sensors_in: sensors.iter().map(|(_, i)| c.vr(i)).collect(),
            valve_out: c.vr(valve_out),
            valve_in: p.vr(valve_in),
            reference_in: v.external_reference.then(|| c.vr("acceleration_reference")),
            plant,
            ctrl,
            n: 0,
            trace: 0xcbf2_9ce4_8422_2325,
        }
    }

    /// One communication step.
    pub fn step(&mut self) {
        let t = self.n as f64 * H;
        let (s, y) = self.plant.get_reals(&self.sensors_out);
        assert_eq!(s, OK, "plant fmi2GetReal at t = {t}: {}", self.plant.last());
        assert_eq!(
            self.ctrl.set_reals(&self.sensors_in, &y),
            OK,
            "controller fmi2SetReal at t = {t}: {}",
            self.ctrl.last()
        );
        if let Some(vr) = self.reference_in {
            let a = crate::input_signal("acceleration_reference", t);
            assert_eq!(self.ctrl.set_real(vr, a), OK, "controller fmi2SetReal at t = {t}: {}", self.ctrl.last());
        }
        let (s, u) = self.ctrl.get_real(self.valve_out);
        assert_eq!(s, OK, "controller fmi2GetReal at t = {t}: {}", self.ctrl.last());
        assert_eq!(self.plant.set_real(self.valve_in, u), OK, "plant fmi2SetReal at t = {t}: {}", self.plant.last());
        for x in y.iter().chain([&u]) {
            self.trace = mix(self.trace, x.to_bits());
        }
        let s = self.plant.do_step(t, H);
        assert!(s <= WARNING, "plant fmi2DoStep at t = {t}: {s} {}", self.plant.last());
        let s = self.ctrl.do_step(t, H);
        assert!(s <= WARNING, "controller fmi2DoStep at t = {t}: {s} {}", self.ctrl.last());
        self.n += 1;
        self.plant.time = self.n as f64 * H;
        self.ctrl.time = self.n as f64 * H;
    }

    pub fn run(&mut self, steps: u64) {
        for _ in 0..steps {
            self.step();
        }
    }

    /// Every Real of both FMUs now, as bits, and the trace.
    pub fn signature(&self) -> (Vec<u64>, Vec<u64>, u64) {
        (self.plant.real_bits(), self.ctrl.real_bits(), self.trace)
    }
}
