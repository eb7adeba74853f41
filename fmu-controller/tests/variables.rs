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
