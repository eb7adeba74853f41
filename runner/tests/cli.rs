//! The `shaketable` binary end to end, through the packaged FMUs in
//! `target/fmu/`. The first test to get here builds them if they are missing or
//! stale (the binary runs `cargo run --release -p packaging`); a failure to
//! build them fails the tests rather than skipping them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

/// Builds the FMUs once for all tests; later runs use `--no-build`, so no test
/// re-zips an archive another test is reading. Every test reports a failure.
fn fmus_ready() {
    static READY: OnceLock<Result<(), String>> = OnceLock::new();
    let r = READY.get_or_init(|| {
        let out = Command::new(BIN).arg("info").output().map_err(|e| format!("starting shaketable: {e}"))?;
        if out.status.success() {
            Ok(())
        } else {
            Err(format!("the FMUs could not be built or loaded:\n{}", String::from_utf8_lossy(&out.stderr)))
        }
    });
    if let Err(e) = r {
        panic!("{e}");
    }
}

fn shaketable(args: &[&str]) -> Output {
    fmus_ready();
    Command::new(BIN).arg("--no-build").args(args).output().expect("starting shaketable")
}

fn ok(args: &[&str]) -> String {
    let out = shaketable(args);
    assert!(out.status.success(), "shaketable {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The CSV's header and its columns by name.
fn read_csv(path: &Path) -> (String, Vec<(String, Vec<f64>)>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_owned();
    let names: Vec<String> = header.split(',').map(|n| n.trim_matches('"').to_owned()).collect();
    let mut cols: Vec<(String, Vec<f64>)> = names.into_iter().map(|n| (n, vec![])).collect();
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.1.push(v.parse().unwrap());
        }
    }
    (header, cols)
}

fn col<'a>(cols: &'a [(String, Vec<f64>)], name: &str) -> &'a [f64] {
    &cols.iter().find(|c| c.0 == name).unwrap_or_else(|| panic!("no column {name}")).1
}

fn metrics(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap()
}

#[test]
fn a_short_bare_run_writes_fmpy_csv_and_metrics() {
    let dir = tmp("bare");
    let stdout = ok(&["run", "--duration", "2", "--csv", "--out", dir.to_str().unwrap()]);
    assert!(stdout.contains("bare-dob"), "{stdout}");
    let (header, cols) = read_csv(&dir.join("bare-dob.csv"));
    assert!(header.starts_with("\"time\",\"plant.piston_displacement\","), "{header}");
    for name in [
        "plant.table_acceleration",
        "controller.valve_command",
        "controller.acceleration_reference_used",
        "controller.dob_command",
    ] {
        assert!(header.contains(&format!("\"{name}\"")), "{name} missing from {header}");
    }
    let t = col(&cols, "time");
    assert_eq!(t.len(), 10_001);
    // t = n·h exactly, as written by n as f64 * h.
    assert!(t.iter().enumerate().all(|(n, &v)| v == n as f64 * 2e-4));
    let a = col(&cols, "plant.table_acceleration");
    let r = col(&cols, "controller.acceleration_reference_used");
    assert!(a.iter().chain(r).all(|v| v.is_finite()));
    let m = metrics(&dir);
    let s = &m["scenarios"][0];
    assert_eq!(s["name"], "bare-dob");
    assert_eq!(s["dob_enabled"], true);
    // The bare table follows the reference: a fraction of a dB off in RMS over the band.
    let rms_db = s["vs_reference"]["rms_db"].as_f64().unwrap();
    assert!(rms_db < 1.0, "bare table RMS deviation {rms_db} dB");
    assert_eq!(s["vs_bare"]["max_abs_db"].as_f64().unwrap(), 0.0);
    assert_eq!(m["settings"]["steps"], 10_000);
}

#[test]
fn jacobi_and_gauss_seidel_agree_closely() {
    let (gs, ja) = (tmp("gs"), tmp("jacobi"));
    let common = ["run", "--duration", "2", "--specimen", "6.6", "--no-csv", "--no-baseline"];
    ok(&[&common[..], &["--out", gs.to_str().unwrap()]].concat());
    ok(&[&common[..], &["--master", "jacobi", "--out", ja.to_str().unwrap()]].concat());
    let nrmse = |d: &Path| metrics(d)["scenarios"][0]["nrmse_vs_reference"].as_f64().unwrap();
    let (a, b) = (nrmse(&gs), nrmse(&ja));
    assert!(a.is_finite() && b.is_finite() && a < 1.0);
    // One sample of delay in a loop that crosses over far below 5 kHz: a small change.
    assert!((a - b).abs() < 0.05, "Gauss-Seidel NRMSE {a}, Jacobi {b}");
    assert_eq!(metrics(&ja)["settings"]["master"], "jacobi");
}

#[test]
fn an_at2_record_is_resampled_and_fed_to_the_controller() {
    let dir = tmp("at2");
    std::fs::create_dir_all(&dir).unwrap();
    // A decaying 3 Hz sine in g at 50 Hz, five values a line.
    let dt = 0.02;
    let n = 101;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            0.05 * (-t / 0.8).exp() * (2.0 * std::f64::consts::PI * 3.0 * t).sin()
        })
        .collect();
    let mut text =
        String::from("PEER NGA STRONG MOTION DATABASE RECORD\nTEST RECORD\nACCELERATION TIME SERIES IN UNITS OF G\n");
    text += &format!("NPTS=  {n}, DT=   .0200 SEC\n");
    for chunk in x.chunks(5) {
        text += &chunk.iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join("  ");
        text += "\n";
    }
    let at2 = dir.join("test.AT2");
    std::fs::write(&at2, text).unwrap();
    ok(&["run", "--reference-file", at2.to_str().unwrap(), "--no-baseline", "--csv", "--out", dir.to_str().unwrap()]);
    let (_, cols) = read_csv(&dir.join("bare-dob.csv"));
    let t = col(&cols, "time");
    let used = col(&cols, "controller.acceleration_reference_used");
    assert_eq!(t.len(), 10_001, "the run lasts as long as the record");
    for (k, (&tk, &u)) in t.iter().zip(used).enumerate() {
        let p = tk / dt;
        let i = ((p + 1e-9).floor() as usize).min(n - 2);
        let w = p - i as f64;
        let want = 9.80665 * (x[i] + w * (x[i + 1] - x[i]));
        assert!((u - want).abs() < 1e-12, "k={k} t={tk}: controller used {u}, expected {want}");
    }
    let m = metrics(&dir);
    assert!(m["settings"]["reference"].as_str().unwrap().contains("test.AT2"));
    assert!(m["scenarios"][0]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .any(|p| p == "controller.reference_source = external (1)"));
}

#[test]
fn a_misspelt_parameter_is_refused_with_suggestions() {
    let out = shaketable(&[
        "run",
        "--duration",
        "2",
        "--no-csv",
        "--set",
        "plant.K_bb=1e6",
        "--out",
        tmp("typo").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no variable named \"K_bb\"") && err.contains("K_b"), "{err}");
    let out = shaketable(&[
        "run",
        "--no-csv",
        "--set",
        "plant.specimen_model=wobbly",
        "--out",
        tmp("enum").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("linear (2)"), "{err}");
}

#[test]
fn info_lists_both_fmus_variables() {
    let stdout = ok(&["info"]);
    for s in [
        "ShakingTable",
        "DobController",
        "table_acceleration_sensor",
        "reference_source",
        "Enumeration(SpecimenModel)",
        "m/s2",
    ] {
        assert!(stdout.contains(s), "info does not mention {s}");
    }
}

/// stderr of a failed run: exactly one line, and the exit code.
fn one_line_error(args: &[&str]) -> (String, Option<i32>) {
    let out = shaketable(args);
    assert!(!out.status.success(), "shaketable {args:?} succeeded");
    let err = String::from_utf8_lossy(&out.stderr).trim().to_owned();
    assert_eq!(err.lines().count(), 1, "shaketable {args:?}: not one line:\n{err}");
    (err, out.status.code())
}

fn scenario<'a>(m: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    m["scenarios"].as_array().unwrap().iter().find(|s| s["name"] == name).unwrap_or_else(|| panic!("no {name}: {m}"))
}

fn params(s: &serde_json::Value) -> Vec<String> {
    s["parameters"].as_array().unwrap().iter().map(|p| p.as_str().unwrap().to_owned()).collect()
}

/// Regression (issue 12): `--set plant.specimen_model=bouc_wen` also reached the
/// baseline, which was then compared with itself (+0.00 dB).
#[test]
fn the_baseline_is_the_same_configuration_without_the_specimen() {
    let dir = tmp("baseline");
    let d = dir.to_str().unwrap();
    ok(&["run", "--specimen", "linear", "--set", "plant.specimen_model=bouc_wen", "--duration", "4", "--out", d]);
    let m = metrics(&dir);
    let s = scenario(&m, "bouc_wen-dob");
    assert_eq!(s["baseline"], "baseline-bare-dob");
    let base = params(scenario(&m, "baseline-bare-dob"));
    assert!(base.contains(&"plant.specimen_model = none (1)".to_owned()), "{base:?}");
    assert!(base.iter().all(|p| !p.contains("bouc_wen") && !p.contains("K_b")), "{base:?}");
    // A yielding specimen changes the table's spectrum; compared with itself it would be exactly 0.
    assert!(s["vs_bare"]["max_abs_db"].as_f64().unwrap() > 0.1, "{}", s["vs_bare"]);
    // The name says what ran: the DOB was switched off by --set, and so was the baseline's.
    ok(&[
        "run",
        "--specimen",
        "6.6",
        "--dob",
        "on",
        "--set",
        "controller.dob_enabled=false",
        "--duration",
        "2",
        "--out",
        d,
    ]);
    let m = metrics(&dir);
    let s = scenario(&m, "6.6Hz-nodob");
    assert_eq!((s["dob_enabled"].clone(), s["baseline"].clone()), (false.into(), "baseline-bare-nodob".into()));
    assert_eq!(scenario(&m, "baseline-bare-nodob")["dob_enabled"], false);
}

#[test]
fn every_specimen_of_the_plant_is_reachable_and_the_window_follows_the_duration() {
    let dir = tmp("specimens");
    let d = dir.to_str().unwrap();
    for (flag, name) in [("bouc_wen", "bouc_wen-dob"), ("degrading-energy", "degrading-energy-dob")] {
        ok(&["run", "--specimen", flag, "--duration", "1", "--no-baseline", "--out", d]);
        assert_eq!(metrics(&dir)["scenarios"][0]["name"], name);
    }
    // The degrading window is 20–80 % of the run: 1–4 s of 5 s (8–32 s of 40 s).
    ok(&["run", "--specimen", "degrading", "--duration", "5", "--no-baseline", "--out", d]);
    let p = params(&metrics(&dir)["scenarios"][0]);
    assert!(p.contains(&"plant.degrading_t_start = 1.0".to_owned()), "{p:?}");
    assert!(p.contains(&"plant.degrading_t_end = 4.0".to_owned()), "{p:?}");
    // A window that ends after the run is refused, not run as a linear specimen.
    let (err, code) = one_line_error(&[
        "run",
        "--specimen",
        "degrading",
        "--set",
        "plant.degrading_t_end=32",
        "--duration",
        "5",
        "--out",
        d,
    ]);
    assert!(err.contains("degrading_t_end = 32 s") && code == Some(1), "{err}");
}

/// Regression (issue 12): below 6.55 s metrics.json said 32768 while Welch used the whole record.
#[test]
fn metrics_report_the_welch_segment_used_and_no_csv_is_written_by_default() {
    let dir = tmp("nperseg");
    ok(&["run", "--duration", "2", "--out", dir.to_str().unwrap()]);
    let m = metrics(&dir);
    // 2 s at 0.2 ms: 10 000 points, one segment, Δf = 1/(10 000 · 0.2 ms) = 0.5 Hz.
    assert_eq!(m["method"]["nperseg"], 10_000);
    assert!((m["method"]["df_hz"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    let csvs =
        std::fs::read_dir(&dir).unwrap().filter(|e| e.as_ref().unwrap().path().extension() == Some("csv".as_ref()));
    assert_eq!(csvs.count(), 0, "CSV output is opt-in (--csv)");
}

#[test]
fn command_line_errors_are_one_line_with_a_non_zero_exit_code() {
    let out = tmp("errors");
    let o = out.to_str().unwrap();
    let (err, code) = one_line_error(&["run", "--preset", "papr"]);
    assert!(err.contains("papr") && err.contains("tuned, paper") && code == Some(2), "{err}");
    let (err, code) = one_line_error(&["run", "--specimen", "7"]);
    assert!(err.contains("bouc_wen") && code == Some(2), "{err}");
    let (err, code) = one_line_error(&["run", "--duration", "0.0002", "--out", o]);
    assert!(err.contains("--duration") && code == Some(1), "{err}");
    let (err, _) = one_line_error(&["run", "--duration", "2", "--set", "plant.K_bb=1e6", "--out", o]);
    assert!(err.contains("K_bb"), "{err}");
}

#[test]
fn info_lists_all_three_fmus() {
    let stdout = ok(&["info"]);
    assert!(stdout.contains("Specimen (Specimen)") && stdout.contains("storey_model"), "{stdout}");
}

/// A scenario file's name stands for what it declares; when --set makes the FMUs run
/// something else, the run is named after what ran, with a warning.
#[test]
fn a_scenario_file_name_gives_way_to_what_ran() {
    let dir = tmp("file-names");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("s.toml");
    std::fs::write(&file, "[[scenario]]\nname = \"mine\"\nspecimen = \"6.6\"\ndob = true\n").unwrap();
    let (f, d) = (file.to_str().unwrap(), dir.to_str().unwrap());
    ok(&["run", "--scenarios", f, "--duration", "1", "--no-baseline", "--out", d]);
    assert_eq!(metrics(&dir)["scenarios"][0]["name"], "mine");
    ok(&[
        "run",
        "--scenarios",
        f,
        "--set",
        "controller.dob_enabled=false",
        "--duration",
        "1",
        "--no-baseline",
        "--out",
        d,
    ]);
    let s = &metrics(&dir)["scenarios"][0];
    assert_eq!(s["name"], "6.6Hz-nodob");
    assert!(s["fmu_warnings"].to_string().contains("it ran as 6.6Hz-nodob"), "{s}");
}

/// The scenarios of `scenarios/compensators.toml` whose names are in `keep`
/// (with its header), as a new file in `dir`.
fn compensator_subset(dir: &Path, keep: &[&str]) -> PathBuf {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/compensators.toml")).unwrap();
    let mut parts = text.split("[[scenario]]");
    let mut out = parts.next().unwrap().to_owned();
    for p in parts.filter(|p| keep.iter().any(|k| p.contains(&format!("name = \"{k}\"")))) {
        out += "[[scenario]]";
        out += p;
    }
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("subset.toml");
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn force_compensators_keep_stiff_specimens_near_the_bare_table() {
    // The targets of docs/compensators.md on the nominal plant, Gauss–Seidel,
    // the full 40 s test (the metric's Welch bins need it): the three hardest
    // specimens (the interaction grows with frequency) stay within 0.5 dB of the
    // bare table under load_cell. Measured: +0.03, +0.07, −0.19 dB (seed 2005),
    // so a regression of the filter or its wiring by a few percent shows. The
    // paper's DOB on the same specimens is > 5 dB off, so the check can fail.
    // dob_corrected: the 0.5 dB up to 14.3 Hz and 1.5 dB at 20 Hz.
    // Measured +0.04, −0.11, −0.24 dB; its former Q, B(150 Hz; 8, 3), gave
    // −1.94 dB at 20 Hz and would fail.
    let dir = tmp("load-cell");
    let file = compensator_subset(&dir, &["bare", "13.2Hz", "14.3Hz", "20Hz"]);
    let worst = |comp: &str| {
        let out = dir.join(comp);
        ok(&[
            "paper",
            "--no-csv",
            "--seed",
            "2005",
            "--scenarios",
            file.to_str().unwrap(),
            "--set",
            &format!("controller.compensator={comp}"),
            "--out",
            out.to_str().unwrap(),
        ]);
        let m = metrics(&out);
        let sc = m["scenarios"].as_array().unwrap().clone();
        sc.iter()
            .filter(|s| s["name"] != "bare")
            .map(|s| (s["name"].as_str().unwrap().to_owned(), s["vs_bare"]["max_signed_db"].as_f64().unwrap()))
            .collect::<Vec<_>>()
    };
    let lc = worst("load_cell");
    assert_eq!(lc.len(), 3);
    for (name, db) in &lc {
        assert!(db.abs() <= 0.5, "load_cell, {name}: {db:+.2} dB vs the bare table (target 0.5)");
    }
    let corrected = worst("dob_corrected");
    assert_eq!(corrected.len(), 3);
    for (name, db) in &corrected {
        let target = if name == "20Hz" { 1.5 } else { 0.5 };
        assert!(db.abs() <= target, "dob_corrected, {name}: {db:+.2} dB vs the bare table (target {target})");
    }
    let dob = worst("dob");
    assert!(dob.iter().all(|(_, db)| db.abs() > 5.0), "the paper's DOB: {dob:?}");
}

/// The values `calibrate` wrote to `dir/nominal.txt`, by variable name.
fn calibrated(dir: &Path) -> Vec<(String, f64)> {
    std::fs::read_to_string(dir.join("nominal.txt"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let (k, v) = l.split_once('=').unwrap();
            (k.trim_start_matches("controller.").to_owned(), v.parse().unwrap())
        })
        .collect()
}

#[test]
fn calibrate_identifies_a_wrong_actuator_within_a_tenth_of_a_percent() {
    // The plant's oil compliance 25 % above and its valve gain 10 % below the
    // controller's nominal values. The regression of the flow balance on the
    // actuator's own signals recovers them to 0.03 % here (the bias of the
    // linear interpolation of Y_p and P_m between samples, felt mostly by the
    // small K_a term: it carries 0.7 % of the flow); the target is 0.1 %.
    // Then, with noise on both sensors (accelerometer 5e-3 m/s², i.e.
    // 1e-4 (m/s²)/√Hz at 5 kHz; load cell 0.15 N, 3e-3 N/√Hz), a 6.6 Hz specimen
    // and the load-cell compensator: the noise only enters through the loop,
    // so the accuracy is the same (measured 0.03 % again).
    let truth = [("dob_K_sv", 4.01e-4 * 0.9), ("dob_K_a", 1.42e-13 * 1.25), ("dob_C_al", 9.37e-12)];
    let wrong = ["--set", "plant.K_a=1.775e-13", "--set", "plant.K_sv=3.609e-4"];
    let noisy = [
        "--specimen",
        "6.6",
        "--set",
        "plant.accelerometer_noise_std=5e-3",
        "--set",
        "plant.load_cell_noise_std=0.15",
        "--set",
        "controller.compensator=load_cell",
    ];
    for (label, extra) in [("clean", &[][..]), ("noisy", &noisy[..])] {
        let dir = tmp(&format!("calibrate-{label}"));
        let mut args = vec!["calibrate", "--out", dir.to_str().unwrap()];
        args.extend(wrong);
        args.extend(extra);
        let stdout = ok(&args);
        assert!(stdout.contains("dob_K_a"), "{stdout}");
        let got = calibrated(&dir);
        for (name, want) in truth {
            let v = got.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("{name} missing: {got:?}")).1;
            let err = (v / want - 1.0).abs();
            assert!(err < 1e-3, "{label}: {name} = {v:e}, truth {want:e}: {:.4} % off", 100.0 * err);
        }
    }
}

#[test]
fn a_nominal_file_sets_the_controller_before_every_set() {
    let dir = tmp("nominal");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("n.txt");
    std::fs::write(&f, "# comment\ncontroller.dob_K_a=1.5e-13\n\ncontroller.dob_K_sv=4e-4\n").unwrap();
    let out = dir.join("out");
    let args = ["run", "--duration", "1", "--no-csv", "--no-baseline", "--nominal", f.to_str().unwrap()];
    ok(&[&args[..], &["--set", "controller.dob_K_sv=3.9e-4", "--out", out.to_str().unwrap()]].concat());
    let applied = metrics(&out)["scenarios"][0]["parameters"].to_string();
    assert!(applied.contains("controller.dob_K_a = 1.5e-13"), "{applied}");
    assert!(applied.contains("controller.dob_K_sv = 0.00039"), "{applied}");
    std::fs::write(&f, "controller.dob_K_a\n").unwrap();
    let bad = shaketable(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("line 1"), "{err}");
}

/// A two-storey Specimen.fmu: a 177 kg storey at 50 Hz with 0.5 % damping
/// (k = m (2π 50)², c = 2·0.005·√(k m)) under a soft 590 kg storey at 6.55 Hz.
const TWO_STOREY: [&str; 16] = [
    "--set",
    "specimen.storeys=2",
    "--set",
    "specimen.m_1=177",
    "--set",
    "specimen.k_1=1.7469e7",
    "--set",
    "specimen.c_1=556.06",
    "--set",
    "specimen.m_2=590",
    "--set",
    "specimen.k_2=9.993e5",
    "--set",
    "specimen.c_2=48.56",
    "--seed",
    "2005",
];

#[test]
fn the_pilot_refuses_a_high_mode_that_load_cell_destabilises() {
    // Cancelling the base force lets the table feed the 50 Hz storey: at 1 %
    // amplitude its band content grows at 0.61 1/s near 47 Hz, above the
    // 0.2 1/s limit. Without compensation the same specimen is stable (and
    // the thirteen SDOF specimens pass under every compensator: the load-cell
    // target test above runs its pilot).
    let dir = tmp("pilot");
    let run = |extra: &[&str]| {
        let mut args = vec!["run", "--specimen-fmu", "--no-baseline", "--no-csv", "--out", dir.to_str().unwrap()];
        args.extend(TWO_STOREY);
        args.extend(extra);
        shaketable(&args)
    };
    let refused = run(&["--set", "controller.compensator=load_cell", "--duration", "8"]);
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success(), "{err}");
    let line = err.lines().find(|l| l.contains("controller.valve_command grows")).unwrap_or_else(|| panic!("{err}"));
    assert!(line.contains("compensator load_cell"), "{line}");
    let hz: f64 = line.split(" at ").nth(2).and_then(|s| s.split(' ').next()).unwrap().parse().unwrap();
    assert!((40.0..60.0).contains(&hz), "{line}");
    // Under dob_corrected the same storey grows so fast (measured 15.9 1/s at
    // 52.5 Hz) that the valve saturates in the pilot's ramp-in, before the
    // growth fit's window; the pilot refuses it on reaching the valve limit.
    let fast = run(&["--set", "controller.compensator=dob_corrected", "--duration", "8"]);
    let err = String::from_utf8_lossy(&fast.stderr);
    assert!(!fast.status.success(), "{err}");
    let line = err.lines().find(|l| l.contains("reaches the valve limit 10 V")).unwrap_or_else(|| panic!("{err}"));
    assert!(line.contains("compensator dob_corrected"), "{line}");
    let (rate, hz): (f64, f64) = {
        let mut w = line.split(" at ").skip(1).map(|s| s.split(' ').next().unwrap().parse::<f64>().unwrap());
        (w.next().unwrap(), w.next().unwrap())
    };
    // Far above the 0.2 1/s limit, and at the storey's mode (50 Hz, shifted by the table).
    assert!(rate > 5.0 && (40.0..60.0).contains(&hz), "{line}");
    let off = run(&["--set", "controller.dob_enabled=false", "--duration", "8"]);
    let err = String::from_utf8_lossy(&off.stderr);
    assert!(off.status.success() && err.contains("no growing oscillation"), "{err}");
    let skipped = run(&["--set", "controller.compensator=load_cell", "--duration", "8", "--no-pilot"]);
    let err = String::from_utf8_lossy(&skipped.stderr);
    assert!(skipped.status.success() && err.contains("warning: --no-pilot"), "{err}");
}

#[test]
fn paper_compensators_adds_each_compensator_against_its_own_bare_table() {
    // `paper --compensators` runs every scenario also under dob_corrected and
    // load_cell; each copy is compared with the bare table under the same
    // compensator. The paper-DOB rows are the same numbers as without the flag.
    let dir = tmp("paper-compensators");
    let file = compensator_subset(&dir, &["bare", "13.2Hz"]);
    let paper = |extra: &[&str], out: &str| {
        let out = dir.join(out);
        let mut args = vec!["paper", "--no-csv", "--seed", "2005", "--scenarios", file.to_str().unwrap()];
        args.extend(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        ok(&args);
        metrics(&out)["scenarios"].as_array().unwrap().clone()
    };
    let db = |sc: &[serde_json::Value], name: &str| {
        let s = sc.iter().find(|s| s["name"] == name).unwrap_or_else(|| panic!("no scenario {name}"));
        s["vs_bare"]["max_signed_db"].as_f64().unwrap()
    };
    let with = paper(&["--compensators"], "with");
    let without = paper(&[], "without");
    assert_eq!(with.len(), 6);
    assert_eq!(db(&with, "13.2Hz"), db(&without, "13.2Hz"));
    assert!(db(&with, "13.2Hz").abs() > 3.0);
    assert_eq!(db(&with, "bare@load_cell"), 0.0);
    assert!(db(&with, "13.2Hz@load_cell").abs() <= 0.5, "{}", db(&with, "13.2Hz@load_cell"));
    assert!(db(&with, "13.2Hz@dob_corrected").abs() <= 0.5, "{}", db(&with, "13.2Hz@dob_corrected"));
}
