//! The FMI cross-check artefacts of each FMU (FMI-CROSS-CHECK-RULES.md §9.1.4
//! and appendix B), under `crosscheck/<modelIdentifier>/`:
//!
//! - `<id>_in.csv`: the input signals (every input of the modelDescription.xml),
//! - `<id>_ref.opt`: StartTime, StopTime, StepSize, RelTol (and the output
//!   interval of the reference),
//! - `<id>_ref.csv`: the reference result, produced by this harness as the
//!   master (the same algorithm as fmpy's co-simulation loop: inputs applied at
//!   t_n, fmi2DoStep(t_n, h), outputs recorded at t_n+1 = (n+1)·h).
//!
//! This test regenerates them in memory and checks the committed files: the
//! inputs byte for byte, the reference within 1e-12 of its peak, and the
//! format rules. `CONFORMANCE_WRITE_CROSSCHECK=1` (re)writes the files.
//! tests/python/test_conformance.py re-simulates each with fmpy from the
//! files alone and compares.

use conformance::*;
use std::fmt::Write;

struct Setup {
    fmu: &'static Fmu,
    stop: f64,
    /// Every `thin`-th communication point goes into the reference file.
    thin: u64,
    outputs: &'static [&'static str],
}

const STEP: f64 = 2e-4;
const REL_TOL: f64 = 1e-6;

fn setups() -> [Setup; 3] {
    [
        Setup {
            fmu: Fmu::plant(),
            stop: 2.0,
            thin: 5,
            outputs: &[
                "table_displacement",
                "table_velocity",
                "table_acceleration",
                "piston_displacement",
                "cylinder_pressure",
                "valve_flow",
            ],
        },
        Setup {
            fmu: Fmu::controller(),
            stop: 1.0,
            thin: 5,
            outputs: &[
                "valve_command",
                "displacement_reference",
                "disturbance_estimate",
                "dob_command",
                "acceleration_reference_used",
                "feedback_command",
            ],
        },
        // Default parameters (one linear storey); the inputs are the table motion
        // of `table_motion` (displacement, velocity and acceleration of one signal).
        Setup {
            fmu: Fmu::specimen(),
            stop: 2.0,
            thin: 5,
            outputs: &[
                "base_force",
                "storey_drift_1",
                "storey_force_1",
                "floor_displacement_1",
                "floor_acceleration_1",
            ],
        },
    ]
}

fn inputs(fmu: &Fmu) -> Vec<(String, u32)> {
    fmu.variables()
        .filter(|v| v.causality == fmi_rs::model_description::fmi2::Causality::Input)
        .map(|v| (v.name.clone(), v.valueReference))
        .collect()
}

/// (in.csv, ref.opt, ref.csv)
fn generate(s: &Setup) -> (String, String, String) {
    let fmu = s.fmu;
    let n_steps = (s.stop / STEP).round() as u64;
    let ins = inputs(fmu);
    // Inputs at every communication point.
    let mut in_csv = String::from("\"time\"");
    for (n, _) in &ins {
        write!(in_csv, ",\"{n}\"").unwrap();
    }
    in_csv.push('\n');
    let grid: Vec<f64> = (0..=n_steps).map(|n| n as f64 * STEP).collect();
    let value = |name: &str, t: f64| input_value(fmu.model_identifier, name, t);
    for &t in &grid {
        write!(in_csv, "{t:?}").unwrap();
        for (n, _) in &ins {
            write!(in_csv, ",{:?}", value(n, t)).unwrap();
        }
        in_csv.push('\n');
    }
    let opt = format!(
        "StartTime, 0.0\nStopTime, {:?}\nStepSize, {STEP:?}\nRelTol, {REL_TOL:?}\nOutputIntervalLength, {:?}\n",
        s.stop,
        STEP * s.thin as f64
    );
    // The master.
    let i = Instance::new(fmu, "crosscheck");
    let in_vrs: Vec<u32> = ins.iter().map(|(_, vr)| *vr).collect();
    let apply = |i: &Instance, t: f64| {
        let xs: Vec<f64> = ins.iter().map(|(n, _)| value(n, t)).collect();
        assert_eq!(i.set_reals(&in_vrs, &xs), OK, "{}", i.last());
    };
    assert_eq!(i.setup_experiment(Some(REL_TOL), 0.0, Some(s.stop)), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    apply(&i, 0.0);
    assert_eq!(i.exit_initialization_mode(), OK, "{}", i.last());
    let out_vrs: Vec<u32> = s.outputs.iter().map(|n| fmu.vr(n)).collect();
    let mut ref_csv = String::from("\"time\"");
    for n in s.outputs {
        write!(ref_csv, ",\"{n}\"").unwrap();
    }
    ref_csv.push('\n');
    let record = |csv: &mut String, i: &Instance, t: f64| {
        let (st, y) = i.get_reals(&out_vrs);
        assert_eq!(st, OK);
        write!(csv, "{t:?}").unwrap();
        for v in y {
            write!(csv, ",{v:?}").unwrap();
        }
        csv.push('\n');
    };
    record(&mut ref_csv, &i, 0.0);
    for n in 0..n_steps {
        let t = grid[n as usize];
        apply(&i, t);
        let st = i.do_step(t, STEP);
        assert!(st <= WARNING, "{}: fmi2DoStep at {t}: {}", fmu.model_identifier, i.last());
        if (n + 1) % s.thin == 0 {
            record(&mut ref_csv, &i, grid[n as usize + 1]);
        }
    }
    (in_csv, opt, ref_csv)
}

fn parse(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(|h| h.trim_matches('"').to_owned()).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

fn check_rules(fmu: &Fmu, name: &str, csv: &str) {
    assert!(csv.len() <= 1 << 20, "{name}: {} bytes, the rules allow 1 MB", csv.len());
    let first = csv.lines().next().unwrap();
    for h in first.split(',') {
        assert!(h.starts_with('"') && h.ends_with('"'), "{name}: header {h} is not quoted");
    }
    let (header, rows) = parse(csv);
    assert_eq!(header[0], "time");
    for h in &header[1..] {
        fmu.var(h); // exists in the XML
    }
    assert!(rows.windows(2).all(|w| w[1][0] >= w[0][0]), "{name}: time is not monotonic");
    assert!(rows.iter().all(|r| r.len() == header.len()), "{name}: ragged rows");
}

#[test]
fn crosscheck_artefacts_are_reproduced() {
    let write = std::env::var("CONFORMANCE_WRITE_CROSSCHECK").is_ok_and(|v| v == "1");
    for s in setups() {
        let id = s.fmu.model_identifier;
        let dir = workspace_root().join("crosscheck").join(id);
        let (in_csv, opt, ref_csv) = generate(&s);
        check_rules(s.fmu, "in.csv", &in_csv);
        check_rules(s.fmu, "ref.csv", &ref_csv);
        let (h, _) = parse(&in_csv);
        let n_inputs = inputs(s.fmu).len();
        assert_eq!(h.len() - 1, n_inputs, "{id}: the input file must hold every input");
        if write {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(dir.join(format!("{id}_in.csv")), &in_csv).unwrap();
            std::fs::write(dir.join(format!("{id}_ref.opt")), &opt).unwrap();
            std::fs::write(dir.join(format!("{id}_ref.csv")), &ref_csv).unwrap();
            println!("crosscheck: wrote {}", dir.display());
            continue;
        }
        let read = |f: &str| {
            std::fs::read_to_string(dir.join(f))
                .unwrap_or_else(|e| panic!("{}: {e} (CONFORMANCE_WRITE_CROSSCHECK=1 writes it)", dir.join(f).display()))
        };
        assert_eq!(read(&format!("{id}_in.csv")), in_csv, "{id}_in.csv differs from the generated inputs");
        assert_eq!(read(&format!("{id}_ref.opt")), opt, "{id}_ref.opt differs");
        let (hc, committed) = parse(&read(&format!("{id}_ref.csv")));
        let (hg, generated) = parse(&ref_csv);
        assert_eq!(hc, hg);
        assert_eq!(committed.len(), generated.len(), "{id}_ref.csv: row count");
        for col in 1..hg.len() {
            let peak = generated.iter().map(|r| r[col].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
            let worst = committed.iter().zip(&generated).map(|(a, b)| (a[col] - b[col]).abs()).fold(0.0, f64::max);
            assert!(worst <= 1e-12 * peak, "{id}_ref.csv: {} differs by {worst:e} (peak {peak:e}): the FMU's results changed; regenerate with CONFORMANCE_WRITE_CROSSCHECK=1 if that is intended", hg[col]);
        }
    }
}
