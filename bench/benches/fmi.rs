//! The packaged FMUs through their C ABI (fmi-rs importer → exported fmi2*
//! functions): per-call costs and the Gauss–Seidel closed loop, made by the
//! runner's master (`runner::master::Stepper`). See `bench/src/lib.rs` for
//! the exact calls of one closed-loop step.
//!
//! Every figure is per call (or per closed-loop step of 0.2 ms). Stepping
//! benchmarks run in windows of at most 40 s of simulated time, rewound with
//! fmi2SetFMUstate (not timed), so the built-in reference never runs out.

use bench::{ClosedLoop, RunnerMaster, Scenario, Specimen};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;

fn config() -> Criterion {
    Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3)).sample_size(50)
}

fn loop_at(sc: &Scenario, n: u64) -> ClosedLoop {
    let mut lp = ClosedLoop::packaged(sc).unwrap_or_else(|e| panic!("{}: {e}", sc.name()));
    lp.advance_to(n).unwrap_or_else(|e| panic!("{}: {e}", sc.name()));
    lp
}

/// 1 s into the run: a state with everything in motion.
const ONE_SECOND: u64 = 5000;

fn plant_calls(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant");
    let mut lp = loop_at(&Scenario::new(Specimen::Linear6_6, true), ONE_SECOND);
    g.bench_function("getReal_4", |b| b.iter_custom(|n| lp.time(n, ClosedLoop::plant_get)));
    g.bench_function("setReal_1", |b| b.iter_custom(|n| lp.time(n, ClosedLoop::plant_set)));
    // A get after a set: the outputs are recomputed (Model::calculate).
    g.bench_function("setReal_1+getReal_4", |b| {
        b.iter_custom(|n| {
            lp.time(n, |lp| {
                lp.plant_set();
                lp.plant_get();
            })
        })
    });
    lp.check().unwrap();
    drop(lp);
    for s in Specimen::ALL {
        let mut lp = loop_at(&Scenario::new(s, true), ONE_SECOND);
        g.bench_with_input(BenchmarkId::new("doStep", s.name()), &(), |b, _| {
            b.iter_custom(|n| lp.time(n, ClosedLoop::plant_step))
        });
        lp.check().unwrap();
    }
    g.finish();
}

fn controller_calls(c: &mut Criterion) {
    let mut g = c.benchmark_group("controller");
    let mut lp = loop_at(&Scenario::new(Specimen::Linear6_6, true), ONE_SECOND);
    g.bench_function("setReal_4", |b| b.iter_custom(|n| lp.time(n, ClosedLoop::controller_set)));
    g.bench_function("setReal_4+getReal_1", |b| {
        b.iter_custom(|n| {
            lp.time(n, |lp| {
                lp.controller_set();
                lp.controller_get();
            })
        })
    });
    lp.check().unwrap();
    drop(lp);
    for dob in [true, false] {
        let mut lp = loop_at(&Scenario::new(Specimen::Linear6_6, dob), ONE_SECOND);
        let id = if dob { "dob_on" } else { "dob_off" };
        g.bench_with_input(BenchmarkId::new("doStep", id), &(), |b, _| {
            b.iter_custom(|n| lp.time(n, ClosedLoop::controller_step))
        });
        lp.check().unwrap();
    }
    g.finish();
}

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop");
    let mut scenarios: Vec<Scenario> = Specimen::ALL.iter().map(|&s| Scenario::new(s, true)).collect();
    scenarios.push(Scenario::new(Specimen::None, false));
    for sc in &scenarios {
        let mut lp = loop_at(sc, 0);
        g.bench_with_input(BenchmarkId::new("gauss_seidel", sc.name()), &(), |b, _| {
            b.iter_custom(|n| lp.time(n, ClosedLoop::gauss_seidel))
        });
        lp.check().unwrap();
    }
    let sc = Scenario::new(Specimen::Linear6_6, true);
    let mut lp = loop_at(&sc, 0);
    g.bench_with_input(BenchmarkId::new("gauss_seidel_scalar", sc.name()), &(), |b, _| {
        b.iter_custom(|n| lp.time(n, ClosedLoop::gauss_seidel_scalar))
    });
    g.bench_with_input(BenchmarkId::new("gauss_seidel_recording", sc.name()), &(), |b, _| {
        b.iter_custom(|n| lp.time(n, ClosedLoop::gauss_seidel_recording))
    });
    lp.check().unwrap();
    // The runner's own master over the same FMUs (what `shaketable run` costs per step).
    for sc in [Scenario::new(Specimen::Linear6_6, true), Scenario::new(Specimen::None, false)] {
        let m = RunnerMaster::new(&sc).unwrap_or_else(|e| panic!("{}: {e}", sc.name()));
        g.bench_with_input(BenchmarkId::new("runner_master", sc.name()), &(), |b, _| {
            b.iter_custom(|n| m.time(n).unwrap_or_else(|e| panic!("{}: {e}", sc.name())))
        });
    }
    g.finish();
}

/// fmi2GetFMUstate and fmi2SetFMUstate of each FMU, 1 s into the run, and
/// the serialized sizes (written to target/bench/state_sizes.json).
fn states(c: &mut Criterion) {
    let mut g = c.benchmark_group("states");
    let mut sizes = Vec::new();
    for sc in [Scenario::new(Specimen::Linear6_6, true), Scenario::new(Specimen::BoucWen, true)] {
        let mut lp = loop_at(&sc, ONE_SECOND);
        for (which, fmu) in [(0, "plant"), (1, "controller")] {
            g.bench_function(BenchmarkId::new(format!("getFMUstate/{fmu}"), sc.name()), |b| {
                b.iter(|| lp.get_state(which))
            });
            g.bench_function(BenchmarkId::new(format!("setFMUstate/{fmu}"), sc.name()), |b| {
                b.iter(|| lp.set_state(which))
            });
            sizes.push(format!("\"{fmu}/{}\": {}", sc.name(), lp.serialized_size(which).unwrap()));
        }
        lp.check().unwrap();
    }
    // After 20,000 steps of a variable-step master, which leave a few hundred
    // quantized exponentials in the plant's cache: a state shares them.
    let sc = Scenario::new(Specimen::BoucWen, true);
    let mut lp = loop_at(&sc, ONE_SECOND);
    lp.variable_steps_chunk(20_000, &bench::random_steps(), &mut (0, 0.0));
    g.bench_function(BenchmarkId::new("getFMUstate/plant-after-random-steps", sc.name()), |b| {
        b.iter(|| lp.get_state(0))
    });
    g.bench_function(BenchmarkId::new("setFMUstate/plant-after-random-steps", sc.name()), |b| {
        b.iter(|| lp.set_state(0))
    });
    lp.check().unwrap();
    g.finish();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench");
    let _ = std::fs::create_dir_all(&dir);
    std::fs::write(dir.join("state_sizes.json"), format!("{{{}}}\n", sizes.join(", "))).unwrap();
}

/// The plant's doStep with a fixed step and with steps drawn at random from
/// [0.1, 0.2] ms (a variable-step master), same state, same input.
fn variable_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("variable_step");
    let hs = bench::random_steps();
    for s in [Specimen::Linear6_6, Specimen::BoucWen, Specimen::External] {
        let mut lp = loop_at(&Scenario::new(s, true), ONE_SECOND);
        g.bench_function(BenchmarkId::new("fixed", s.name()), |b| {
            b.iter_custom(|n| lp.time(n, ClosedLoop::plant_step))
        });
        g.bench_function(BenchmarkId::new("random", s.name()), |b| b.iter_custom(|n| lp.time_variable_steps(n, &hs)));
        lp.check().unwrap();
    }
    g.finish();
}

criterion_group! { name = benches; config = config(); targets = plant_calls, controller_calls, closed_loop, states, variable_step }
criterion_main!(benches);
