//! The physics and the controller without FMI, and the built-in reference signal.
//!
//! The inputs are recorded first from a 40 s closed loop of `Plant` and
//! `Controller` (tuned preset, built-in reference), so that every benchmarked
//! step sees the values it sees in a real run.

use bench::{controller, plant, record, Specimen, H};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use dob_control::{signal, SignalParams};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn config() -> Criterion {
    Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3)).sample_size(50)
}

/// Times `iters` calls of `f(k)`, k running through a recording of `len`
/// samples and starting over at 0 (where `f` resets its state) after the end.
fn cyclic(iters: u64, len: usize, mut f: impl FnMut(usize)) -> Duration {
    let began = Instant::now();
    let mut k = 0;
    for _ in 0..iters {
        f(k);
        k += 1;
        if k == len {
            k = 0;
        }
    }
    began.elapsed()
}

fn physics(c: &mut Criterion) {
    let mut g = c.benchmark_group("physics");
    for s in Specimen::ALL {
        let rec = record(s, true);
        let n = rec.commands.len();
        let mut p = plant(s);
        g.bench_with_input(BenchmarkId::new("Plant::step", s.name()), &(), |b, _| {
            b.iter_custom(|iters| {
                let p = &mut p;
                cyclic(iters, n, |k| {
                    if k == 0 {
                        p.reset(0.0);
                    }
                    black_box(p.step(k as f64 * H, H, rec.commands[k], 0.0));
                })
            })
        });
    }
    let rec = record(Specimen::Linear6_6, true);
    let mut p = plant(Specimen::Linear6_6);
    for &v in &rec.commands[..5000] {
        let t = p.time();
        p.step(t, H, v, 0.0);
    }
    g.bench_function("Plant::outputs", |b| b.iter(|| black_box(&p).outputs(black_box(0.0))));
    g.finish();
}

fn control(c: &mut Criterion) {
    let mut g = c.benchmark_group("control");
    for dob in [true, false] {
        let rec = record(Specimen::Linear6_6, dob);
        let n = rec.inputs.len();
        let id = if dob { "dob_on" } else { "dob_off" };
        let mut ctrl = controller();
        g.bench_with_input(BenchmarkId::new("Controller::step", id), &(), |b, _| {
            b.iter_custom(|iters| {
                let ctrl = &mut ctrl;
                cyclic(iters, n, |k| {
                    if k == 0 {
                        ctrl.reset();
                    }
                    black_box(ctrl.step(&rec.inputs[k], dob));
                })
            })
        });
        if dob {
            g.bench_function("Controller::output", |b| {
                b.iter(|| black_box(&ctrl).output(black_box(&rec.inputs[1000]), true))
            });
        }
    }
    g.finish();
}

fn reference_signal(c: &mut Criterion) {
    let mut g = c.benchmark_group("signal");
    g.sample_size(10);
    let p = SignalParams::default();
    g.bench_function("generate_40s", |b| {
        b.iter(|| black_box(signal::generate(black_box(&p)).expect("default signal")))
    });
    g.finish();
}

criterion_group! { name = benches; config = config(); targets = physics, control, reference_signal }
criterion_main!(benches);
