//! The variable table's start values are the controller crate's `tuned` preset
//! and defaults, so the FMU and the Rust API cannot drift apart.

use dob_control::{signal::SignalParams, ControllerParams, Preset};
use fmi2_shell::Values;
use fmu_controller::variables::INFO;

#[test]
fn start_values_are_the_tuned_preset() {
    let v = Values::from_start(&INFO);
    assert_eq!(fmu_controller::params(&v).unwrap(), ControllerParams::from_preset(Preset::Tuned));
    let (a_i, v_i, b) = Preset::Tuned.feedforward_gains();
    assert_eq!((a_i, v_i, b), (0.0369, 0.177, 0.025), "docs/presets.md");
}

#[test]
fn start_values_are_the_default_test_signal() {
    let v = Values::from_start(&INFO);
    assert_eq!(fmu_controller::signal_params(&v), SignalParams::default());
}

/// The shell refuses a value outside a row's [min, max] at the set; it must
/// refuse nothing dob-control would accept. So a value just outside either
/// bound (the next double) is refused by the controller or the built-in
/// signal too. The force compensators' ranges are the exception, narrower
/// than dob-control's checks on purpose (and older than this test): the
/// corners' [1e-3, 2500] Hz against (0, Nyquist), and dob_C_j's and
/// dob_K_j's 1e30 against no upper limit.
#[test]
fn bounds_refuse_only_what_the_controller_refuses() {
    use dob_control::{signal, Controller};
    use fmi2_shell::model_description::Kind;
    use fmu_controller::variables::{ROWS, VARIABLES};
    let narrower =
        ["load_cell_q_f1", "load_cell_q_f2", "dob_corrected_q_f", "dob_corrected_piston_pole", "dob_C_j", "dob_K_j"];
    let mut checked = 0;
    for row in ROWS.iter().filter(|r| r.read.is_some() && !narrower.contains(&r.var.name)) {
        let Kind::Real { min, max, .. } = row.var.kind else { panic!("{} is not a Real", row.var.name) };
        for x in [min.map(f64::next_down), max.map(f64::next_up)].into_iter().flatten() {
            let mut v = Values::from_start(&INFO);
            v.real[row.var.vr as usize] = x;
            let p = fmu_controller::params(&v).unwrap();
            let refused = Controller::new(&p).is_err() || signal::generate(&fmu_controller::signal_params(&v)).is_err();
            assert!(refused, "{} = {x:e} is outside the table's bounds but the controller accepts it", row.var.name);
            checked += 1;
        }
    }
    assert!(checked > 50, "only {checked} bounds checked");
    assert_eq!(VARIABLES.len(), ROWS.len());
}
