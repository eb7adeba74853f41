//! The three-FMU system (Specimen + ShakingTable with `specimen_model =
//! external` + DobController) against the two-FMU system with the plant's
//! built-in linear specimen, each run by a Gauss–Seidel master through the
//! fmi-rs importer, as any master loads the packaged FMUs.
//!
//! The two differ only by the coupling across the FMU boundary, which is
//! explicit: the plant holds the specimen's base force over each step,
//! where the built-in specimen's force varies within it (and the specimen
//! sees the table move as the quadratic of its inputs at the step's start).
//! That is a one-step splitting error: O(h), so halving the communication
//! step must halve the difference.

use fmi_rs::fmi2::types::fmi2Status;
use fmi_rs::fmi2::{CS, FMU2};
use packaging::import::{unpack, Unpacked};
use std::sync::Arc;

fn ok(s: fmi2Status) {
    assert_eq!(s as i32, fmi2Status::Ok as i32);
}

/// Runs `t_end` s of the built-in test signal (4 s, 1 s ramps), stepping by `h`.
const T_END: f64 = 4.0;

struct Fmu {
    u: &'static Unpacked,
    f: Arc<FMU2<CS>>,
}

impl Fmu {
    fn new(id: &str, name: &str, ints: &[(&str, i32)], reals: &[(&str, f64)]) -> Fmu {
        let u = unpack(id).unwrap();
        let (f, _log) = u.instantiate(name).unwrap();
        ok(f.setupExperiment(None, 0.0, Some(T_END)));
        ok(f.enterInitializationMode());
        for (n, x) in ints {
            ok(f.setInteger(&[u.vr(n)], &[*x]));
        }
        for (n, x) in reals {
            ok(f.setReal(&[u.vr(n)], &[*x]));
        }
        ok(f.exitInitializationMode());
        Fmu { u, f }
    }
    fn get(&self, name: &str) -> f64 {
        let mut y = [0.0];
        ok(self.f.getReal(&[self.u.vr(name)], &mut y));
        y[0]
    }
    fn set(&self, name: &str, x: f64) {
        ok(self.f.setReal(&[self.u.vr(name)], &[x]));
    }
    fn step(&self, t: f64, h: f64) {
        ok(self.f.doStep(t, h, 1));
    }
}

fn controller(name: &str) -> Fmu {
    Fmu::new("DobController", name, &[], &[("reference_duration", T_END), ("reference_ramp", 1.0)])
}

/// plant → controller → plant at time t (Gauss–Seidel, zero delay).
fn close_loop(plant: &Fmu, ctrl: &Fmu) {
    ctrl.set("piston_displacement", plant.get("piston_displacement"));
    ctrl.set("table_acceleration", plant.get("table_acceleration_sensor"));
    ctrl.set("cylinder_pressure", plant.get("cylinder_pressure"));
    plant.set("valve_command", ctrl.get("valve_command"));
}

/// (table acceleration, specimen force) every 0.2 ms.
type Trace = Vec<(f64, f64)>;

/// specimen_model = linear (2) with the default M_b, K_b, C_b: 590, 1e6, 48.71.
const LINEAR: i32 = 2;
/// specimen_model = bouc_wen (4) with the default bouc_wen_* parameters.
const BOUC_WEN: i32 = 4;

fn two_fmu(h: f64, model: i32) -> Trace {
    let plant = Fmu::new("ShakingTable", "plant2", &[("specimen_model", model)], &[]);
    let ctrl = controller("ctrl2");
    run(h, |t| {
        close_loop(&plant, &ctrl);
        let y = (plant.get("table_acceleration"), plant.get("specimen_force"));
        plant.step(t, h);
        ctrl.step(t, h);
        y
    })
}

/// `storey_model` is 1 (linear) or 2 (bouc_wen); the specimen's defaults
/// are one storey of 590 kg, 1e6 N/m, 48.71 N s/m, and the plant's Bouc–Wen
/// defaults (yield_drift_1 = bouc_wen_yield_displacement = 2 mm, …).
fn three_fmu(h: f64, storey_model: i32) -> Trace {
    // specimen_model = external (5).
    let plant = Fmu::new("ShakingTable", "plant3", &[("specimen_model", 5)], &[]);
    let spec = Fmu::new("Specimen", "specimen", &[("storeys", 1), ("storey_model", storey_model)], &[]);
    let ctrl = controller("ctrl3");
    run(h, |t| {
        spec.set("table_displacement", plant.get("table_displacement"));
        spec.set("table_velocity", plant.get("table_velocity"));
        plant.set("specimen_force_external", spec.get("base_force"));
        // Read after the force is set: the plant's acceleration feeds through from it.
        spec.set("table_acceleration", plant.get("table_acceleration"));
        close_loop(&plant, &ctrl);
        let y = (plant.get("table_acceleration"), plant.get("specimen_force"));
        plant.step(t, h);
        spec.step(t, h);
        ctrl.step(t, h);
        y
    })
}

/// Steps a master loop from 0 to T_END by h (t = n h), keeping every 0.2 ms sample.
fn run(h: f64, mut step: impl FnMut(f64) -> (f64, f64)) -> Trace {
    let n = (T_END / h).round() as usize;
    let every = (2e-4 / h).round() as usize;
    (0..n)
        .filter_map(|k| {
            let y = step(k as f64 * h);
            (k % every == 0).then_some(y)
        })
        .collect()
}

/// NRMSE of the table acceleration and max |ΔD| / max |D| of `b` against `a`.
fn compare(a: &Trace, b: &Trace) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let rms = |f: &dyn Fn(&(f64, f64)) -> f64| a.iter().map(|x| f(x).powi(2)).sum::<f64>().sqrt();
    let num = a.iter().zip(b).map(|(x, y)| (x.0 - y.0).powi(2)).sum::<f64>().sqrt();
    let peak = a.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
    let dd = a.iter().zip(b).map(|(x, y)| (x.1 - y.1).abs()).fold(0.0, f64::max);
    (num / rms(&|x| x.0), dd / peak)
}

#[test]
fn three_fmus_reproduce_the_built_in_linear_specimen() {
    let results: Vec<(f64, (f64, f64))> =
        [2e-4, 1e-4].iter().map(|&h| (h, compare(&two_fmu(h, LINEAR), &three_fmu(h, 1)))).collect();
    for (h, (nrmse, dd)) in &results {
        println!("h = {h:e} s: 3 FMUs vs 2 FMUs: table acceleration NRMSE {nrmse:.3e}, max |dD|/max |D| {dd:.3e}");
    }
    let (a, b) = (results[0].1, results[1].1);
    println!("  ratio at h/2: NRMSE {:.2}, dD {:.2}", a.0 / b.0, a.1 / b.1);
    // Holding D over a step delays it by h/2 on average, so the table's
    // acceleration is off by about (h/2) Ḋ / M_t: with D ≈ 3 kN at 6.6 Hz,
    // 1e-4 s × 41 1/s × 3 kN / 2700 kg ≈ 5e-3 m/s² against 1 m/s² RMS.
    // Measured at 0.2 ms over these 4 s: NRMSE 9.1e-3, max |ΔD|/max |D|
    // 5.9e-3 (over the whole 40 s test: 9.4e-3 and 1.0e-2); both halve at
    // 0.1 ms (ratios 2.00). The bounds leave a factor 2.
    assert!(a.0 < 2e-2, "NRMSE {}", a.0);
    assert!(a.1 < 1.2e-2, "dD {}", a.1);
    // First order in h: the difference halves with the step.
    assert!((1.7..2.3).contains(&(a.0 / b.0)), "NRMSE ratio {}", a.0 / b.0);
}

#[test]
fn a_bouc_wen_storey_reproduces_the_built_in_bouc_wen_specimen() {
    // The same comparison for the hysteretic specimen: the plant's built-in
    // bouc_wen against one Bouc–Wen storey in Specimen.fmu, two separate
    // integrations of the same law. Again first order in h.
    let results: Vec<(f64, (f64, f64))> =
        [2e-4, 1e-4].iter().map(|&h| (h, compare(&two_fmu(h, BOUC_WEN), &three_fmu(h, 2)))).collect();
    for (h, (nrmse, dd)) in &results {
        println!(
            "bouc_wen, h = {h:e} s: 3 FMUs vs 2 FMUs: table acceleration NRMSE {nrmse:.3e}, max |dD|/max |D| {dd:.3e}"
        );
    }
    let (a, b) = (results[0].1, results[1].1);
    println!("  ratio at h/2: NRMSE {:.2}, dD {:.2}", a.0 / b.0, a.1 / b.1);
    // Measured at 0.2 ms: NRMSE 1.4e-3, max |ΔD|/max |D| 2.6e-4 (smaller than
    // for the linear specimen: yielding caps D and its rate).
    assert!(a.0 < 3e-3 && a.1 < 1e-3, "{a:?}");
    assert!((1.7..2.3).contains(&(a.0 / b.0)), "NRMSE ratio {}", a.0 / b.0);
}
