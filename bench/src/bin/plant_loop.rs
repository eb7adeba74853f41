//! Runs `Plant::step` alone (no FMI) for profiling the physics, e.g.
//!
//! ```text
//! cargo build --profile profiling -p bench --bin plant_loop
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*plant_loop*steps*' \
//!     target/profiling/plant_loop bouc-wen 10
//! callgrind_annotate callgrind.out.<pid>
//! ```
//!
//! Arguments: specimen (as `closed_loop`), seconds of the test to run
//! (default 40), passes (default 1) and `random` for steps drawn from [0.1, 0.2] ms
//! (a variable-step master). The valve commands are those of a
//! recorded closed loop ([`bench::record`], DOB on), so every step sees what
//! it sees in a real run. Prints the wall time per step of the fastest pass
//! and the plant's outputs at the end, to the last bit: two builds that print
//! the same ones stepped alike.

use bench::{plant, record, Specimen, H};
use std::time::{Duration, Instant};
use table_physics::Plant;

#[inline(never)]
fn steps(p: &mut Plant, commands: &[f64], hs: Option<&[f64]>) -> f64 {
    p.reset(0.0);
    let (mut sum, mut t) = (0.0, 0.0);
    for (k, &v) in commands.iter().enumerate() {
        let h = hs.map_or(H, |hs| hs[k % hs.len()]);
        sum += p.step(t, h, v, 0.0).valve_command_applied;
        t = match hs {
            None => (k + 1) as f64 * H,
            Some(_) => t + h,
        };
    }
    sum
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || "usage: plant_loop SPECIMEN [SECONDS] [PASSES] [random]".to_string();
    let specimen = args.first().and_then(|s| Specimen::from_name(s)).ok_or_else(usage)?;
    let (seconds, passes, hs) = bench::loop_args(&args, 40.0, usage)?;
    let rec = record(specimen, true);
    let n = ((seconds / H) as usize).min(rec.commands.len());
    let mut p = plant(specimen);
    let mut best = Duration::MAX;
    let mut check = 0.0;
    for _ in 0..passes.max(1) {
        let began = Instant::now();
        check = std::hint::black_box(steps(&mut p, &rec.commands[..n], hs.as_deref()));
        best = best.min(began.elapsed());
    }
    let o = p.outputs(0.0);
    println!(
        "{n} steps, {:.1} ns per step (fastest of {passes} passes; check {check:e}; at the end table acceleration \
         {:e} m/s2, piston displacement {:e} m, cylinder pressure {:e} Pa, specimen force {:e} N)",
        best.as_nanos() as f64 / n as f64,
        o.table_acceleration,
        o.piston_displacement,
        o.cylinder_pressure,
        o.specimen_force
    );
    Ok(())
}
