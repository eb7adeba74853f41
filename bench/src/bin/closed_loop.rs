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
//! variable-step master's). Prints the wall time per step.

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

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || "usage: closed_loop SPECIMEN dob|nodob STEPS [gs|scalar|recording|plant|plant-random]".to_string();
    let specimen = args.first().and_then(|s| Specimen::from_name(s)).ok_or_else(usage)?;
    let dob = args.get(1).map(|s| s == "dob").ok_or_else(usage)?;
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).ok_or_else(usage)?;
    let f: fn(&mut ClosedLoop) = match args.get(3).map(String::as_str) {
        None | Some("gs") => ClosedLoop::gauss_seidel,
        Some("scalar") => ClosedLoop::gauss_seidel_scalar,
        Some("recording") => ClosedLoop::gauss_seidel_recording,
        Some("plant") => ClosedLoop::plant_step,
        Some("plant-random") => |_: &mut ClosedLoop| {},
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
