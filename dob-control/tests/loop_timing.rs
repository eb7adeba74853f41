//! The force compensators in a closed loop with the plant model (no FMI),
//! under the two master timings `compensator_delay_samples` is made for:
//! the command acts at the sample it was computed from (a Gauss–Seidel master,
//! n_d = 0), or one sample later (a clean one-sample computation delay, n_d = 1).
//!
//! The lead L = 1 + τ_d s of F stands in for e^{τ_d s}, so the two timings
//! differ only by that first-order approximation: at 20 Hz its gain error is
//! (ωτ_d)²/2 = 0.071 % for τ_d = 1.5 T_s against 0.008 % for 0.5 T_s, and its
//! phase error −(ωτ_d)³/3 is 0.001°. The measured sensitivity of a bin to the
//! compensation gain is at most 0.5 dB per % (14.3 Hz specimen; 0.17 dB per %
//! at 20 Hz), so the figures must agree to 0.063 % × 0.5 dB/% ≈ 0.03 dB; the
//! test allows 0.1 dB. A wrong lead (n_d = 0 under the delay) moves the
//! 20 Hz figure by about 2 dB, so the check can fail.
//!
//! Metric as the runner's: the worst signed 10·log10 of the table's PSD over
//! the bare table's under the same compensator and timing, 0.5–20 Hz (Welch,
//! Hann, 32768-point segments, 50 % overlap, mean removed), built-in test
//! signal with seed 2005, 590 kg specimens with ζ = 0.001.

use dob_control::fft::forward_dft;
use dob_control::{CompensatorKind, Complex, Controller, ControllerParams, Inputs, SignalParams};
use std::f64::consts::PI;
use table_physics::{Plant, PlantConfig, Specimen};

const NSEG: usize = 32768;

/// Welch PSD (unscaled: only ratios are used) of the bins below 20.5 Hz at 5 kHz.
fn psd(x: &[f64]) -> Vec<f64> {
    let bins = 135;
    let w: Vec<f64> = (0..NSEG).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / NSEG as f64).cos()).collect();
    let mut p = vec![0.0; bins];
    let mut start = 0;
    while start + NSEG <= x.len() {
        let seg = &x[start..start + NSEG];
        let mean = seg.iter().sum::<f64>() / NSEG as f64;
        let v: Vec<Complex> = seg.iter().zip(&w).map(|(x, w)| Complex::new((x - mean) * w, 0.0)).collect();
        for (acc, c) in p.iter_mut().zip(forward_dft(&v)) {
            *acc += c.abs() * c.abs();
        }
        start += NSEG / 2;
    }
    p
}

/// Table acceleration of one 40 s run; `delayed`: the plant gets the command of the previous sample.
fn run(kind: CompensatorKind, n_d: u32, delayed: bool, specimen: Specimen) -> Vec<f64> {
    let mut p = ControllerParams::default();
    p.compensator.kind = kind;
    p.compensator.delay_samples = n_d;
    let mut c = Controller::new(&p).unwrap();
    let r = dob_control::signal::generate(&SignalParams { seed: 2005, ..Default::default() }).unwrap();
    let mut plant = Plant::new(&PlantConfig { specimen, ..Default::default() }, 0.0).unwrap();
    let mut acc = Vec::with_capacity(r.len());
    let mut previous = 0.0;
    for (k, &a) in r.iter().enumerate() {
        let o = plant.outputs(0.0);
        let u = Inputs::from_plant(a, &o);
        acc.push(o.table_acceleration);
        let v = c.step(&u, true).valve_command;
        let applied = if delayed { std::mem::replace(&mut previous, v) } else { v };
        plant.step(k as f64 * p.ts, p.ts, applied, 0.0);
    }
    acc
}

fn specimen(f: f64) -> Specimen {
    let m = 590.0;
    let k = m * (2.0 * PI * f).powi(2);
    Specimen::Linear { m_b: m, k_b: k, c_b: 2.0 * 0.001 * (k * m).sqrt() }
}

/// Worst signed dB against the bare table, 0.5–20 Hz.
fn worst_db(loaded: &[f64], bare: &[f64]) -> f64 {
    let df = 5000.0 / NSEG as f64;
    let (a, b) = (psd(loaded), psd(bare));
    (0..a.len())
        .filter(|&k| (0.5..=20.0).contains(&(k as f64 * df)))
        .map(|k| 10.0 * (a[k] / b[k]).log10())
        .fold(0.0f64, |w, d| if d.abs() > w.abs() { d } else { w })
}

#[test]
fn one_sample_delay_with_n_d_1_gives_the_gauss_seidel_figures() {
    for kind in [CompensatorKind::DobCorrected, CompensatorKind::LoadCell] {
        let bare_gs = run(kind, 0, false, Specimen::None);
        let bare_delay = run(kind, 1, true, Specimen::None);
        for f in [13.2, 20.0] {
            let gs = worst_db(&run(kind, 0, false, specimen(f)), &bare_gs);
            let delayed = worst_db(&run(kind, 1, true, specimen(f)), &bare_delay);
            println!(
                "{kind:?} {f} Hz: Gauss–Seidel, n_d = 0: {gs:+.3} dB; one-sample delay, n_d = 1: {delayed:+.3} dB"
            );
            assert!(
                (gs - delayed).abs() <= 0.1,
                "{kind:?} at {f} Hz: {gs:+.3} dB (n_d = 0) vs {delayed:+.3} dB (n_d = 1)"
            );
            // The targets at these two specimens (both designs: 0.5 dB at
            // 13.2 Hz; at 20 Hz 0.5 dB for load_cell, 1.5 dB for dob_corrected).
            let target = if f == 20.0 && kind == CompensatorKind::DobCorrected { 1.5 } else { 0.5 };
            assert!(gs.abs() <= target && delayed.abs() <= target, "{kind:?} at {f} Hz: {gs:+.3} / {delayed:+.3} dB");
        }
    }
}
