//! Every Real parameter of every specimen law, in ShakingTable.fmu and
//! Specimen.fmu, at its bounds and at extreme decades, driven open loop from
//! small to large amplitude, and in the closed loop: every step is either
//! OK with finite outputs, or an fmi2Error with a message. Never fmi2OK with
//! NaN (was: Bouc–Wen and energy damage returned NaN with fmi2OK).
//!
//! The short budget (CI) steps 0.05 s per amplitude; `SHAKETABLE_LONG=1`
//! steps 1 s per amplitude, and the closed loop 5 s, for every value.

use conformance::*;
use std::f64::consts::TAU;

const H: f64 = 2e-4;

fn long() -> bool {
    std::env::var("SHAKETABLE_LONG").is_ok_and(|v| v == "1")
}

/// The values a parameter is tried at: its bounds (where it has them), its
/// default, and decades far from it on both sides.
fn values(default: f64, bounds: Option<(f64, f64)>) -> Vec<f64> {
    let mut v = match bounds {
        Some((lo, hi)) => vec![lo, hi, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo)],
        None => vec![],
    };
    let d = if default == 0.0 { 1.0 } else { default.abs() };
    for k in [-12, -6, -3, -1, 1, 3, 6, 12] {
        v.push(d * 10f64.powi(k));
    }
    v.push(default);
    v
}

/// One case: an FMU instance with the law chosen by `ints` and `name = x`.
/// `None` when initialization refused it (asserting the refusal names it).
fn instance(fmu: &'static Fmu, ints: &[(&str, i32)], name: &str, x: f64) -> Option<Instance> {
    let mut i = Instance::new(fmu, "law");
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    for &(n, k) in ints {
        assert_eq!(i.set_integer(fmu.vr(n), k), OK, "{}", i.last());
    }
    let s = i.set_real(fmu.vr(name), x);
    let s = if s == OK { i.exit_initialization_mode() } else { s };
    if s == ERROR {
        assert!(
            i.last().contains(name) || i.last().contains("bouc_wen"),
            "{name} = {x}: refused unnamed: {}",
            i.last()
        );
        return None;
    }
    assert!(s <= WARNING, "{name} = {x}: {}", status_name(s));
    i.time = 0.0;
    Some(i)
}

/// Steps with inputs `u(t)`; true if it ended in a (named) error.
fn drive(i: &mut Instance, steps: usize, u: &dyn Fn(f64) -> Vec<(&'static str, f64)>, what: &str) -> bool {
    for _ in 0..steps {
        for (n, x) in u(i.time) {
            assert_eq!(i.set_real(i.fmu.vr(n), x), OK, "{what}: {}", i.last());
        }
        let s = i.step(H);
        let (sg, y) = i.get_reals(&i.fmu.output_vrs());
        if s == ERROR || sg == ERROR {
            assert!(!i.last().is_empty(), "{what}: an error without a message");
            return true;
        }
        assert!(s <= WARNING && sg <= WARNING, "{what}: {} {}", status_name(s), status_name(sg));
        assert!(y.iter().all(|x| x.is_finite()), "{what} at t = {}: fmi2OK with {y:?}", i.time);
    }
    false
}

struct Law {
    fmu: &'static Fmu,
    ints: Vec<(&'static str, i32)>,
    /// (parameter, bounds where the law has them).
    params: Vec<(&'static str, Option<(f64, f64)>)>,
    /// The open-loop drive at amplitude `a` (a fraction of full scale).
    drive: fn(f64, f64) -> Vec<(&'static str, f64)>,
}

fn valve(a: f64, t: f64) -> Vec<(&'static str, f64)> {
    vec![("valve_command", 10.0 * a * (TAU * 5.0 * t).sin())]
}

fn base(a: f64, t: f64) -> Vec<(&'static str, f64)> {
    let (w, x) = (TAU * 5.0, 0.1 * a);
    vec![
        ("table_displacement", x * (w * t).sin()),
        ("table_velocity", x * w * (w * t).cos()),
        ("table_acceleration", -x * w * w * (w * t).sin()),
    ]
}

fn laws() -> Vec<Law> {
    let specimen = [("M_b", None), ("K_b", None), ("C_b", None)];
    let bw = [
        ("bouc_wen_alpha", Some((0.0, 1.0))),
        ("bouc_wen_yield_displacement", None),
        ("bouc_wen_beta", None),
        ("bouc_wen_gamma", None),
        ("bouc_wen_n", Some((1.0, 100.0))),
    ];
    let storey = [("m_1", None), ("k_1", None), ("c_1", None), ("yield_drift_1", None)];
    vec![
        Law {
            fmu: Fmu::plant(),
            ints: vec![("specimen_model", 4)],
            params: bw.iter().chain(&specimen).copied().collect(),
            drive: valve,
        },
        Law {
            fmu: Fmu::plant(),
            ints: vec![("specimen_model", 3), ("degrading_mode", 2)],
            params: [("damage_energy_ref", None), ("damage_max", Some((0.0, 1.0)))]
                .iter()
                .chain(&specimen)
                .copied()
                .collect(),
            drive: valve,
        },
        Law {
            fmu: Fmu::specimen(),
            ints: vec![("storey_model", 2)],
            params: bw.iter().filter(|p| p.0 != "bouc_wen_yield_displacement").chain(&storey).copied().collect(),
            drive: base,
        },
    ]
}

#[test]
fn every_law_parameter_value_steps_finite_or_fails_loudly() {
    let steps = if long() { 5000 } else { 250 };
    let (mut cases, mut refused, mut failed) = (0, 0, 0);
    for law in laws() {
        for &(name, bounds) in &law.params {
            for x in values(law.fmu.start_real(name), bounds) {
                for a in [1e-4, 1e-2, 0.1, 1.0] {
                    let what = format!("{} {:?} {name} = {x:e}, amplitude {a}", law.fmu.model_identifier, law.ints);
                    cases += 1;
                    let Some(mut i) = instance(law.fmu, &law.ints, name, x) else {
                        refused += 1;
                        continue;
                    };
                    let d = law.drive;
                    failed += drive(&mut i, steps, &|t| d(a, t), &what) as usize;
                }
            }
        }
    }
    println!(
        "{cases} cases: {refused} refused at initialization, {failed} stopped by a named fmi2Error, the rest finite"
    );
}

/// The closed loop (tuned preset, DOB on) with each law at the extreme
/// values that the open-loop test accepts: finite, or a named error.
#[test]
fn every_law_in_the_closed_loop_steps_finite_or_fails_loudly() {
    let steps = if long() { 25_000 } else { 2500 };
    let (p, c) = (Fmu::plant(), Fmu::controller());
    type Case = (Vec<(&'static str, i32)>, &'static str, f64);
    let cases: Vec<Case> = vec![
        (vec![("specimen_model", 4)], "bouc_wen_yield_displacement", 1e-9),
        (vec![("specimen_model", 4)], "bouc_wen_yield_displacement", 2e-5),
        (vec![("specimen_model", 4)], "bouc_wen_beta", 1e3),
        (vec![("specimen_model", 4)], "bouc_wen_n", 100.0),
        (vec![("specimen_model", 4)], "K_b", 1e9),
        (vec![("specimen_model", 3), ("degrading_mode", 2)], "damage_energy_ref", 1e-9),
        (vec![("specimen_model", 3), ("degrading_mode", 2)], "damage_max", 1.0),
    ];
    for (ints, name, x) in cases {
        let Some(mut plant) = instance(p, &ints, name, x) else { continue };
        let mut ctrl = Instance::new(c, "ctrl");
        ctrl.init_with(None, |i| assert_eq!(i.set_real(c.vr("reference_duration"), 5.0), OK));
        let what = format!("closed loop, {ints:?} {name} = {x:e}");
        for n in 0..steps {
            let t = n as f64 * H;
            let (s, y) = plant.get_reals(&[
                p.vr("piston_displacement"),
                p.vr("table_acceleration_sensor"),
                p.vr("cylinder_pressure"),
            ]);
            if s == ERROR {
                assert!(!plant.last().is_empty(), "{what}");
                break;
            }
            assert!(y.iter().all(|v| v.is_finite()), "{what} at t = {t}: fmi2OK with {y:?}");
            for (vr, v) in ["piston_displacement", "table_acceleration", "cylinder_pressure"].iter().zip(&y) {
                assert_eq!(ctrl.set_real(c.vr(vr), *v), OK);
            }
            let (s, v) = ctrl.get_real(c.vr("valve_command"));
            assert!(s <= WARNING && v.is_finite(), "{what} at t = {t}: valve_command {v} ({})", ctrl.last());
            assert_eq!(plant.set_real(p.vr("valve_command"), v), OK);
            let s = plant.do_step(t, H);
            if s == ERROR {
                assert!(!plant.last().is_empty(), "{what}");
                break;
            }
            assert!(s <= WARNING && ctrl.do_step(t, H) <= WARNING, "{what} at t = {t}");
        }
        plant.time = 0.0;
        ctrl.time = 0.0;
    }
}
