//! Exactness of the discretisation: step-size independence, convergence of
//! an independent RK4 integration towards it, and save/restore.

mod common;

use common::{absolute, command, rel_err, rk4, Abs};
use table_physics::{Plant, PlantConfig, Specimen, DEGRADING_SCENARIO, SPECIMEN_6_6HZ, TABLE1};

/// Input chunk length: inputs are held over 1 ms chunks, and every stepping
/// pattern below cuts each chunk differently.
const CHUNK: f64 = 1e-3;

/// External force for the `External` specimen, held per chunk [N].
fn force(k: usize) -> f64 {
    2000.0 * (0.037 * k as f64).sin()
}

/// Runs `n_chunks` chunks from t0, cutting chunk k into pieces given as
/// fractions by `cut(k)`; returns the absolute state at every chunk end.
fn run(spec: Specimen, t0: f64, n_chunks: usize, cut: &dyn Fn(usize) -> Vec<f64>) -> Vec<Abs> {
    let cfg = PlantConfig { specimen: spec, ..Default::default() };
    let mut pl = Plant::new(&cfg, t0).unwrap();
    let mut t = t0;
    let mut out = Vec::with_capacity(n_chunks);
    for k in 0..n_chunks {
        let (v, f) = (command(k as f64 * CHUNK), force(k));
        for frac in cut(k) {
            let h = frac * CHUNK;
            assert!(pl.step(t, h, v, f).events.is_empty());
            t += h;
        }
        out.push(absolute(&pl));
    }
    out
}

/// Irregular cuts: 1 to 3 pieces of pseudo-random length, sometimes a 1e-9
/// sliver, never the same twice in a row.
fn irregular(k: usize) -> Vec<f64> {
    let u = ((k * 7919) % 997) as f64 / 997.0;
    match k % 4 {
        0 => vec![1.0],
        1 => vec![0.1 + 0.8 * u, 0.9 - 0.8 * u],
        2 => vec![1e-6, 0.3 * u + 0.2, 0.8 - 0.3 * u - 1e-6],
        _ => vec![0.25 * u + 0.05, 0.5, 0.45 - 0.25 * u],
    }
}

#[test]
fn trajectory_does_not_depend_on_step_size() {
    // Exact discretisation: the only differences are rounding, accumulated
    // over the run. The brief asks 1e-10; measured ≈ 1e-13 (see report).
    const TOL: f64 = 1e-10;
    for (spec, t0, n) in [
        (SPECIMEN_6_6HZ.specimen(), 0.0, 400),
        (Specimen::External, 0.0, 400),
        // Across the start of the drift at 8 s (kink of K_b(t)).
        (DEGRADING_SCENARIO, 7.8, 400),
    ] {
        let one = run(spec, t0, n, &|_| vec![1.0]);
        let fifth = run(spec, t0, n, &|_| vec![0.2; 5]);
        let twentieth = run(spec, t0, n, &|_| vec![0.05; 20]);
        let irr = run(spec, t0, n, &irregular);
        let e = [rel_err(&one, &fifth), rel_err(&one, &twentieth), rel_err(&one, &irr)];
        println!("{spec:?}: 1 ms vs 0.2 ms / 0.05 ms / irregular: {}", common::sci(&e));
        assert!(e.iter().all(|&e| e < TOL), "{e:?}");
    }
}

/// RK4 with `n` steps per 0.2 ms sample, input held per sample.
fn rk4_run(spec: &Specimen, n: usize, samples: usize, ts: f64) -> Vec<Abs> {
    let mut z = [0.0; 9];
    let mut out = Vec::with_capacity(samples);
    let h = ts / n as f64;
    for k in 0..samples {
        let v = command(k as f64 * ts);
        for i in 0..n {
            z = rk4(&TABLE1, spec, (k * n + i) as f64 * h, &z, h, v, 0.0);
        }
        out.push(z);
    }
    out
}

#[test]
fn rk4_converges_to_exact_solution_at_fourth_order() {
    // If both the exponential discretisation and the independent RK4 code
    // implement eqs (1)-(7), the RK4 error against the exponential solution
    // shrinks by 2⁴ = 16 per halving of its step, down to rounding.
    let spec = SPECIMEN_6_6HZ.specimen();
    let ts = 2e-4;
    let samples = 1000; // 0.2 s: every mode has rung several times
    let cfg = PlantConfig { specimen: spec, ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    let exact: Vec<Abs> = (0..samples)
        .map(|k| {
            pl.step(k as f64 * ts, ts, command(k as f64 * ts), 0.0);
            absolute(&pl)
        })
        .collect();
    let errs: Vec<f64> = [1, 2, 4, 8].iter().map(|&n| rel_err(&exact, &rk4_run(&spec, n, samples, ts))).collect();
    println!("RK4 error vs exact, 1/2/4/8 steps per 0.2 ms: {}", common::sci(&errs));
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        println!("  ratio {ratio:.2}");
        // Asymptotic ratio 16; ±20 % allows the next term of the error series.
        assert!((13.0..19.5).contains(&ratio), "ratio {ratio}");
    }
    // At 8 steps per sample RK4 itself agrees with the exact solution to
    // ≈ 1e-8 (its own truncation error), which bounds any error of the
    // exponential solution too.
    assert!(errs[3] < 1e-7);
}

#[test]
fn restored_state_continues_bit_for_bit() {
    let cfg = PlantConfig { specimen: DEGRADING_SCENARIO, ..Default::default() };
    let mut a = Plant::new(&cfg, 7.95).unwrap();
    let mut t = 7.95;
    for k in 0..250 {
        a.step(t, 2e-4, command(t), 0.0);
        t += 2e-4;
        if k == 100 {
            // Serialised without its cache, like FMU state.
            let bytes = postcard::to_stdvec(&a).unwrap();
            let mut b: Plant = postcard::from_bytes(&bytes).unwrap();
            let mut c = a.clone();
            let mut tb = t;
            for _ in 0..400 {
                b.step(tb, 2e-4, command(tb), 0.0);
                c.step(tb, 2e-4, command(tb), 0.0);
                tb += 2e-4;
            }
            let mut tb2 = t;
            let mut a2 = a.clone();
            for _ in 0..400 {
                a2.step(tb2, 2e-4, command(tb2), 0.0);
                tb2 += 2e-4;
            }
            assert_eq!(b.state(), a2.state());
            assert_eq!(c.state(), a2.state());
            assert_eq!(b.time(), a2.time());
        }
    }
}

#[test]
fn huge_tiny_and_jittered_steps() {
    // The same held command over 1.2 s, advanced (a) in 0.2 ms steps, (b) in
    // 0.3 ms steps (not a multiple of the internal step), (c) in 0.2 ms steps
    // whose size jitters by ±1e-12 relative (a master computing h from time
    // differences) with 1e-13 s steps mixed in, compared every 0.6 ms; and
    // (d) in a single 1.2 s step, compared at the end. All agree to rounding
    // (bound 1e-10, measured ≈ 1e-12).
    let cfg = PlantConfig { specimen: SPECIMEN_6_6HZ.into(), ..Default::default() };
    let v = 0.3;
    let traj = |steps: &dyn Fn(usize) -> Vec<f64>| {
        let mut pl = Plant::new(&cfg, 0.0).unwrap();
        let mut t = 0.0;
        (0..2000)
            .map(|k| {
                for h in steps(k) {
                    pl.step(t, h, v, 0.0);
                    t += h;
                }
                absolute(&pl)
            })
            .collect::<Vec<Abs>>()
    };
    let a = traj(&|_| vec![2e-4; 3]);
    let b = traj(&|_| vec![3e-4; 2]);
    let c = traj(&|k| {
        let j = 1e-12 * 2e-4 * ((k % 3) as f64 - 1.0);
        if k % 100 == 7 {
            vec![2e-4 + j, 1e-13, 2e-4 - 1e-13, 2e-4 - j]
        } else {
            vec![2e-4 + j, 2e-4, 2e-4 - j]
        }
    });
    let mut d = Plant::new(&cfg, 0.0).unwrap();
    d.step(0.0, 1.2, v, 0.0);
    let mut d_end = a.clone();
    *d_end.last_mut().unwrap() = absolute(&d);
    let e = [rel_err(&a, &b), rel_err(&a, &c), rel_err(&a, &d_end)];
    println!("0.3 ms / jittered+tiny / one 1.2 s step vs 0.2 ms steps: {}", common::sci(&e));
    assert!(e.iter().all(|&e| e < 1e-10), "{e:?}");
}

/// The hysteretic specimens under irregular steps (each sub-step of a new
/// length goes by the Taylor series of the balanced model instead of a new
/// exponential) follow the fixed-step trajectory to the integrator's own
/// truncation error: fourth order, 4e-9 of the peak at 0.125 ms
/// (tests/bouc_wen.rs), so 1e-6 bounds it with room for the cuts' larger
/// pieces (up to 0.9 ms chunks cut into sub-steps of at most 0.2 ms).
#[test]
fn hysteretic_specimens_under_irregular_steps() {
    use table_physics::{BoucWen, EnergyDamage, BOUC_WEN_DEFAULT, ENERGY_DAMAGE_DEFAULT};
    let (m_b, k_b, c_b) = (SPECIMEN_6_6HZ.m_b, SPECIMEN_6_6HZ.k_b, SPECIMEN_6_6HZ.c_b);
    let law = BoucWen { yield_displacement: 2e-5, ..BOUC_WEN_DEFAULT };
    let damage = EnergyDamage { energy_ref: 1e-3, ..ENERGY_DAMAGE_DEFAULT };
    for spec in [Specimen::BoucWen { m_b, k_b, c_b, law }, Specimen::EnergyDegrading { m_b, k_b, c_b, damage }] {
        let fifth = run(spec, 0.0, 400, &|_| vec![0.2; 5]);
        let irr = run(spec, 0.0, 400, &irregular);
        let e = rel_err(&fifth, &irr);
        println!("{spec:?}: 0.2 ms vs irregular: {e:e}");
        assert!(e < 1e-6, "{e:e}");
    }
}
