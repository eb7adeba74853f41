//! Accelerometer model, physical limits, invalid steps and parameter checks.

mod common;

use common::command;
use table_physics::{Accelerometer, Events, Limits, Plant, PlantConfig, PlantParams, Specimen, TABLE1};

fn noisy() -> Accelerometer {
    Accelerometer { noise_std: 0.5, seed: 42, ..Default::default() }
}

#[test]
fn ideal_sensor_by_default() {
    let cfg = PlantConfig { specimen: table_physics::SPECIMEN_6_6HZ.into(), ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    for k in 0..2000 {
        let t = k as f64 * 2e-4;
        pl.step(t, 2e-4, command(t), 0.0);
        let o = pl.outputs(0.0);
        assert_eq!(o.table_acceleration_sensor.to_bits(), o.table_acceleration.to_bits());
    }
}

#[test]
fn noise_statistics() {
    // n = 10⁴ samples of N(0, σ²): the sample std has relative standard error
    // 1/√(2n) = 0.71 %, the mean has standard error σ/√n = 0.01 σ and the
    // lag-1 correlation 1/√n = 0.01. The bounds are 5 standard errors (3.5 %,
    // 0.05 σ, 0.05), so a correct generator fails them with probability
    // ≈ 1e-6; with the fixed seed the test is deterministic anyway.
    let s = noisy();
    let n = 10_000;
    let e: Vec<f64> = (0..n).map(|k| s.error_at(k as f64 * s.noise_sample_period)).collect();
    let mean = e.iter().sum::<f64>() / n as f64;
    let std = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let lag1 = e.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum::<f64>() / ((n - 1) as f64 * std * std);
    println!("noise: mean {mean:.4}, std {std:.4} (sigma 0.5), lag-1 correlation {lag1:.4}");
    assert!((std / 0.5 - 1.0).abs() < 0.035);
    assert!(mean.abs() < 0.05 * 0.5);
    assert!(lag1.abs() < 0.05);
}

#[test]
fn noise_depends_only_on_time() {
    let cfg = PlantConfig { sensor: noisy(), ..Default::default() };
    let ts = 2e-4;
    // Held over each sample period, including at its start (t = k·T_s in floating point).
    let s = cfg.sensor;
    for k in [0_i64, 1, 3, 7, 1234, -5] {
        let t = k as f64 * ts;
        assert_eq!(s.error_at(t), s.error_at(t + 0.999 * ts));
        assert_ne!(s.error_at(t), s.error_at(t + ts));
    }
    // Same value at the same time however the plant was stepped or restored.
    let noise_at = |pl: &Plant| {
        let o = pl.outputs(0.0);
        o.table_acceleration_sensor - o.table_acceleration
    };
    let mut a = Plant::new(&cfg, 0.0).unwrap();
    let mut b = Plant::new(&cfg, 0.0).unwrap();
    let (mut ta, mut tb) = (0.0, 0.0);
    for k in 0..200 {
        a.step(ta, 1e-3, 0.5, 0.0);
        ta += 1e-3;
        for h in [3e-4, 1e-4, 6e-4] {
            b.step(tb, h, 0.5, 0.0);
            tb += h;
        }
        // Exactly the same sample (the times differ by rounding)...
        assert_eq!(s.error_at(a.time()), s.error_at(b.time()), "chunk {k}");
        // ...and in the output, up to the rounding of a_true + noise.
        assert!((noise_at(&a) - noise_at(&b)).abs() < 1e-12, "chunk {k}");
        if k == 100 {
            let mut c = a.clone();
            c.reset(0.0);
            assert_eq!(noise_at(&c), s.error_at(0.0));
        }
    }
    // A different seed gives a different sequence.
    let other = Accelerometer { seed: 43, ..s };
    assert_ne!(other.error_at(0.0), s.error_at(0.0));
}

#[test]
fn drift_is_exact() {
    let sensor = Accelerometer { drift_offset: 0.02, drift_rate: -1e-3, ..Default::default() };
    let cfg = PlantConfig { sensor, ..Default::default() };
    let mut pl = Plant::new(&cfg, 1.0).unwrap();
    let mut t = 1.0;
    for _ in 0..1000 {
        pl.step(t, 2e-4, command(t), 0.0);
        t += 2e-4;
        let o = pl.outputs(0.0);
        let drift = 0.02 - 1e-3 * pl.time();
        // One rounding of the sum a + drift, relative to |a| + |drift|.
        let err = o.table_acceleration_sensor - o.table_acceleration - drift;
        assert!(err.abs() <= 4.0 * f64::EPSILON * (o.table_acceleration.abs() + drift.abs()));
    }
}

#[test]
fn valve_saturation_is_applied_and_reported() {
    let cfg = PlantConfig::default();
    let mut a = Plant::new(&cfg, 0.0).unwrap();
    let mut b = Plant::new(&cfg, 0.0).unwrap();
    for (k, v) in [25.0, -11.0, f64::INFINITY].into_iter().enumerate() {
        let t = k as f64 * 2e-4;
        let r = a.step(t, 2e-4, v, 0.0);
        assert!(r.events.contains(Events::VALVE_SATURATED));
        assert_eq!(r.valve_command_applied, 10.0 * v.signum());
        assert_eq!(r.events.contains(Events::NON_FINITE_INPUT), v.is_infinite());
        b.step(t, 2e-4, 10.0 * v.signum(), 0.0);
        assert_eq!(a.state(), b.state());
    }
    let r = a.step(6e-4, 2e-4, 9.99, 0.0);
    assert!(r.events.is_empty());
    let r = a.step(8e-4, 2e-4, f64::NAN, 0.0);
    assert_eq!(r.events, Events::NON_FINITE_INPUT);
    assert_eq!(r.events.to_string(), "NON_FINITE_INPUT");
    assert_eq!((Events::VALVE_SATURATED | Events::BEYOND_STROKE).to_string(), "VALVE_SATURATED|BEYOND_STROKE");
    assert_eq!(r.valve_command_applied, 0.0);
}

#[test]
fn non_finite_external_force_is_replaced_by_zero() {
    let cfg = PlantConfig { specimen: Specimen::External, ..Default::default() };
    let mut a = Plant::new(&cfg, 0.0).unwrap();
    let mut b = Plant::new(&cfg, 0.0).unwrap();
    for f in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(a.step(0.0, 2e-4, 0.5, f).events, Events::NON_FINITE_INPUT);
        b.step(0.0, 2e-4, 0.5, 0.0);
        assert_eq!(a.state(), b.state());
    }
}

#[test]
fn stroke_crossing_is_reported_once() {
    // 1 V gives 0.0648 m/s, so Y_p reaches 0.01 m after ≈ 0.16 s.
    let limits = Limits { stroke_max: 0.01, ..Default::default() };
    let cfg = PlantConfig { limits, ..Default::default() };
    let mut pl = Plant::new(&cfg, 0.0).unwrap();
    let mut crossings = Vec::new();
    let mut t = 0.0;
    for _ in 0..2000 {
        let before = pl.outputs(0.0).piston_displacement;
        let r = pl.step(t, 2e-4, 1.0, 0.0);
        t += 2e-4;
        let after = pl.outputs(0.0).piston_displacement;
        if let Some(c) = r.stroke_crossing {
            assert!(r.events.contains(Events::STROKE_CROSSED | Events::BEYOND_STROKE));
            assert!(before <= 0.01 && after > 0.01);
            assert_eq!(c.piston_displacement, after);
            crossings.push(c.time);
        }
        assert_eq!(r.events.contains(Events::BEYOND_STROKE), after > 0.01);
    }
    assert_eq!(crossings.len(), 1);
    // A single 0.4 s step reports the same crossing, resolved to one 0.2 ms
    // internal sub-step.
    let mut big = Plant::new(&cfg, 0.0).unwrap();
    let r = big.step(0.0, 0.4, 1.0, 0.0);
    let c = r.stroke_crossing.unwrap();
    assert!((c.time - crossings[0]).abs() < 1e-12, "{} vs {}", c.time, crossings[0]);
    // Coming back inside and crossing again (the other end) is a new crossing.
    let mut back = 0;
    for _ in 0..4000 {
        back += pl.step(t, 2e-4, -1.0, 0.0).stroke_crossing.is_some() as usize;
        t += 2e-4;
    }
    assert_eq!(back, 1);
    assert!(pl.outputs(0.0).piston_displacement < -0.01);
}

#[test]
fn invalid_steps_do_nothing() {
    let mut pl = Plant::new(&PlantConfig::default(), 0.0).unwrap();
    pl.step(0.0, 1e-3, 1.0, 0.0);
    let before = (pl.state(), pl.time());
    for (t, h) in [(1e-3, -1e-4), (1e-3, f64::NAN), (f64::INFINITY, 1e-4), (1e-3, f64::INFINITY)] {
        assert_eq!(pl.step(t, h, 1.0, 0.0).events, Events::INVALID_STEP);
        assert_eq!((pl.state(), pl.time()), before);
    }
    // h = 0 only sets the time.
    assert!(pl.step(1e-3, 0.0, 1.0, 0.0).events.is_empty());
    assert_eq!(pl.state(), before.0);
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let err = |cfg: PlantConfig| Plant::new(&cfg, 0.0).expect_err("must be refused");
    let with = |f: &dyn Fn(&mut PlantParams)| {
        let mut p = TABLE1;
        f(&mut p);
        PlantConfig { params: p, ..Default::default() }
    };
    assert_eq!(err(with(&|p| p.m_t = -1.0)), "M_t = -1 kg must be > 0");
    type Case = (&'static str, fn(&mut PlantParams));
    let cases: [Case; 11] = [
        ("K_sv = 0 ", |p| p.k_sv = 0.0),
        ("omega_sv = NaN ", |p| p.omega_sv = f64::NAN),
        ("zeta_sv = -1", |p| p.zeta_sv = -1.0),
        ("C_al = -1 ", |p| p.c_al = -1.0),
        ("A_a = 0 ", |p| p.a_a = 0.0),
        ("K_a = inf ", |p| p.k_a = f64::INFINITY),
        ("M_t = 0 ", |p| p.m_t = 0.0),
        ("M_a = -5 ", |p| p.m_a = -5.0),
        ("C_af = -2 ", |p| p.c_af = -2.0),
        ("C_j = NaN ", |p| p.c_j = f64::NAN),
        ("K_j = 0 ", |p| p.k_j = 0.0),
    ];
    for (msg, f) in cases {
        let e = err(with(&f));
        assert!(e.starts_with(msg), "{e}");
    }
    let spec = |s: Specimen| PlantConfig { specimen: s, ..Default::default() };
    let lin = |m_b, k_b, c_b| spec(Specimen::Linear { m_b, k_b, c_b });
    assert_eq!(err(lin(0.0, 1e6, 1.0)), "M_b = 0 kg must be > 0");
    assert_eq!(err(lin(590.0, -1e6, 1.0)), "K_b = -1000000 N/m must be > 0");
    assert_eq!(err(lin(590.0, 1e6, -1.0)), "C_b = -1 N.s/m must be >= 0");
    let deg = |f_start, f_end, t_start, t_end| {
        spec(Specimen::Degrading { m_b: 590.0, c_b: 48.71, f_start, f_end, t_start, t_end })
    };
    assert_eq!(err(deg(0.0, 3.86, 8.0, 32.0)), "f_start = 0 Hz must be > 0");
    assert_eq!(err(deg(6.55, -1.0, 8.0, 32.0)), "f_end = -1 Hz must be > 0");
    assert_eq!(err(deg(6.55, 3.86, 32.0, 8.0)), "t_start = 32 s must be < t_end = 8 s");
    assert_eq!(err(deg(6.55, 3.86, f64::NAN, 8.0)), "t_start = NaN s must be finite");
    let lim = |valve_command_max, stroke_max| PlantConfig {
        limits: Limits { valve_command_max, stroke_max },
        ..Default::default()
    };
    assert_eq!(err(lim(0.0, 0.25)), "valve_command_max = 0 V must be > 0");
    assert_eq!(err(lim(10.0, -0.1)), "stroke_max = -0.1 m must be > 0");
    let sen = |s: Accelerometer| PlantConfig { sensor: s, ..Default::default() };
    let d = Accelerometer::default();
    assert_eq!(err(sen(Accelerometer { noise_std: -1.0, ..d })), "noise_std = -1 m/s2 must be >= 0");
    assert_eq!(err(sen(Accelerometer { noise_sample_period: 0.0, ..d })), "noise_sample_period = 0 s must be > 0");
    assert_eq!(err(sen(Accelerometer { drift_rate: f64::NAN, ..d })), "drift_rate = NaN m/s3 must be finite");
    assert_eq!(Plant::new(&PlantConfig::default(), f64::NAN).err().unwrap(), "start_time = NaN s must be finite");
    let mut pl = Plant::new(&PlantConfig::default(), 0.0).unwrap();
    assert_eq!(pl.set_max_internal_step(0.0).unwrap_err(), "max_internal_step = 0 s must be > 0");
}

/// The refusal is typed: a front end renames the fields it names without parsing the message.
#[test]
fn a_refusal_names_its_fields_and_requirement() {
    use table_physics::{Building, ParamError, Requirement, Storey, STOREY_6_6HZ};
    let s = Specimen::Degrading { m_b: 590.0, c_b: 48.71, f_start: 6.55, f_end: 3.86, t_start: 32.0, t_end: 8.0 };
    let e: ParamError = s.validate().unwrap_err();
    assert_eq!((e.field, e.value, e.requirement), ("t_start", 32.0, Requirement::Below { other: "t_end", value: 8.0 }));
    let renamed = e.message_with(&|f| format!("degrading_{f}"));
    assert_eq!(renamed, "degrading_t_start = 32 s must be < degrading_t_end = 8 s");
    let b = Building::uniform(3, Storey { stiffness: -1.0, ..STOREY_6_6HZ });
    let e = b.validate().unwrap_err();
    assert_eq!((e.field, e.index, e.to_string().as_str()), ("k", Some(1), "k_1 = -1 N/m must be > 0"));
}
