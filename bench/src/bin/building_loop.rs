//! Runs `ShearBuilding::step` alone (no FMI) for profiling the building's
//! numerics, e.g.
//!
//! ```text
//! cargo build --profile profiling -p bench --bin building_loop
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*building_loop*steps*' \
//!     target/profiling/building_loop bouc-wen 4
//! callgrind_annotate callgrind.out.<pid>
//! ```
//!
//! Arguments: the building (`linear` or `bouc-wen`: ten 6.6 Hz storeys, the
//! Specimen FMU's defaults, linear or with its default Bouc–Wen law),
//! seconds to run (default 4), passes (default 1) and `random` for steps
//! drawn from [0.1, 0.2] ms (a variable-step master). The table's motion is
//! that of a recorded closed loop of the plant with the 6.6 Hz specimen
//! ([`bench::record`], DOB on), one sample per step whatever its length.
//! Prints the wall time per step of the fastest pass.

use bench::{plant, record, Specimen, H};
use std::time::{Duration, Instant};
use table_physics::{BaseMotion, Building, ShearBuilding, Storey, BOUC_WEN_DEFAULT, STOREY_6_6HZ};

#[inline(never)]
fn steps(b: &mut ShearBuilding, motion: &[BaseMotion], hs: Option<&[f64]>) -> Result<f64, String> {
    b.reset(0.0, motion[0]);
    let (mut sum, mut t) = (0.0, 0.0);
    for (k, m) in motion.iter().enumerate() {
        let h = hs.map_or(H, |hs| hs[k % hs.len()]);
        b.step(t, h, *m)?;
        sum += b.outputs(*m).base_force;
        t = match hs {
            None => (k + 1) as f64 * H,
            Some(_) => t + h,
        };
    }
    Ok(sum)
}

/// The table's motion at every step of a recorded closed loop.
fn table_motion(n: usize) -> Vec<BaseMotion> {
    let rec = record(Specimen::Linear6_6, true);
    let mut p = plant(Specimen::Linear6_6);
    (rec.commands.iter().take(n).enumerate())
        .map(|(k, &v)| {
            let o = p.outputs(0.0);
            p.step(k as f64 * H, H, v, 0.0);
            BaseMotion {
                displacement: o.table_displacement,
                velocity: o.table_velocity,
                acceleration: o.table_acceleration,
            }
        })
        .collect()
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || "usage: building_loop linear|bouc-wen [SECONDS] [PASSES] [random]".to_string();
    let hysteresis = match args.first().map(String::as_str) {
        Some("linear") => None,
        Some("bouc-wen") => Some(BOUC_WEN_DEFAULT),
        _ => return Err(usage()),
    };
    let (seconds, passes, hs) = bench::loop_args(&args, 4.0, usage)?;
    let motion = table_motion((seconds / H) as usize);
    let cfg = Building::uniform(10, Storey { hysteresis, ..STOREY_6_6HZ });
    let mut b = ShearBuilding::new(&cfg, 0.0, motion[0])?;
    let mut best = Duration::MAX;
    let mut check = 0.0;
    for _ in 0..passes.max(1) {
        let began = Instant::now();
        check = std::hint::black_box(steps(&mut b, &motion, hs.as_deref())?);
        best = best.min(began.elapsed());
    }
    println!(
        "{} steps, {:.1} ns per step (fastest of {passes} passes; check {check:e})",
        motion.len(),
        best.as_nanos() as f64 / motion.len() as f64
    );
    Ok(())
}
