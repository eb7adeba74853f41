//! Bit-identity check of two builds: runs a 1 s closed loop of the packaged
//! FMUs (or of FMUs unpacked elsewhere) in several scenarios and prints one
//! FNV-1a digest of every real output's bits per scenario.
//!
//! ```text
//! cargo run --release -p bench --bin trace                       # target/fmu/*.fmu
//! cargo run --release -p bench --bin trace -- OLD/ShakingTable OLD/DobController
//! ```
//!
//! Two builds give bit-identical results exactly when the printed lines agree.

use bench::{Scenario, Specimen, Value, H};
use std::path::Path;

fn scenarios() -> Vec<(Scenario, f64)> {
    let mut v: Vec<(Scenario, f64)> = Specimen::ALL.iter().map(|&s| (Scenario::new(s, true), H)).collect();
    // The drift inside the second: its kinks, the Hermite force, both ends.
    assert_eq!(v[4].0.specimen, Specimen::Degrading);
    v[4].0.extra =
        vec![("plant", "degrading_t_start", Value::Real(0.2)), ("plant", "degrading_t_end", Value::Real(0.8))];
    v.push((Scenario::new(Specimen::None, false), H));
    v.push((Scenario::new(Specimen::Linear6_6, false), H));
    // Five controller samples and five plant sub-steps per communication step.
    v.push((Scenario::new(Specimen::Linear6_6, true), 1e-3));
    let mut noisy = Scenario::new(Specimen::Linear3_9, true);
    noisy.extra = vec![
        ("plant", "accelerometer_noise_std", Value::Real(0.02)),
        ("plant", "accelerometer_drift_rate", Value::Real(0.01)),
        ("controller", "reference_seed", Value::Integer(7)),
    ];
    v.push((noisy, H));
    v
}

fn fnv1a(values: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let owned;
    let (plant, controller) = match args.as_slice() {
        [] => bench::packaged()?,
        [p, c] => {
            owned =
                (bench::unpacked_at(Path::new(p), "ShakingTable")?, bench::unpacked_at(Path::new(c), "DobController")?);
            (&owned.0, &owned.1)
        }
        _ => return Err("usage: trace [PLANT_DIR CONTROLLER_DIR]".into()),
    };
    // With TRACE_DUMP=DIR, the rows are also written to DIR/<scenario index>.f64
    // (16 little-endian f64 per point), to locate a difference.
    let dump = std::env::var_os("TRACE_DUMP").map(std::path::PathBuf::from);
    for (i, (sc, h)) in scenarios().into_iter().enumerate() {
        let steps = (1.0 / h).round() as u64;
        let rows = bench::trace(plant, controller, &sc, h, steps)?;
        if let Some(dir) = &dump {
            let bytes: Vec<u8> = rows.iter().flat_map(|v| v.to_le_bytes()).collect();
            std::fs::create_dir_all(dir)
                .and_then(|()| std::fs::write(dir.join(format!("{i}.f64")), bytes))
                .map_err(|e| e.to_string())?;
        }
        let last = &rows[rows.len() - 16..];
        println!("{:<24} h={h:<7} {:016x}  last: a_t={:+.6e} V_e={:+.6e}", sc.name(), fnv1a(&rows), last[2], last[10]);
    }
    Ok(())
}
