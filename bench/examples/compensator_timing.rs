//! The force compensators under three loop timings, with the model crates
//! directly (no FMI): the command acts at once (Gauss–Seidel, n_d = 0); a
//! clean one-sample delay (n_d = 1); and what the runner's Jacobi master does
//! with DobController: the output of sample k from the previous inputs, the
//! state committed with the new ones (only the direct feedthrough delayed).
//! Prints the worst dB vs the bare table, 0.5–20 Hz, for four 590 kg
//! specimens (seed 2005), and the peak valve command.
//!
//! `cargo run --release -p bench --example compensator_timing` (about a minute:
//! the PSD is a plain DFT over the band's bins, Hann window, 32768-point
//! segments with 50 % overlap, as the runner's metric).
use dob_control::{CompensatorKind, Controller, ControllerParams, Inputs};
use table_physics::{Plant, PlantConfig, Specimen};

fn welch(x: &[f64], fs: f64) -> Vec<(f64, f64)> {
    let n = 32768;
    let step = n / 2;
    let w: Vec<f64> = (0..n).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()).collect();
    let mut out = vec![0.0; n / 2 + 1];
    let mut segs = 0;
    let mut start = 0;
    while start + n <= x.len() {
        let seg = &x[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        // DFT only at the bins up to 20 Hz.
        for (k, acc) in out.iter_mut().enumerate().take((20.0 / (fs / n as f64)) as usize + 2) {
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..n {
                let a = -2.0 * std::f64::consts::PI * (k * i % n) as f64 / n as f64;
                let v = (seg[i] - mean) * w[i];
                re += v * a.cos();
                im += v * a.sin();
            }
            *acc += re * re + im * im;
        }
        segs += 1;
        start += step;
    }
    (0..out.len()).map(|k| (k as f64 * fs / n as f64, out[k] / segs as f64)).collect()
}

fn run(spec: Specimen, kind: CompensatorKind, n_d: u32, mode: u8) -> (Vec<f64>, f64) {
    let mut p = ControllerParams::default();
    p.compensator.kind = kind;
    p.compensator.delay_samples = n_d;
    let mut c = Controller::new(&p).unwrap();
    let sp = dob_control::SignalParams { seed: 2005, ..Default::default() };
    let r = dob_control::signal::generate(&sp).unwrap();
    let mut pl = Plant::new(&PlantConfig { specimen: spec, ..Default::default() }, 0.0).unwrap();
    let mut acc = Vec::new();
    let mut vmax = 0.0f64;
    let mut prev_u = Inputs::default();
    let mut prev_v = 0.0;
    for (k, &a) in r.iter().enumerate() {
        let o = pl.outputs(0.0);
        let u = Inputs::from_plant(a, &o);
        acc.push(o.table_acceleration);
        let v = match mode {
            0 => c.step(&u, true).valve_command,
            1 => {
                // Clean one-sample delay: the command computed at k−1.
                let y = c.step(&u, true).valve_command;
                let v = prev_v;
                prev_v = y;
                v
            }
            _ => {
                // The runner's Jacobi: output from the stale inputs, state advanced with fresh ones.
                let mut stale = prev_u;
                stale.acceleration_reference = a;
                let v = c.output(&stale, true).valve_command;
                c.advance(&u, true);
                v
            }
        };
        prev_u = u;
        vmax = vmax.max(v.abs());
        pl.step(k as f64 * 2e-4, 2e-4, v, 0.0);
    }
    (acc, vmax)
}

fn main() {
    let m = 590.0;
    for (mode, name) in [(0u8, "no delay"), (1, "clean 1-sample delay"), (2, "runner Jacobi")] {
        for kind in [CompensatorKind::LoadCell, CompensatorKind::DobCorrected] {
            let n_d = if mode == 0 { 0 } else { 1 };
            let (bare, _) = run(Specimen::None, kind, n_d, mode);
            let pb = welch(&bare, 5000.0);
            let mut line = format!("{name:22} {kind:?} n_d={n_d}:");
            for f in [3.86, 6.55, 13.2, 20.0] {
                let k = m * (2.0 * std::f64::consts::PI * f).powi(2);
                let spec = Specimen::Linear { m_b: m, k_b: k, c_b: 2.0 * 0.001 * (k * m).sqrt() };
                let (a, vmax) = run(spec, kind, n_d, mode);
                let ps = welch(&a, 5000.0);
                let worst = ps
                    .iter()
                    .zip(&pb)
                    .filter(|((f, _), _)| *f >= 0.5 && *f <= 20.0)
                    .map(|((_, s), (_, b))| 10.0 * (s / b).log10())
                    .fold(0.0f64, |w, d| if d.abs() > w.abs() { d } else { w });
                line += &format!("  {f} Hz {worst:+.2} dB (|V|max {vmax:.1})");
            }
            println!("{line}");
        }
    }
}
