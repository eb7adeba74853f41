//! The corrected observer's chain at 20 Hz and the choice of its Q, with the
//! model crates directly (no FMI), in a Gauss–Seidel loop (the command acts at
//! the sample it was computed from), built-in signal with seed 2005, 590 kg
//! specimens with ζ = 0.001. The metric is the runner's: worst signed dB of the
//! table's PSD against the bare table's under the same compensator, 0.5–20 Hz
//! (Welch, Hann, 32768-point segments, 50 % overlap, mean removed).
//!
//! `cargo run --release -p bench --example corrected_q` (about 30 s) prints
//! - the chain at the bins near 20 Hz: D̂/D (cross-spectrum of the estimate and
//!   the plant's specimen force), discrete Q·F over its continuous formula, Q;
//! - the 20 Hz figure when V_c is delayed by a fraction α of a sample (its
//!   sensitivity to the phase of the compensation);
//! - for corners f of B(f; 9, 4): Q(20 Hz), the 13.2/14.3/20 Hz figures and the
//!   gain margin of the loop (the factor on V_c at which the bare table goes
//!   unstable: |V_e| above 8 V in the 40 s run, by bisection on [1, 4]).
use dob_control::compensator::design::{force_path_at, q_at};
use dob_control::compensator::{q_factors, ForceCompensator};
use dob_control::fft::forward_dft;
use dob_control::{CompensatorKind, Complex, Controller, ControllerParams, Inputs, SignalParams};
use std::f64::consts::PI;
use table_physics::{Plant, PlantConfig, Specimen};

const N: usize = 32768;
const BINS: usize = 140;

/// Windowed spectra of the 50 %-overlapping segments, bins below 21 Hz.
fn spectra(x: &[f64]) -> Vec<Vec<Complex>> {
    let w: Vec<f64> = (0..N).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / N as f64).cos()).collect();
    (0..=(x.len() - N) / (N / 2))
        .map(|s| {
            let seg = &x[s * N / 2..s * N / 2 + N];
            let m = seg.iter().sum::<f64>() / N as f64;
            let v: Vec<Complex> = seg.iter().zip(&w).map(|(x, w)| Complex::new((x - m) * w, 0.0)).collect();
            forward_dft(&v)[..BINS].to_vec()
        })
        .collect()
}

/// Cross-spectral estimate of y/x at bin k.
fn ratio(x: &[f64], y: &[f64], k: usize) -> Complex {
    let (a, b) = (spectra(x), spectra(y));
    let sxy = a.iter().zip(&b).fold(Complex::ZERO, |acc, (p, q)| acc + p[k].conj() * q[k]);
    sxy.scale(1.0 / a.iter().map(|p| p[k].abs().powi(2)).sum::<f64>())
}

fn worst_db(a: &[f64], b: &[f64]) -> f64 {
    let psd = |x: &[f64]| -> Vec<f64> {
        let sp = spectra(x);
        (0..BINS).map(|k| sp.iter().map(|s| s[k].abs().powi(2)).sum()).collect()
    };
    let (pa, pb) = (psd(a), psd(b));
    (0..BINS)
        .filter(|&k| (0.5..=20.0).contains(&(k as f64 * 5000.0 / N as f64)))
        .map(|k| 10.0 * (pa[k] / pb[k]).log10())
        .fold(0.0f64, |w, d| if d.abs() > w.abs() { d } else { w })
}

struct Run {
    acc: Vec<f64>,
    force: Vec<f64>,
    estimate: Vec<f64>,
    vmax: f64,
}

/// One 40 s run; V_c scaled by `gain` and delayed by `alpha` of a sample (linear interpolation).
fn run(spec: Specimen, p: &ControllerParams, gain: f64, alpha: f64) -> Run {
    let mut c = Controller::new(p).unwrap();
    let mut observer = ForceCompensator::new(p).unwrap();
    let r = dob_control::signal::generate(&SignalParams { seed: 2005, ..Default::default() }).unwrap();
    let mut plant = Plant::new(&PlantConfig { specimen: spec, ..Default::default() }, 0.0).unwrap();
    let mut out = Run { acc: vec![], force: vec![], estimate: vec![], vmax: 0.0 };
    let mut previous = 0.0;
    for (k, &a) in r.iter().enumerate() {
        let o = plant.outputs(0.0);
        let u = Inputs::from_plant(a, &o);
        let s = observer.evaluate(u.cylinder_pressure, u.piston_displacement, u.table_acceleration, 0.0);
        observer.advance(&s);
        out.acc.push(o.table_acceleration);
        out.force.push(o.specimen_force);
        out.estimate.push(s.force);
        let y = c.step(&u, true);
        let vc = (1.0 - alpha) * y.dob_command + alpha * std::mem::replace(&mut previous, y.dob_command);
        let v = y.feedback_command + gain * vc;
        out.vmax = out.vmax.max(v.abs());
        plant.step(k as f64 * p.ts, p.ts, v, 0.0);
    }
    out
}

fn specimen(f: f64) -> Specimen {
    let k = 590.0 * (2.0 * PI * f).powi(2);
    Specimen::Linear { m_b: 590.0, k_b: k, c_b: 2.0 * 0.001 * (k * 590.0).sqrt() }
}

fn margin(p: &ControllerParams) -> f64 {
    let unstable = |g: f64| !(run(Specimen::None, p, g, 0.0).vmax < 8.0);
    let (mut lo, mut hi) = (1.0, 4.0);
    if unstable(lo) || !unstable(hi) {
        return if unstable(lo) { lo } else { hi };
    }
    for _ in 0..8 {
        let m = 0.5 * (lo + hi);
        *(if unstable(m) { &mut hi } else { &mut lo }) = m;
    }
    lo
}

fn polar(z: Complex) -> String {
    format!("{:.5}∠{:+.3}°", z.abs(), z.arg().to_degrees())
}

fn main() {
    let mut p = ControllerParams::default();
    p.compensator.kind = CompensatorKind::DobCorrected;
    let r = run(specimen(20.0), &p, 1.0, 0.0);
    let fc = ForceCompensator::new(&p).unwrap();
    for k in [128usize, 131] {
        let w = 2.0 * PI * k as f64 * 5000.0 / N as f64;
        let s = Complex::new(0.0, w);
        let qf = force_path_at(&p, s) * q_at(&q_factors(&p.compensator), s);
        println!(
            "{:.3} Hz: D̂/D = {}  Q·F discrete/continuous = {}  Q = {}",
            w / (2.0 * PI),
            polar(ratio(&r.force, &r.estimate, k)),
            polar(fc.response(w) / qf),
            polar(q_at(&q_factors(&p.compensator), s))
        );
    }
    for alpha in [-0.25, 0.0, 0.25, 0.5, 0.75] {
        let bare = run(Specimen::None, &p, 1.0, alpha);
        let db = worst_db(&run(specimen(20.0), &p, 1.0, alpha).acc, &bare.acc);
        println!("V_c delayed by {alpha} sample ({:+.2}° at 20 Hz): 20 Hz {db:+.2} dB", -alpha * 1.44);
    }
    for f in [110.0, 115.0, 120.0, 125.0, 130.0, 150.0] {
        p.compensator.corrected_q_f = f;
        let q = q_at(&q_factors(&p.compensator), Complex::new(0.0, 2.0 * PI * 20.0));
        let bare = run(Specimen::None, &p, 1.0, 0.0);
        let mut line = format!("B({f} Hz; 9, 4): Q(20 Hz) = {}", polar(q));
        for fs in [13.2, 14.3, 20.0] {
            line += &format!("  {fs} Hz {:+.2} dB", worst_db(&run(specimen(fs), &p, 1.0, 0.0).acc, &bare.acc));
        }
        println!("{line}  gain margin {:.2}", margin(&p));
    }
}
