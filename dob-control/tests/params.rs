//! Presets and refusal of bad parameters, with the FMU variable names in the messages.

use dob_control::{Controller, ControllerParams, DobParams, Preset};
use std::f64::consts::PI;

#[test]
fn presets() {
    assert_eq!(Preset::default(), Preset::Tuned);
    assert_eq!(Preset::Paper.feedforward_gains(), (0.008, 0.12, 0.25));
    assert_eq!(Preset::Tuned.feedforward_gains(), (0.0369, 0.177, 0.025));
    assert_eq!(ControllerParams::default(), ControllerParams::from_preset(Preset::Tuned));
    for p in Preset::ALL {
        assert_eq!(Preset::from_name(p.name()), Some(p));
        let c = ControllerParams::from_preset(p);
        assert_eq!((c.a_i, c.v_i, c.b), p.feedforward_gains());
        assert!(Controller::new(&c).is_ok());
    }
    assert_eq!(Preset::from_name("Paper"), None);
    let p = ControllerParams::default();
    assert_eq!(p.k_ad, 160.0); // docs/paper-reading.md#k_ad reading of the printed 1.60e-2
    assert_eq!(p.dob.omega_l, 2.0 * PI * 250.0);
    assert_eq!(serde_json::to_string(&Preset::Paper).unwrap(), "\"paper\"");
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let d = ControllerParams::default();
    let dd = DobParams::default();
    let nyq = PI / d.ts;
    let cases: Vec<(ControllerParams, String)> = vec![
        (ControllerParams { ts: 0.0, ..d }, "Ts = 0 s must be > 0".into()),
        (ControllerParams { ts: -1e-4, ..d }, "Ts = -0.0001 s must be > 0".into()),
        (ControllerParams { k_ad: f64::NAN, ..d }, "K_ad = NaN V/m must be finite".into()),
        (ControllerParams { k_ta: f64::INFINITY, ..d }, "K_ta = inf V·s²/m must be finite".into()),
        (ControllerParams { k_pr: f64::NAN, ..d }, "K_pr = NaN V/Pa must be finite".into()),
        (ControllerParams { f_p: f64::NAN, ..d }, "F_p = NaN must be finite".into()),
        (ControllerParams { f_tv: f64::NAN, ..d }, "F_tv = NaN must be finite".into()),
        (ControllerParams { f_ta: f64::NAN, ..d }, "F_ta = NaN must be finite".into()),
        (ControllerParams { f_pr: f64::NAN, ..d }, "F_pr = NaN must be finite".into()),
        (ControllerParams { a_i: f64::NAN, ..d }, "A_I = NaN must be finite".into()),
        (ControllerParams { v_i: f64::NAN, ..d }, "V_I = NaN must be finite".into()),
        (ControllerParams { tau_int: 0.0, ..d }, "tau_int = 0 s must be > 0".into()),
        (ControllerParams { k1: -20.0, ..d }, "K1 = -20 1/s must be > 0".into()),
        (ControllerParams { k2: 0.0, ..d }, "K2 = 0 1/s must be > 0".into()),
        (ControllerParams { c: -0.12, ..d }, "C = -0.12 must be > 0".into()),
        (ControllerParams { b: 0.0, ..d }, "B = 0 must be > 0".into()),
        (ControllerParams { dob: DobParams { omega_l: 0.0, ..dd }, ..d }, "omega_l = 0 rad/s must be > 0".into()),
        (
            ControllerParams { dob: DobParams { omega_l: 2e4, ..dd }, ..d },
            format!("omega_l = 20000 rad/s must be below the Nyquist frequency π/Ts = {nyq} rad/s"),
        ),
        (ControllerParams { dob: DobParams { omega_a: -1.0, ..dd }, ..d }, "omega_a = -1 rad/s must be > 0".into()),
        (
            ControllerParams { dob: DobParams { omega_a: 5000.0, ..dd }, ..d },
            format!("omega_a = 5000 rad/s must be < omega_b = {} rad/s", dd.omega_b),
        ),
        (
            ControllerParams { dob: DobParams { omega_b: 16000.0, ..dd }, ..d },
            format!("omega_b = 16000 rad/s must be below the Nyquist frequency π/Ts = {nyq} rad/s"),
        ),
        (ControllerParams { dob: DobParams { a_a: 0.0, ..dd }, ..d }, "dob_A_a = 0 m² must be > 0".into()),
        (ControllerParams { dob: DobParams { m_a: -1.0, ..dd }, ..d }, "dob_M_a = -1 kg must be ≥ 0".into()),
        (ControllerParams { dob: DobParams { m_t: 0.0, ..dd }, ..d }, "dob_M_t = 0 kg must be > 0".into()),
        (ControllerParams { dob: DobParams { c_af: -1.0, ..dd }, ..d }, "dob_C_af = -1 N·s/m must be ≥ 0".into()),
        (ControllerParams { dob: DobParams { k_sv: 0.0, ..dd }, ..d }, "dob_K_sv = 0 m³/(s·V) must be > 0".into()),
        (ControllerParams { dob: DobParams { omega_sv: 0.0, ..dd }, ..d }, "dob_omega_sv = 0 rad/s must be > 0".into()),
        (ControllerParams { dob: DobParams { zeta_sv: -0.1, ..dd }, ..d }, "dob_zeta_sv = -0.1 must be ≥ 0".into()),
        (ControllerParams { dob: DobParams { k_a: -1e-13, ..dd }, ..d }, "dob_K_a = -1e-13 m³/Pa must be ≥ 0".into()),
        (
            ControllerParams { dob: DobParams { c_al: f64::NAN, ..dd }, ..d },
            "dob_C_al = NaN m³/(s·Pa) must be finite".into(),
        ),
    ];
    for (p, msg) in cases {
        assert_eq!(Controller::new(&p).unwrap_err(), msg);
    }
}

/// The refusal is typed: a front end reads which parameter and rule without parsing the message.
#[test]
fn a_refusal_names_its_field_and_rule() {
    use dob_control::{ParamError, Rule};
    let d = ControllerParams::default();
    let e: ParamError = ControllerParams { ts: 0.0, ..d }.validate().unwrap_err();
    assert_eq!((e.field, e.value, e.rule), ("Ts", 0.0, Rule::Positive));
    let e = ControllerParams { dob: DobParams { omega_a: 1e4, ..d.dob }, ..d }.validate().unwrap_err();
    assert_eq!(e.field, "omega_a");
    assert_eq!(e.rule, Rule::Below { other: "omega_b", value: d.dob.omega_b, unit: "rad/s" });
}
