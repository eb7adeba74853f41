//! No fmi2OK with a non-finite value, whatever legal values a master passes;
//! refusals that name their culprit; one time base for every start time.
//! Each test pins a defect seen on the packaged FMUs (named in its doc).

use conformance::*;

/// Every Real output of `i`, asserting the get is OK and every value finite.
fn finite_outputs(i: &Instance, when: &str) -> Vec<f64> {
    let (s, y) = i.get_reals(&i.fmu.output_vrs());
    assert!(s <= WARNING, "{when}: fmi2GetReal returned {} ({})", status_name(s), i.last());
    assert!(y.iter().all(|x| x.is_finite()), "{when}: fmi2GetReal returned OK with {y:?}");
    y
}

/// Steps `i` by `h` with `inputs(t)` set first, `n` times. Every step is
/// either OK/Warning with finite outputs, or an error whose message contains
/// every word of `names`; returns the number of the failed step, if any.
fn drive_checked(
    i: &mut Instance,
    h: f64,
    n: usize,
    inputs: &dyn Fn(f64) -> Vec<(&'static str, f64)>,
    names: &[&str],
) -> Option<usize> {
    for k in 0..n {
        let t = i.time;
        for (name, x) in inputs(t) {
            assert_eq!(i.set_real(i.fmu.vr(name), x), OK, "{name} = {x}: {}", i.last());
        }
        let s = i.step(h);
        let (sg, y) = i.get_reals(&i.fmu.output_vrs());
        if s == ERROR || sg == ERROR {
            let m = i.last();
            for w in names {
                assert!(m.contains(w), "step {k}: the error does not name {w:?}: {m}");
            }
            return Some(k);
        }
        assert!(s <= WARNING && sg <= WARNING, "step {k}: {} / {}", status_name(s), status_name(sg));
        assert!(y.iter().all(|x| x.is_finite()), "step {k} at t = {t}: OK with non-finite outputs {y:?}");
    }
    None
}

const H: f64 = 2e-4;

/// Was: Bouc–Wen with u_y = 5e-6 m under a held 1 V turned every output NaN
/// after 67 steps, with fmi2OK. The iteration now halves its piece where
/// it does not contract (a NaN iterate is a failure, not a pass), so the
/// step converges: 2000 steps (0.4 s), all finite.
#[test]
fn a_yielding_bouc_wen_table_stays_finite_or_fails_loudly() {
    let fmu = Fmu::plant();
    for (what, reals) in [
        ("u_y = 5e-6 m", vec![("bouc_wen_yield_displacement", 5e-6)]),
        ("beta = 1000", vec![("bouc_wen_beta", 1000.0)]),
    ] {
        let mut i = started(fmu, "bw", 0.0, &reals, &[("specimen_model", 4)]);
        let failed = drive_checked(&mut i, H, 2000, &|_| vec![("valve_command", 1.0)], &["Bouc-Wen", "t = "]);
        assert_eq!(failed, None, "{what}: {}", i.last());
    }
    // The energy-degrading specimen with a valve gain 2500 times Table 1's.
    let mut i = started(fmu, "ed", 0.0, &[("K_sv", 1e6)], &[("specimen_model", 3), ("degrading_mode", 2)]);
    let failed = drive_checked(&mut i, H, 2000, &|_| vec![("valve_command", 1.0)], &["t = "]);
    if let Some(k) = failed {
        // Driven that hard the table leaves every physical range; what is
        // required is that it says so instead of returning NaN.
        println!("energy-degrading, K_sv = 1e6: fmi2Error at step {k}: {}", i.last());
    }
}

/// Was: Specimen.fmu with yield_drift_1 = 2e-5 m under a 1 cm, 5 Hz table
/// motion gave NaN on the first step, with fmi2OK.
#[test]
fn a_yielding_bouc_wen_storey_stays_finite_or_fails_loudly() {
    use std::f64::consts::TAU;
    let fmu = Fmu::specimen();
    for reals in [vec![("yield_drift_1", 2e-5)], vec![("bouc_wen_beta", 1000.0)]] {
        let mut i = started(fmu, "storey", 0.0, &reals, &[("storey_model", 2)]);
        let motion = |t: f64| {
            let w = TAU * 5.0;
            vec![
                ("table_displacement", 0.01 * (w * t).sin()),
                ("table_velocity", 0.01 * w * (w * t).cos()),
                ("table_acceleration", -0.01 * w * w * (w * t).sin()),
            ]
        };
        let failed = drive_checked(&mut i, H, 2500, &motion, &["Bouc-Wen", "yield_drift_1"]);
        assert_eq!(failed, None, "{reals:?}: {}", i.last());
    }
}

/// The closed loop (tuned preset, DOB on) with a 20 µm yield displacement:
/// was NaN at 4.15 s, first reported by the controller refusing a NaN input.
/// 5 s, every step finite.
#[test]
fn the_closed_loop_with_a_yielding_specimen_stays_finite() {
    let (p, c) = (Fmu::plant(), Fmu::controller());
    let plant = started(p, "plant", 0.0, &[("bouc_wen_yield_displacement", 2e-5)], &[("specimen_model", 4)]);
    let ctrl = started(c, "ctrl", 0.0, &[("reference_duration", 5.0)], &[]);
    let sensors = [
        ("piston_displacement", "piston_displacement"),
        ("table_acceleration_sensor", "table_acceleration"),
        ("cylinder_pressure", "cylinder_pressure"),
    ];
    for n in 0..25_000 {
        let t = n as f64 * H;
        for (from, to) in sensors {
            let (s, x) = plant.get_real(p.vr(from));
            assert!(s <= WARNING && x.is_finite(), "t = {t}: plant {from} = {x} ({})", plant.last());
            assert_eq!(ctrl.set_real(c.vr(to), x), OK, "{}", ctrl.last());
        }
        let (s, v) = ctrl.get_real(c.vr("valve_command"));
        assert!(s <= WARNING && v.is_finite(), "t = {t}: valve_command = {v} ({})", ctrl.last());
        assert_eq!(plant.set_real(p.vr("valve_command"), v), OK);
        assert!(plant.do_step(t, H) <= WARNING, "t = {t}: {}", plant.last());
        assert!(ctrl.do_step(t, H) <= WARNING, "t = {t}: {}", ctrl.last());
    }
    finite_outputs(&plant, "after 5 s");
}

/// Was: specimen_force_external = 1e308 made the table outputs NaN, and
/// controller inputs of 1.7e308 made valve_command NaN, with fmi2OK. Now
/// the step or the get that would hand out a non-finite value is an
/// fmi2Error naming the output and the inputs.
#[test]
fn huge_finite_inputs_are_an_error_not_a_nan() {
    let p = Fmu::plant();
    let mut i = started(p, "huge", 0.0, &[], &[("specimen_model", 5)]);
    let failed =
        drive_checked(&mut i, H, 10, &|_| vec![("specimen_force_external", 1e308)], &["specimen_force_external"]);
    assert!(failed.is_some(), "1e308 N on the table never failed");
    let c = Fmu::controller();
    for input in CONTROLLER_INPUTS {
        let mut i = started(c, "huge", 0.0, &[], &[("reference_source", 1)]);
        // Finite commands are fine; a non-finite one must be an error naming the input.
        let failed = drive_checked(&mut i, H, 10, &|_| vec![(input, 1.7e308)], &[input]);
        println!(
            "{input} = 1.7e308: {}",
            failed.map_or("finite throughout".into(), |k| format!("fmi2Error at step {k}"))
        );
    }
    let mut i = started(c, "huge", 0.0, &[], &[("reference_source", 1)]);
    let all = |_| CONTROLLER_INPUTS.iter().map(|&n| (n, 1.7e308)).collect();
    assert!(drive_checked(&mut i, H, 10, &all, &["cylinder_pressure"]).is_some(), "1.7e308 everywhere never failed");
}

const CONTROLLER_INPUTS: [&str; 4] =
    ["acceleration_reference", "piston_displacement", "table_acceleration", "cylinder_pressure"];

/// Was: ShakingTable refused C_al = 1e6, A_a = 1e6 and M_b = 1e-12 with "the
/// parameters give the plant a rate of ...", naming none; and
/// "degrading_t_start = 8 s must be < t_end = 1 s" named t_end by its physics
/// name.
#[test]
fn refusals_name_the_parameters() {
    let p = Fmu::plant();
    for (name, x, model) in [("C_al", 1e6, 2), ("A_a", 1e6, 2), ("M_b", 1e-12, 2), ("K_j", 1e30, 1)] {
        let i = Instance::new(p, "refuse");
        assert_eq!(i.setup_experiment(None, 0.0, None), OK);
        assert_eq!(i.enter_initialization_mode(), OK);
        assert_eq!(i.set_integer(p.vr("specimen_model"), model), OK);
        assert_eq!(i.set_real(p.vr(name), x), OK);
        assert_eq!(i.exit_initialization_mode(), ERROR, "{name} = {x} was accepted");
        let m = i.last();
        assert!(m.contains(&format!("{name} = ")), "the refusal of {name} = {x} does not name it: {m}");
        i.free();
    }
    let i = Instance::new(p, "refuse");
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_integer(p.vr("specimen_model"), 3), OK);
    assert_eq!(i.set_real(p.vr("degrading_t_end"), 1.0), OK);
    assert_eq!(i.exit_initialization_mode(), ERROR);
    let m = i.last();
    assert!(m.contains("degrading_t_start = 8") && m.contains("degrading_t_end = 1"), "{m}");
}

/// External specimen with its force never set after initialization: one
/// warning, at the first step only; none when the master sets it.
#[test]
fn an_unconnected_external_force_is_warned_once() {
    let p = Fmu::plant();
    let mut i = started(p, "unconnected", 0.0, &[], &[("specimen_model", 5)]);
    assert_eq!(i.set_debug_logging(true, &[]), OK);
    let statuses: Vec<Status> = (0..5).map(|_| i.step(H)).collect();
    assert_eq!(statuses[0], WARNING, "{}", i.last());
    assert!(i.last().contains("specimen_force_external"), "{}", i.last());
    assert!(statuses[1..].iter().all(|&s| s == OK), "{statuses:?}");
    let mut i = started(p, "connected", 0.0, &[], &[("specimen_model", 5)]);
    assert_eq!(i.set_real(p.vr("specimen_force_external"), 10.0), OK);
    assert_eq!(i.step(H), OK, "{}", i.last());
}

/// A closed loop at `start`: plant (degrading specimen with its window at
/// 0.2–0.8 s, accelerometer noise and drift) and controller (built-in
/// reference of 1 s), Gauss–Seidel, t_n = start + n·h as a master computes
/// it; the plant's acceleration at every point.
fn trajectory(start: f64, n: usize) -> Vec<f64> {
    let (p, c) = (Fmu::plant(), Fmu::controller());
    let plant = started(
        p,
        "plant",
        start,
        &[
            ("degrading_t_start", 0.2),
            ("degrading_t_end", 0.8),
            ("accelerometer_noise_std", 0.01),
            ("accelerometer_drift_rate", 1e-3),
        ],
        &[("specimen_model", 3)],
    );
    let ctrl = started(c, "ctrl", start, &[("reference_duration", 1.0), ("reference_ramp", 0.1)], &[]);
    let sensors = [
        ("piston_displacement", "piston_displacement"),
        ("table_acceleration_sensor", "table_acceleration"),
        ("cylinder_pressure", "cylinder_pressure"),
    ];
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = start + k as f64 * H;
        for (from, to) in sensors {
            let (_, x) = plant.get_real(p.vr(from));
            assert_eq!(ctrl.set_real(c.vr(to), x), OK);
        }
        let (_, v) = ctrl.get_real(c.vr("valve_command"));
        assert_eq!(plant.set_real(p.vr("valve_command"), v), OK);
        out.push(plant.get_real(p.vr("table_acceleration_sensor")).1);
        assert!(plant.do_step(t, H) <= WARNING, "start {start}, t = {t}: {}", plant.last());
        assert!(ctrl.do_step(t, H) <= WARNING, "start {start}, t = {t}: {}", ctrl.last());
    }
    out
}

/// Was: with startTime = 1e7 s, 57 % of the controller's samples used
/// another reference sample than at 0 (4 % of the RMS in the table's
/// acceleration), and at 1000 s the degrading specimen started fully
/// degraded and the drift was 1 m/s² after one step. Every time-dependent
/// behaviour now runs on the exact sum of the step sizes, so the trajectory
/// against the time since the start is the same bit for bit.
#[test]
fn the_trajectory_does_not_depend_on_the_start_time() {
    let n = 5000; // 1 s: the whole degrading window and the reference
    let reference = trajectory(0.0, n);
    for start in [-100.0, 1e3, 1e6, 1e7, 1.7e9] {
        let other = trajectory(start, n);
        let worst = reference.iter().zip(&other).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst == 0.0, "startTime = {start}: differs by up to {worst:e} m/s² from startTime = 0");
    }
}

/// Was: at startTime = 1.7e9 s a doStep half a second past the last
/// communication point returned fmi2OK. A gap of one step is refused at
/// every magnitude of t.
#[test]
fn a_skipped_communication_point_is_refused_at_any_time() {
    for fmu in Fmu::all() {
        for start in [0.0, 1e3, 1e6, 1e7, 1.7e9] {
            for gap in [0.5, 10.0 * H, H] {
                let i = started(fmu, "gap", start, &[], &[]);
                assert_eq!(i.do_step(start, H), OK, "{}", i.last());
                let s = i.do_step(start + H + gap, H);
                assert_eq!(s, ERROR, "{}: start {start}, a gap of {gap} s was accepted", fmu.model_identifier);
                assert!(i.last().contains("currentCommunicationPoint"), "{}", i.last());
            }
        }
    }
}

/// Was: a serialized controller state was 1.6 MB at the default 40 s (it
/// carried the built-in reference). Every FMU's serialized state holds only
/// state: at most 16 kB, whatever the parameters.
#[test]
fn serialized_states_are_small() {
    type Case = (&'static Fmu, Vec<(&'static str, f64)>, Vec<(&'static str, i32)>);
    let cases: Vec<Case> = vec![
        (Fmu::controller(), vec![], vec![]),
        (Fmu::controller(), vec![("reference_duration", 400.0)], vec![]),
        (Fmu::plant(), vec![], vec![("specimen_model", 4)]),
        (Fmu::plant(), vec![], vec![("specimen_model", 3), ("degrading_mode", 2)]),
        (Fmu::specimen(), vec![], vec![("storeys", 10), ("storey_model", 2)]),
    ];
    for (fmu, reals, ints) in cases {
        let mut i = started(fmu, "size", 0.0, &reals, &ints);
        for _ in 0..10 {
            assert!(i.step(H) <= WARNING, "{}", i.last());
        }
        let (s, st) = i.get_state();
        assert_eq!(s, OK);
        let (s, bytes) = i.serialize(&st);
        assert_eq!(s, OK);
        println!("serialized state: {} {reals:?} {ints:?}: {} bytes", fmu.model_identifier, bytes.len());
        assert!(bytes.len() <= 16 * 1024, "{}: {} bytes", fmu.model_identifier, bytes.len());
        // And it restores to the same outputs, the reference regenerated.
        let y = finite_outputs(&i, "before");
        let (s, st2) = i.deserialize(&bytes);
        assert_eq!(s, OK, "{}", i.last());
        assert!(i.step(H) <= WARNING);
        assert_eq!(i.set_state(&st2), OK, "{}", i.last());
        assert_eq!(finite_outputs(&i, "restored"), y);
        st.free_with(&i);
        st2.free_with(&i);
    }
}

/// Replaces the first occurrence of `x`'s bits in the payload of `bytes` by
/// `y` and fixes the checksum (the layout of fmi2-shell's fmustate.rs).
fn crafted(bytes: &[u8], x: f64, y: f64) -> Vec<u8> {
    let (needle, mut out) = (x.to_le_bytes(), bytes.to_vec());
    let body = out.len() - 4;
    let at = out[..body].windows(8).position(|w| w == needle).expect("the value is in the state");
    out[at..at + 8].copy_from_slice(&y.to_le_bytes());
    let crc = crc32fast::hash(&out[..body]);
    out[body..].copy_from_slice(&crc.to_le_bytes());
    out
}

/// Was: a serialized state with a valid checksum holding a NaN input or
/// time = +inf was accepted, and the next doStep returned fmi2OK with NaN.
/// A decoded state is now checked like set values.
#[test]
fn crafted_serialized_states_are_validated() {
    let p = Fmu::plant();
    let start = 0.123456789012345;
    let mut i = started(p, "crafted", start, &[], &[]);
    let v0 = 0.987654321012345;
    assert_eq!(i.set_real(p.vr("valve_command"), v0), OK);
    assert_eq!(i.step(H), OK);
    let (_, st) = i.get_state();
    let (_, bytes) = i.serialize(&st);
    for (what, x, y, word) in [
        ("a NaN input", v0, f64::NAN, "valve_command"),
        ("an infinite input", v0, f64::INFINITY, "valve_command"),
        ("an infinite start time", start, f64::INFINITY, "startTime"),
        ("a K_sv out of range", 4.01e-4, -1.0, "K_sv"),
    ] {
        let bad = crafted(&bytes, x, y);
        let (s, st) = i.deserialize(&bad);
        assert_eq!(s, ERROR, "{what} was accepted");
        assert!(st.is_null());
        assert!(i.last().contains(word), "{what}: the refusal does not name {word}: {}", i.last());
        // The instance is in Error after a refused call; start a new one.
        i.free();
        i = started(p, "crafted", start, &[], &[]);
    }
    // `st` was freed with the instance that made it.
}
