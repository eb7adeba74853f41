//! Whole-controller behaviour: static gain, purity of `output`, output+advance
//! = step, and state continuity when the DOB is switched.

use dob_control::{Controller, ControllerParams, Inputs, Preset};
use std::f64::consts::PI;

/// A deterministic, broadband input sequence (no RNG needed).
fn inputs(k: usize) -> Inputs {
    let t = k as f64 * 2e-4;
    Inputs {
        acceleration_reference: (2.0 * PI * 3.0 * t).sin() + 0.3 * (2.0 * PI * 17.0 * t).cos(),
        piston_displacement: 0.01 * (2.0 * PI * 1.3 * t).sin(),
        table_acceleration: 0.8 * (2.0 * PI * 3.1 * t).sin() + 0.05 * (2.0 * PI * 210.0 * t).sin(),
        cylinder_pressure: 2e6 * (2.0 * PI * 2.9 * t + 0.4).sin() + 1e5 * (2.0 * PI * 95.0 * t).cos(),
        specimen_force_measured: 0.0,
    }
}

#[test]
fn constant_reference_gives_static_r() {
    for preset in Preset::ALL {
        let p = ControllerParams::from_preset(preset);
        let mut c = Controller::new(&p).unwrap();
        let u = Inputs { acceleration_reference: 1.0, ..Inputs::default() };
        // d(s) has its poles at Re s = −K1 C/2 = −1.2 rad/s for both presets, so
        // after 30 s the transient is ~e^{−36} ≈ 2e-16 of the step.
        for _ in 0..150_000 {
            c.advance(&u, false);
        }
        let y = c.output(&u, false);
        let r_static = 1.0 / (p.k1 * p.k2 * p.b);
        let err = (y.displacement_reference / r_static - 1.0).abs();
        println!(
            "{}: R = {} m, static 1/(K1K2B) = {r_static} m, rel. error {err:.1e}",
            preset.name(),
            y.displacement_reference
        );
        // Tolerance: the delta-form update stops moving once an increment is
        // below half an ulp of the state, i.e. within ulp/(2|λ|) of the fixed
        // point, |λ| = Ts·|s_pole| ≈ 4.5e-4 (tuned) → ≈ 2.5e-13 relative.
        // 1e-11 leaves a margin for the output combination.
        assert!(err < 1e-11, "{}: static R {} vs {}", preset.name(), y.displacement_reference, r_static);
        // Other inputs zero: V_e = F_p K_ad R exactly, DOB term 0 (its inputs are 0).
        let y_on = c.output(&u, true);
        assert_eq!(y_on.valve_command, y.valve_command);
        assert_eq!(y.valve_command, p.f_p * p.k_ad * y.displacement_reference);
        assert_eq!(y.disturbance_estimate, 0.0);
        // Static R_a = R_v = 0, R_d = R.
        let s = c.feedforward().signals(1.0);
        assert!(s.r_a.abs() < 1e-12 && s.r_v.abs() < 1e-12, "{s:?}");
        assert!((s.r_d / r_static - 1.0).abs() < 1e-11);
    }
}

#[test]
fn output_is_pure() {
    let mut c = Controller::new(&ControllerParams::default()).unwrap();
    for k in 0..2000 {
        let u = inputs(k);
        let en = k % 3 == 0;
        let before = c.clone();
        let a = c.output(&u, en);
        let b = c.output(&u, en);
        assert_eq!(a, b, "sample {k}");
        assert_eq!(c, before, "output changed the state at sample {k}");
        // Bitwise, not just ==: −0.0 vs 0.0 would also count as a change.
        assert_eq!(a.valve_command.to_bits(), b.valve_command.to_bits());
        c.advance(&u, en);
    }
}

#[test]
fn output_then_advance_equals_step() {
    let p = ControllerParams::default();
    let mut split = Controller::new(&p).unwrap();
    let mut fused = Controller::new(&p).unwrap();
    for k in 0..20_000 {
        let u = inputs(k);
        let en = (k / 1000) % 2 == 1;
        let a = split.output(&u, en);
        split.advance(&u, en);
        let b = fused.step(&u, en);
        assert_eq!(a, b, "sample {k}");
        for (x, y) in split.states().iter().zip(fused.states().iter()) {
            assert_eq!(x.to_bits(), y.to_bits(), "state differs at sample {k}");
        }
    }
}

#[test]
fn toggling_the_dob_leaves_states_continuous() {
    let p = ControllerParams::default();
    let mut toggled = Controller::new(&p).unwrap();
    let mut always_on = Controller::new(&p).unwrap();
    let mut switched = 0;
    for k in 0..20_000 {
        let u = inputs(k);
        let en = (k / 37) % 2 == 0;
        if k > 0 && en != ((k - 1) / 37 % 2 == 0) {
            switched += 1;
        }
        let a = toggled.step(&u, en);
        let b = always_on.step(&u, true);
        assert_eq!(toggled.states(), always_on.states(), "sample {k}");
        assert_eq!(a.disturbance_estimate, b.disturbance_estimate);
        assert_eq!(a.dob_filter_output, b.dob_filter_output);
        assert_eq!(a.feedback_command, b.feedback_command);
        assert_eq!(a.dob_command, if en { b.dob_command } else { 0.0 });
        assert_eq!(a.valve_command, a.feedback_command + a.dob_command);
    }
    assert!(switched > 500);
}

#[test]
fn reset_and_clone_restore_state() {
    let p = ControllerParams::default();
    let fresh = Controller::new(&p).unwrap();
    let mut c = fresh.clone();
    for k in 0..500 {
        c.advance(&inputs(k), true);
    }
    let snapshot = c.clone();
    let y1: Vec<_> = (500..600).map(|k| c.step(&inputs(k), true)).collect();
    let mut d = snapshot;
    let y2: Vec<_> = (500..600).map(|k| d.step(&inputs(k), true)).collect();
    assert_eq!(y1, y2);
    c.reset();
    assert_eq!(c, fresh);
}

#[test]
fn feedback_law_matches_equations_9_and_10() {
    // At the first sample all states are zero, so each output is b0 of its
    // path times the input: check the static parts of eqs. (9), (10).
    let p = ControllerParams::default();
    let c = Controller::new(&p).unwrap();
    let u = Inputs {
        acceleration_reference: 0.0,
        piston_displacement: 0.002,
        table_acceleration: 0.0,
        cylinder_pressure: 0.0,
        specimen_force_measured: 0.0,
    };
    let y = c.output(&u, false);
    assert_eq!(y.feedback_command, -p.f_p * p.k_ad * 0.002);
    let u = Inputs { cylinder_pressure: 1e6, ..Inputs::default() };
    let y = c.output(&u, false);
    assert!((y.feedback_command + p.k_pr * p.f_pr * 1e6).abs() < 1e-15);
    // Y_ta: −F_ta K_ta Y_ta − F_tv K_ta · b0 · Y_ta with b0 = Ts/(Ts + 2τ).
    let u = Inputs { table_acceleration: 1.0, ..Inputs::default() };
    let y = c.output(&u, false);
    let b0 = p.ts / (p.ts + 2.0 * p.tau_int);
    let expect = -p.f_ta * p.k_ta - p.f_tv * p.k_ta * b0;
    assert!((y.feedback_command - expect).abs() < 1e-15, "{} vs {expect}", y.feedback_command);
}

/// `states_finite` reads the states in place; it must agree with the
/// flattened `states()` whichever filter an infinite input reaches first:
/// a_ref only the feedforward, Y_ta the velocity filter and the observer,
/// P_m the observer alone.
#[test]
fn states_finite_agrees_with_the_flattened_states() {
    let p = ControllerParams::from_preset(Preset::Tuned);
    let quiet = Inputs { table_acceleration: 0.1, cylinder_pressure: 1e5, ..Inputs::default() };
    let cases = [
        Inputs { acceleration_reference: f64::INFINITY, ..quiet },
        Inputs { table_acceleration: f64::NAN, ..quiet },
        Inputs { cylinder_pressure: f64::NEG_INFINITY, ..quiet },
    ];
    for bad in cases {
        let mut c = Controller::new(&p).unwrap();
        c.step(&quiet, true);
        assert!(c.states_finite() && c.states().iter().all(|x| x.is_finite()));
        c.step(&bad, true);
        let flattened = c.states().iter().all(|x| x.is_finite());
        assert!(!flattened, "{bad:?} leaves every state finite");
        assert_eq!(c.states_finite(), flattened, "{bad:?}");
    }
}

/// A sample evaluated for a get and committed by the step gives the bits of
/// `step` (the same arithmetic, kept instead of repeated), over 2000 samples
/// of a broadband input; and it is only for the inputs it was evaluated for.
#[test]
fn a_kept_sample_commits_as_step() {
    use dob_control::Sample;
    let p = ControllerParams::from_preset(Preset::Tuned);
    let (mut kept, mut stepped) = (Controller::new(&p).unwrap(), Controller::new(&p).unwrap());
    let mut s = Sample::default();
    for k in 0..2000 {
        let u = inputs(k);
        kept.evaluate_into(&u, true, &mut s);
        assert!(s.is_for(&u, true) && !s.is_for(&u, false));
        assert!(!s.is_for(&Inputs { cylinder_pressure: -u.cylinder_pressure, ..u }, true));
        let (a, b) = (kept.commit(&s), stepped.step(&u, true));
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "sample {k}");
        assert_eq!(kept.states().map(f64::to_bits), stepped.states().map(f64::to_bits), "sample {k}");
    }
}
