//! The load cell under the specimen: exact by default, scale error, noise, external specimen.

mod common;

use common::command;
use table_physics::{Accelerometer, LoadCell, Plant, PlantConfig, Specimen, SPECIMEN_6_6HZ};

#[test]
fn exact_by_default_and_scaled_by_its_gain_error() {
    let run = |lc: LoadCell| {
        let cfg = PlantConfig { specimen: SPECIMEN_6_6HZ.into(), load_cell: lc, ..Default::default() };
        let mut pl = Plant::new(&cfg, 0.0).unwrap();
        let mut out = Vec::new();
        for k in 0..2000 {
            let t = k as f64 * 2e-4;
            pl.step(t, 2e-4, command(t), 0.0);
            let o = pl.outputs(0.0);
            out.push((o.specimen_force, o.specimen_force_sensor));
        }
        out
    };
    let mut peak = 0.0f64;
    for (d, s) in run(LoadCell::default()) {
        assert_eq!(d.to_bits(), s.to_bits());
        peak = peak.max(d.abs());
    }
    assert!(peak > 1.0, "the specimen must be loaded ({peak} N)");
    // (1 + ε)·D is one rounding away from the product.
    for (d, s) in run(LoadCell { gain_error: 0.01, ..Default::default() }) {
        assert_eq!(s, 1.01 * d);
    }
}

#[test]
fn noise_statistics_and_own_stream() {
    // As the accelerometer's test: n = 10⁴ samples, 5 standard errors
    // (std 3.5 %, mean 0.05 σ).
    let lc = LoadCell { noise_std: 2.0, seed: 7, ..Default::default() };
    let period = 2e-4;
    let n = 10_000;
    let e: Vec<f64> = (0..n).map(|k| lc.measure(k as f64 * period, 0.0, period)).collect();
    let mean = e.iter().sum::<f64>() / n as f64;
    let std = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    assert!((std / 2.0 - 1.0).abs() < 0.035, "std {std}");
    assert!(mean.abs() < 0.05 * 2.0, "mean {mean}");
    // Held over a sample period.
    assert_eq!(lc.measure(3.0 * period, 0.0, period), lc.measure(3.999 * period, 0.0, period));
    // Not the accelerometer's sequence for the same seed: correlation of the
    // two streams within 5/√n = 0.05.
    let acc = Accelerometer { noise_std: 1.0, seed: 7, ..Default::default() };
    let a: Vec<f64> = (0..n).map(|k| acc.error_at(k as f64 * period)).collect();
    let corr = a.iter().zip(&e).map(|(x, y)| x * y).sum::<f64>() / (n as f64 * 2.0);
    assert!(corr.abs() < 0.05, "correlation with the accelerometer noise {corr}");
}

#[test]
fn external_specimen_is_measured_from_the_input() {
    let cfg = PlantConfig {
        specimen: Specimen::External,
        load_cell: LoadCell { gain_error: -0.02, ..Default::default() },
        ..Default::default()
    };
    let pl = Plant::new(&cfg, 0.0).unwrap();
    let o = pl.outputs(1234.5);
    assert_eq!(o.specimen_force, 1234.5);
    assert_eq!(o.specimen_force_sensor, 0.98 * 1234.5);
}

#[test]
fn invalid_load_cell_parameters_are_named() {
    let bad = |lc: LoadCell| Plant::new(&PlantConfig { load_cell: lc, ..Default::default() }, 0.0).unwrap_err();
    assert_eq!(bad(LoadCell { noise_std: -1.0, ..Default::default() }), "load_cell_noise_std = -1 N must be >= 0");
    assert_eq!(
        bad(LoadCell { gain_error: -1.0, ..Default::default() }),
        "load_cell_gain_error = -1 must be > -1 (a scale of 1 + it)"
    );
    assert_eq!(
        bad(LoadCell { gain_error: f64::NAN, ..Default::default() }),
        "load_cell_gain_error = NaN must be finite"
    );
}
