//! Properties of the packaged FMUs that must hold bit for bit: reset, FMU
//! state round trips, isolation of instances on threads, and random call
//! sequences that must never crash, hang or return a status outside the enum.

use conformance::closed_loop::{ClosedLoop, Variant};
use conformance::*;
use proptest::prelude::*;

const STEPS: u64 = 200;

/// fmi2Reset from every state, then the same calls: bit-identical to a fresh
/// instance (FMI 2.0.4 §2.1.6: "reset ... to the same state as after
/// fmi2Instantiate").
#[test]
fn reset_is_a_fresh_instance() {
    for fmu in Fmu::all() {
        let fresh = fresh_run(fmu, STEPS);
        let mut i = Instance::new(fmu, "reset");
        // Reset right after instantiation, in initialization mode, after steps,
        // after terminate, after an error, and after changing parameters.
        type Prep = fn(&mut Instance);
        let preps: [(&str, Prep); 6] = [
            ("instantiated", |_i| {}),
            ("initialization mode", |i| {
                assert_eq!(i.setup_experiment(Some(1e-6), 0.5, Some(9.0)), OK);
                assert_eq!(i.enter_initialization_mode(), OK);
            }),
            ("step complete", |i| {
                i.init_quick();
                i.drive(37);
            }),
            ("terminated", |i| {
                i.init_quick();
                i.drive(11);
                assert_eq!(i.terminate(), OK);
            }),
            ("error", |i| {
                i.init_quick();
                i.drive(3);
                assert_eq!(i.do_step(-1.0, -1.0), ERROR);
            }),
            ("other parameters", |i| {
                let fmu = i.fmu;
                let (name, x) = match fmu.model_identifier {
                    "ShakingTable" => ("K_b", 2.0e6),
                    "DobController" => ("reference_rms", 0.5),
                    _ => ("k_1", 2.0e6),
                };
                i.init_with(None, |i| {
                    assert_eq!(i.set_quick_params(), OK);
                    assert_eq!(i.set_real(fmu.vr(name), x), OK);
                });
                i.drive(17);
            }),
        ];
        for (what, prep) in preps {
            prep(&mut i);
            assert_eq!(i.reset(), OK, "{}: reset in {what}: {}", fmu.model_identifier, i.last());
            i.init_quick();
            assert_eq!(
                i.drive(STEPS),
                fresh,
                "{}: after reset in {what} the run differs from a fresh instance",
                fmu.model_identifier
            );
            assert_eq!(i.reset(), OK);
        }
    }
}

/// get → step → set → step gives bit-identical outputs; serialize →
/// deserialize into another instance → step: bit-identical; a state taken
/// into an existing handle (fmi2GetFMUstate with *state != NULL) overwrites it.
#[test]
fn fmu_state_round_trips_bit_identically() {
    for fmu in Fmu::all() {
        let mut a = Instance::new(fmu, "state-a");
        a.init_quick();
        a.drive(50);
        let t0 = a.time;
        let (s, st) = a.get_state();
        assert_eq!(s, OK);
        let expected = a.drive(STEPS);
        assert_eq!(a.set_state(&st), OK, "{}", a.last());
        a.time = t0;
        assert_eq!(a.drive(STEPS), expected, "{}: get/step/set/step differs", fmu.model_identifier);

        // Serialized into a fresh instance of the same FMU.
        let (s, bytes) = a.serialize(&st);
        assert_eq!(s, OK);
        let mut b = Instance::new(fmu, "state-b");
        let (s, st_b) = b.deserialize(&bytes);
        assert_eq!(s, OK, "{}", b.last());
        assert_eq!(b.set_state(&st_b), OK, "{}", b.last());
        b.time = t0;
        assert_eq!(b.drive(STEPS), expected, "{}: serialize/deserialize/step differs", fmu.model_identifier);
        // The serialization is deterministic and round-trips.
        let (_, bytes_b) = b.serialize(&st_b);
        assert_eq!(bytes, bytes_b, "{}: re-serializing a deserialized state changed its bytes", fmu.model_identifier);

        // Overwrite an existing handle.
        let mut st2 = st;
        b.time = 0.0;
        assert_eq!(b.reset(), OK);
        b.init_quick();
        b.drive(3);
        let s = b.get_state_into(&mut st2);
        assert_eq!(s, OK, "{}", b.last());
        let after3 = b.drive(10);
        assert_eq!(b.set_state(&st2), OK);
        b.time = 3.0 * H;
        assert_eq!(b.drive(10), after3);

        st2.free_with(&a);
        st_b.free_with(&b);
    }
}

/// The closed loop with state save/restore: the same, bit for bit.
#[test]
fn closed_loop_state_round_trip() {
    let mut cl = ClosedLoop::new("cl-state", &Variant::nth(3));
    cl.run(500);
    let (_, sp) = cl.plant.get_state();
    let (_, sc) = cl.ctrl.get_state();
    let (n, trace) = (cl.n, cl.trace);
    cl.run(700);
    let expected = cl.signature();
    assert_eq!(cl.plant.set_state(&sp), OK);
    assert_eq!(cl.ctrl.set_state(&sc), OK);
    cl.n = n;
    cl.trace = trace;
    cl.run(700);
    assert_eq!(cl.signature(), expected);
    sp.free_with(&cl.plant);
    sc.free_with(&cl.ctrl);
}

/// Isolation: 32 closed loops, each with its own parameters, run at once on
/// threads, give bit-identical results to the same runs one after another.
#[test]
fn instances_on_threads_are_isolated() {
    const PAIRS: u32 = 32;
    const STEPS: u64 = 2500; // 0.5 s at 2e-4
    let run = |k: u32| {
        let mut cl = ClosedLoop::new(&format!("iso-{k}"), &Variant::nth(k));
        cl.run(STEPS);
        cl.signature()
    };
    let serial: Vec<_> = (0..PAIRS).map(run).collect();
    let barrier = std::sync::Arc::new(std::sync::Barrier::new(PAIRS as usize));
    let handles: Vec<_> = (0..PAIRS)
        .map(|k| {
            let b = barrier.clone();
            std::thread::spawn(move || {
                let mut cl = ClosedLoop::new(&format!("iso-{k}"), &Variant::nth(k));
                b.wait(); // all 64 instances exist before any steps
                cl.run(STEPS);
                cl.signature()
            })
        })
        .collect();
    let parallel: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for k in 0..PAIRS as usize {
        assert_eq!(parallel[k], serial[k], "pair {k}: the parallel run differs from the serial one");
    }
    // And the variants really differ from each other.
    let distinct: std::collections::BTreeSet<u64> = serial.iter().map(|s| s.2).collect();
    assert_eq!(distinct.len(), PAIRS as usize, "the variants do not differ");
}

// ---------------------------------------------------------------------------
// Random call sequences
// ---------------------------------------------------------------------------

#[derive(Debug, Clone)]
enum Op {
    SetupExperiment { tol: Option<f64>, start: f64, stop: Option<f64> },
    Enter,
    Exit,
    Terminate,
    Reset,
    DoStep { t: TimeChoice, h: f64 },
    GetReal(Vec<u32>),
    SetReal(Vec<u32>, Vec<f64>),
    GetInteger(Vec<u32>),
    SetInteger(Vec<u32>, Vec<i32>),
    GetBoolean(Vec<u32>),
    SetBoolean(Vec<u32>, Vec<i32>),
    GetString(Vec<u32>),
    GetState,
    SetState(usize),
    FreeState(usize),
    Serialize(usize),
    Deserialize { from: usize, cut: Option<usize>, flip: Option<(usize, u8)> },
    SetDebugLogging(bool),
    CancelStep,
    GetStatus(i32),
    GetDirectionalDerivative,
}

#[derive(Debug, Clone, Copy)]
enum TimeChoice {
    Current,
    Zero,
    Ahead,
    Value(f64),
}

fn real_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0..10.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-1.0),
        1 => Just(1e300),
        1 => Just(-1e-300),
        1 => any::<f64>(),
    ]
}

fn int_value() -> impl Strategy<Value = i32> {
    prop_oneof![4 => -2..8i32, 1 => Just(i32::MIN), 1 => Just(i32::MAX), 1 => any::<i32>()]
}

/// Value references of the FMU, plus ones that do not exist.
fn vr(vrs: &'static [u32]) -> impl Strategy<Value = u32> {
    prop_oneof![8 => proptest::sample::select(vrs), 1 => Just(u32::MAX), 1 => 0..400u32]
}

/// Communication step sizes. Huge steps are left to the dedicated misuse test
/// (the plant does not refuse them: see huge_step_is_refused_without_hanging).
fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => Just(H),
        2 => Just(5.0 * H),
        1 => Just(1e-3 * H),
        1 => Just(0.0),
        1 => Just(-H),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => 0.0..0.01f64,
    ]
}

fn op(vrs: &'static [u32]) -> impl Strategy<Value = Op> {
    let time = prop_oneof![
        6 => Just(TimeChoice::Current),
        1 => Just(TimeChoice::Zero),
        1 => Just(TimeChoice::Ahead),
        1 => real_value().prop_map(TimeChoice::Value),
    ];
    prop_oneof![
        2 => (proptest::option::of(real_value()), prop_oneof![4 => Just(0.0), 1 => real_value()], proptest::option::of(prop_oneof![Just(1.0), real_value()]))
            .prop_map(|(tol, start, stop)| Op::SetupExperiment { tol, start, stop }),
        3 => Just(Op::Enter),
        3 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        12 => (time, step_size()).prop_map(|(t, h)| Op::DoStep { t, h }),
        3 => proptest::collection::vec(vr(vrs), 0..5).prop_map(Op::GetReal),
        4 => proptest::collection::vec((vr(vrs), real_value()), 0..4)
            .prop_map(|v| { let (a, b) = v.into_iter().unzip(); Op::SetReal(a, b) }),
        1 => proptest::collection::vec(vr(vrs), 0..3).prop_map(Op::GetInteger),
        2 => proptest::collection::vec((vr(vrs), int_value()), 0..3)
            .prop_map(|v| { let (a, b) = v.into_iter().unzip(); Op::SetInteger(a, b) }),
        1 => proptest::collection::vec(vr(vrs), 0..3).prop_map(Op::GetBoolean),
        1 => proptest::collection::vec((vr(vrs), int_value()), 0..3)
            .prop_map(|v| { let (a, b) = v.into_iter().unzip(); Op::SetBoolean(a, b) }),
        1 => proptest::collection::vec(vr(vrs), 0..3).prop_map(Op::GetString),
        2 => Just(Op::GetState),
        2 => (0..4usize).prop_map(Op::SetState),
        1 => (0..4usize).prop_map(Op::FreeState),
        1 => (0..4usize).prop_map(Op::Serialize),
        2 => (0..4usize, proptest::option::of(0..20_000usize), proptest::option::of((0..20_000usize, 1..=255u8)))
            .prop_map(|(from, cut, flip)| Op::Deserialize { from, cut, flip }),
        1 => any::<bool>().prop_map(Op::SetDebugLogging),
        1 => Just(Op::CancelStep),
        1 => (0..5i32).prop_map(Op::GetStatus),
        1 => Just(Op::GetDirectionalDerivative),
    ]
}

fn vrs_of(fmu: &'static Fmu) -> &'static [u32] {
    Box::leak(fmu.variables().map(|v| v.valueReference).collect::<Vec<_>>().into_boxed_slice())
}

/// Runs one random sequence; returns a description of the first violation.
fn run_sequence(fmu: &'static Fmu, ops: &[Op]) -> Result<(), String> {
    SEQUENCES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    CALLS.fetch_add(ops.len(), std::sync::atomic::Ordering::Relaxed);
    let mut i = Instance::new(fmu, "random");
    let quick = i.set_quick_params();
    let mut states: Vec<FmuState> = vec![];
    let mut blobs: Vec<Vec<u8>> = vec![];
    let mut statuses = vec![quick];
    for (k, op) in ops.iter().enumerate() {
        let n_messages = i.message_count();
        let s = match op.clone() {
            Op::SetupExperiment { tol, start, stop } => i.setup_experiment(tol, start, stop),
            Op::Enter => i.enter_initialization_mode(),
            Op::Exit => i.exit_initialization_mode(),
            Op::Terminate => i.terminate(),
            Op::Reset => {
                let s = i.reset();
                statuses.push(i.set_quick_params());
                s
            }
            Op::DoStep { t, h } => {
                let t = match t {
                    TimeChoice::Current => i.time,
                    TimeChoice::Zero => 0.0,
                    TimeChoice::Ahead => i.time + h,
                    TimeChoice::Value(v) => v,
                };
                let s = i.do_step(t, h);
                if s <= WARNING {
                    i.time = t + h;
                }
                s
            }
            Op::GetReal(v) => i.get_reals(&v).0,
            Op::SetReal(v, x) => i.set_reals(&v, &x),
            Op::GetInteger(v) => i.get_integers(&v).0,
            Op::SetInteger(v, x) => i.set_integers(&v, &x),
            Op::GetBoolean(v) => {
                let (s, b) = i.get_booleans(&v);
                if s == OK && b.iter().any(|&x| x != 0 && x != 1) {
                    return Err(format!("op {k}: fmi2GetBoolean returned {b:?}"));
                }
                s
            }
            Op::SetBoolean(v, x) => i.set_booleans(&v, &x),
            Op::GetString(v) => i.get_strings(&v).0,
            Op::GetState => {
                let (s, st) = i.get_state();
                if s == OK {
                    states.push(st);
                }
                s
            }
            Op::SetState(k) => match states.get(k) {
                Some(st) => i.set_state(st),
                None => continue,
            },
            Op::FreeState(k) => {
                if k < states.len() {
                    let mut st = states.remove(k);
                    let s = i.free_state(&mut st);
                    if !st.is_null() {
                        states.push(st);
                    }
                    s
                } else {
                    continue;
                }
            }
            Op::Serialize(k) => match states.get(k) {
                Some(st) => {
                    let (s, b) = i.serialize(st);
                    if s == OK {
                        blobs.push(b);
                    }
                    s
                }
                None => continue,
            },
            Op::Deserialize { from, cut, flip } => {
                let Some(b) = blobs.get(from) else { continue };
                let mut b = b.clone();
                if let Some(c) = cut {
                    b.truncate(c % (b.len() + 1));
                }
                if let Some((at, x)) = flip {
                    if !b.is_empty() {
                        let n = b.len();
                        b[at % n] ^= x;
                    }
                }
                let (s, st) = i.deserialize(&b);
                if s == OK {
                    states.push(st);
                }
                s
            }
            Op::SetDebugLogging(on) => i.set_debug_logging(on, &[]),
            Op::CancelStep => i.cancel_step(),
            Op::GetStatus(kind) => i.get_status(kind).0,
            Op::GetDirectionalDerivative => i.get_directional_derivative(&[], &[]),
        };
        statuses.push(s);
        if !(0..=5).contains(&s.0) {
            return Err(format!("op {k} ({op:?}): status {s} is not an fmi2Status"));
        }
        if s == FATAL {
            return Err(format!("op {k} ({op:?}): fmi2Fatal (a panic in the FMU): {}", i.last()));
        }
        if s >= ERROR && i.message_count() == n_messages {
            return Err(format!("op {k} ({op:?}): {} without a message", status_name(s)));
        }
    }
    for st in states {
        st.free_with(&i);
    }
    Ok(())
}

fn cases() -> u32 {
    std::env::var("CONFORMANCE_PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(if long() {
        100_000
    } else {
        2000
    })
}

/// Sequences and calls run (all FMUs), for the report.
static SEQUENCES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn random_sequences(fmu: &'static Fmu) {
    let vrs = vrs_of(fmu);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    let strategy = proptest::collection::vec(op(vrs), 1..40);
    let result = runner.run(&strategy, |ops| {
        let r = within(20.0, "a random call sequence", move || run_sequence(fmu, &ops));
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        Ok(())
    });
    println!(
        "properties: random sequences so far: {} sequences, {} calls",
        SEQUENCES.load(std::sync::atomic::Ordering::Relaxed),
        CALLS.load(std::sync::atomic::Ordering::Relaxed)
    );
    if let Err(e) = result {
        panic!("{}: {e}", fmu.model_identifier);
    }
}

/// Thousands of random sequences of FMI calls with random arguments (value
/// references that exist and that do not, NaN and extreme values, random step
/// sizes and communication points, random order of init / step / terminate /
/// reset / FMU-state calls, corrupted serialized states): never a crash, never
/// a hang (20 s per sequence), never a status outside 0..=5, never fmi2Fatal,
/// and every fmi2Error comes with a message. 2000 cases per FMU by default;
/// CONFORMANCE_LONG=1 runs 100 000, CONFORMANCE_PROPTEST_CASES=N runs N.
#[test]
fn random_call_sequences_plant() {
    random_sequences(Fmu::plant());
}

#[test]
fn random_call_sequences_controller() {
    random_sequences(Fmu::controller());
}

#[test]
fn random_call_sequences_specimen() {
    random_sequences(Fmu::specimen());
}
