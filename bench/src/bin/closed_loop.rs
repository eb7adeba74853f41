//! Runs the closed loop of the packaged FMUs for profiling, e.g.
//!
//! ```text
//! cargo build --profile profiling -p bench --bin closed_loop
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*closed_loop*steps*' \
//!     target/profiling/closed_loop linear-6.6Hz dob 100000
//! callgrind_annotate callgrind.out.<pid>
//! ```
//!
//! Arguments: specimen (none, linear-3.9Hz, linear-6.6Hz, linear-13.2Hz,
//! degrading, external), `dob` or `nodob`, number of steps, and optionally the
//! call pattern `gs` (default), `scalar` or `recording` (see `bench::ClosedLoop`),
//! or `plant` (the plant's fmi2DoStep alone, its inputs held) and
//! `plant-random` (the same with steps drawn from [0.1, 0.2] ms, as a
//! variable-step master's). Prints the wall time per step. `plant-ratio`
//! times both on two instances in alternating chunks of 2000 steps (STEPS
//! in all for each), so that the machine's drift falls on both alike, and
//! writes the medians to target/bench/variable_step_ratio-SPECIMEN.json.

use bench::{random_steps, ClosedLoop, Scenario, Specimen};

#[inline(never)]
fn steps(lp: &mut ClosedLoop, n: u64, f: fn(&mut ClosedLoop)) {
    for _ in 0..n {
        if lp.remaining() == 0 {
            lp.rewind();
        }
        f(lp);
    }
}

/// The plant's fmi2DoStep with the steps `hs` in turn.
#[inline(never)]
fn random_steps_of_plant(lp: &mut ClosedLoop, n: u64, hs: &[f64]) {
    lp.time_variable_steps(n, hs);
}

/// The plant's fmi2DoStep with random against fixed steps, in alternating
/// chunks on two instances; prints and records the medians.
fn ratio(specimen: Specimen, dob: bool, n: u64) -> Result<(), String> {
    const CHUNK: u64 = 2000;
    let sc = Scenario::new(specimen, dob);
    let (mut fixed, mut random) = (ClosedLoop::packaged(&sc)?, ClosedLoop::packaged(&sc)?);
    fixed.advance_to(5000)?;
    random.advance_to(5000)?;
    let hs = random_steps();
    let mut at = (0, 0.0);
    // The first chunks fill the random instance's quanta: left out, as a
    // long run amortizes them.
    random.variable_steps_chunk(hs.len() as u64, &hs, &mut at);
    let (mut per_fixed, mut per_random, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..(n / CHUNK).max(1) {
        let f = fixed.time(CHUNK, ClosedLoop::plant_step).as_nanos() as f64 / CHUNK as f64;
        let r = random.variable_steps_chunk(CHUNK, &hs, &mut at).as_nanos() as f64 / CHUNK as f64;
        per_fixed.push(f);
        per_random.push(r);
        ratios.push(r / f);
    }
    fixed.check()?;
    random.check()?;
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (f, r, k) = (median(&mut per_fixed), median(&mut per_random), median(&mut ratios));
    let (lo, hi) = (ratios[ratios.len() / 4], ratios[3 * ratios.len() / 4]);
    println!(
        "{}: fixed {f:.1} ns, random {r:.1} ns per step; ratio median {k:.2} (quartiles {lo:.2}-{hi:.2}) over {} chunk pairs",
        specimen.name(),
        ratios.len()
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench");
    let _ = std::fs::create_dir_all(&dir);
    let json = format!(
        "{{\"fixed_ns\": {f}, \"random_ns\": {r}, \"ratio\": {k}, \"ratio_q1\": {lo}, \"ratio_q3\": {hi}, \"chunks\": {}}}\n",
        ratios.len()
    );
    std::fs::write(dir.join(format!("variable_step_ratio-{}.json", specimen.name())), json).map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || {
        "usage: closed_loop SPECIMEN dob|nodob STEPS [gs|scalar|recording|plant|plant-random|plant-ratio]".to_string()
    };
    let specimen = args.first().and_then(|s| Specimen::from_name(s)).ok_or_else(usage)?;
    let dob = args.get(1).map(|s| s == "dob").ok_or_else(usage)?;
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).ok_or_else(usage)?;
    let f: fn(&mut ClosedLoop) = match args.get(3).map(String::as_str) {
        None | Some("gs") => ClosedLoop::gauss_seidel,
        Some("scalar") => ClosedLoop::gauss_seidel_scalar,
        Some("recording") => ClosedLoop::gauss_seidel_recording,
        Some("plant") => ClosedLoop::plant_step,
        Some("plant-random") => |_: &mut ClosedLoop| {},
        Some("plant-ratio") => return ratio(specimen, dob, n),
        Some(_) => return Err(usage()),
    };
    let mut lp = ClosedLoop::packaged(&Scenario::new(specimen, dob))?;
    let plant_alone = matches!(args.get(3).map(String::as_str), Some("plant" | "plant-random"));
    if plant_alone {
        // From 1 s into the closed loop, as the criterion benchmarks.
        lp.advance_to(5000)?;
    }
    let began = std::time::Instant::now();
    if args.get(3).map(String::as_str) == Some("plant-random") {
        random_steps_of_plant(&mut lp, n, &random_steps());
    } else {
        steps(&mut lp, n, f);
    }
    let wall = began.elapsed();
    lp.check()?;
    println!("{} steps, {:.1} ns per step", n, wall.as_nanos() as f64 / n as f64);
    Ok(())
}
