//! The shell's rules, driven through its C entry points in process.

mod common;
use common::*;
use fmi2_shell::api;
use fmi2_shell::fmi_raw::fmi2::*;
use fmi2_shell::states::{Call, State};
use std::ffi::CString;

#[test]
fn lag_matches_its_exact_solution() {
    let i = Inst::new("exact");
    i.init(None);
    assert_eq!(i.set_real(U, 2.0), fmi2Status::fmi2OK);
    let mut t = 0.0;
    for n in 0..100 {
        assert_eq!(i.step(t, 0.01), fmi2Status::fmi2OK);
        t = (n + 1) as f64 * 0.01;
    }
    // x(t) = tau·u·(1 − e^{−t/tau}); y = x + d·u, d = 0.5.
    let expected = 2.0 * (1.0 - (-1.0f64).exp()) + 0.5 * 2.0;
    let (s, y) = i.get_real(Y);
    assert_eq!(s, fmi2Status::fmi2OK);
    assert!((y - expected).abs() < 1e-12, "{y} vs {expected}");
}

/// After initialization, setting an input that no output depends on (w)
/// leaves the outputs as they were; setting one they depend on (u), or a
/// step, makes the next get recalculate. Counted, since the values would be
/// the same either way.
#[test]
fn a_get_recalculates_only_after_what_the_outputs_depend_on() {
    let calculations = || CALCULATIONS.with(|n| n.get());
    let i = Inst::new("stale");
    i.init(None);
    assert_eq!(i.step(0.0, 0.01), fmi2Status::fmi2OK);
    let (s, y0) = i.get_real(Y);
    assert_eq!(s, fmi2Status::fmi2OK);
    let after_step = calculations();
    assert_eq!(i.set_real(W, 3.0), fmi2Status::fmi2OK);
    assert_eq!(i.get_real(Y), (fmi2Status::fmi2OK, y0));
    assert_eq!(calculations(), after_step, "w feeds no output: no recalculation");
    assert_eq!(i.set_real(U, 2.0), fmi2Status::fmi2OK);
    let (_, y1) = i.get_real(Y);
    assert_eq!(calculations(), after_step + 1, "u feeds y: one recalculation");
    assert_eq!(y1, y0 + 0.5 * 2.0, "y = x + d u with d = 0.5");
    // w reaches the state through the step: x' = -x/tau + u + w.
    assert_eq!(i.step(0.01, 0.01), fmi2Status::fmi2OK);
    let (_, y2) = i.get_real(Y);
    assert_eq!(calculations(), after_step + 2);
    let x1 = y0; // u was 0 in the first step and d u = 0 then.
    let a = (-0.01f64).exp();
    assert!((y2 - (a * x1 + (1.0 - a) * 5.0 + 1.0)).abs() < 1e-15, "{y2}");
}

#[test]
fn instantiate_refuses_wrong_guid_type_and_null_callbacks() {
    let cb = callbacks();
    let name = CString::new("bad").unwrap();
    let good = CString::new(api::guid::<Lag>()).unwrap();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    // SAFETY: valid pointers or NULL, as each case says.
    unsafe {
        assert!(api::instantiate::<Lag>(name.as_ptr(), fmi2CoSimulation, wrong.as_ptr(), std::ptr::null(), &cb, 0, 0)
            .is_null());
        assert!(last_message("bad").contains("fmuGUID"));
        assert!(api::instantiate::<Lag>(name.as_ptr(), fmi2ModelExchange, good.as_ptr(), std::ptr::null(), &cb, 0, 0)
            .is_null());
        assert!(last_message("bad").contains("fmuType = 0"));
        assert!(api::instantiate::<Lag>(
            name.as_ptr(),
            fmi2CoSimulation,
            good.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0
        )
        .is_null());
        let mut no_logger = cb;
        no_logger.logger = None;
        assert!(api::instantiate::<Lag>(
            name.as_ptr(),
            fmi2CoSimulation,
            good.as_ptr(),
            std::ptr::null(),
            &no_logger,
            0,
            0
        )
        .is_null());
        // A NULL resource location is fine.
        let c = api::instantiate::<Lag>(name.as_ptr(), fmi2CoSimulation, good.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        api::free_instance::<Lag>(c);
    }
}

#[test]
fn illegal_calls_return_error_and_move_to_error_state() {
    let i = Inst::new("illegal");
    assert_eq!(i.step(0.0, 0.1), fmi2Status::fmi2Error);
    assert!(i.last().contains("fmi2DoStep is not allowed in state Instantiated"), "{}", i.last());
    // In Error only what the standard allows: get, reset, free, FMU state.
    assert_eq!(i.call(Call::EnterInitializationMode), fmi2Status::fmi2Error);
    assert_eq!(i.call(Call::Reset), fmi2Status::fmi2OK);
    i.init(None);
    assert_eq!(i.step(0.0, 0.1), fmi2Status::fmi2OK);
}

#[test]
fn the_state_table_matches_the_standard() {
    // Written from FMI 2.0.4 §4.2.4 (co-simulation state machine), not from the code.
    use State::*;
    let expect: &[(Call, &[State])] = &[
        (Call::SetupExperiment, &[Instantiated]),
        (Call::EnterInitializationMode, &[Instantiated]),
        (Call::ExitInitializationMode, &[InitializationMode]),
        (Call::Terminate, &[StepComplete, StepFailed]),
        (Call::DoStep, &[StepComplete]),
        (Call::CancelStep, &[StepInProgress]),
        (Call::SetReal, &[Instantiated, InitializationMode, StepComplete]),
        (Call::GetReal, &[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]),
        (Call::Reset, &[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]),
        (
            Call::FreeInstance,
            &[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error, Fatal],
        ),
        (Call::GetStatus, &[StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated]),
    ];
    for (call, states) in expect {
        for s in State::ALL {
            assert_eq!(call.allowed_in(s), states.contains(&s), "{call:?} in {s:?}");
        }
    }
}

#[test]
fn bad_value_references_types_and_causalities_are_named() {
    let i = Inst::new("vr");
    i.init(None);
    assert_eq!(i.set_real(999, 1.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("value reference 999 does not exist"), "{}", i.last());
    i.call(Call::Reset);
    i.init(None);
    assert_eq!(i.set_real(MODE, 1.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("mode") && i.last().contains("not Real"), "{}", i.last());
    i.call(Call::Reset);
    i.init(None);
    assert_eq!(i.set_real(Y, 1.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("y (value reference 1) is an output"), "{}", i.last());
    i.call(Call::Reset);
    i.init(None);
    assert_eq!(i.set_real(TAU2, 1.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("calculated parameter"), "{}", i.last());
    i.call(Call::Reset);
    i.init(None);
    assert_eq!(i.set_real(TAU, 2.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("tau (value reference 2) is a fixed parameter"), "{}", i.last());
}

#[test]
fn non_finite_and_out_of_range_values_are_refused_and_change_nothing() {
    let i = Inst::new("nan");
    i.init(None);
    i.set_real(U, 1.0);
    assert_eq!(i.get_real(Y).1, 0.5);
    assert_eq!(i.set_real(U, f64::NAN), fmi2Status::fmi2Error);
    assert!(i.last().contains("u = NaN V is not a finite number"), "{}", i.last());
    // A refused value leaves everything as it was (readable in the Error state).
    assert_eq!(i.get_real(U), (fmi2Status::fmi2OK, 1.0));
    assert_eq!(i.get_real(Y).1, 0.5);
    let j = Inst::new("range");
    assert_eq!(j.set_real(TAU, 1000.0), fmi2Status::fmi2Error);
    assert!(j.last().contains("above its maximum 100 s"), "{}", j.last());
    let k = Inst::new("enum");
    let vr = MODE;
    // SAFETY: one element each.
    let s = unsafe { api::set::<Lag, api::Integer>(k.c, &vr, 1, &7) };
    assert_eq!(s, fmi2Status::fmi2Error);
    assert!(k.last().contains("mode = 7 is not an item of enumeration Mode (1=a, 2=b)"), "{}", k.last());
}

#[test]
fn null_arrays_are_fine_with_zero_length_and_refused_otherwise() {
    let i = Inst::new("null");
    i.init(None);
    // SAFETY: NULL arrays, as the cases say.
    unsafe {
        assert_eq!(api::get::<Lag, api::Real>(i.c, std::ptr::null(), 0, std::ptr::null_mut()), fmi2Status::fmi2OK);
        assert_eq!(api::get::<Lag, api::Real>(i.c, std::ptr::null(), 2, std::ptr::null_mut()), fmi2Status::fmi2Error);
    }
    assert!(i.last().contains("vr is NULL but nvr = 2"), "{}", i.last());
}

#[test]
fn do_step_checks_its_arguments() {
    let i = Inst::new("step");
    i.init(Some(1.0));
    assert_eq!(i.step(0.0, 0.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("communicationStepSize = 0 s"), "{}", i.last());
    i.call(Call::Reset);
    i.init(Some(1.0));
    assert_eq!(i.step(0.5, 0.1), fmi2Status::fmi2Error);
    assert!(i.last().contains("is not the last communication point 0 s"), "{}", i.last());
    i.call(Call::Reset);
    i.init(Some(1.0));
    assert_eq!(i.step(0.0, 2.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("past the stop time 1 s"), "{}", i.last());
    i.call(Call::Reset);
    i.init(Some(1.0));
    assert_eq!(i.step(0.0, 1.0), fmi2Status::fmi2OK);
}

#[test]
fn a_panic_becomes_fatal_and_only_free_is_accepted() {
    let i = Inst::new("panic");
    i.set_real(PANIC_AT, 0.0);
    i.init(None);
    assert_eq!(i.step(0.0, 0.1), fmi2Status::fmi2Fatal);
    assert!(i.last().contains("deliberate panic"), "{}", i.last());
    assert_eq!(i.call(Call::Reset), fmi2Status::fmi2Error);
    assert_eq!(i.get_real(Y).0, fmi2Status::fmi2Error);
}

#[test]
fn tunable_parameters_are_checked_by_the_model() {
    let i = Inst::new("tune");
    i.init(None);
    i.set_real(U, 1.0);
    assert_eq!(i.set_real(D, 2.0), fmi2Status::fmi2OK);
    assert_eq!(i.get_real(Y).1, 2.0);
    assert_eq!(i.set_real(D, -1.0), fmi2Status::fmi2Error);
    assert!(i.last().contains("d = -1 must be >= 0"), "{}", i.last());
    assert_eq!(i.get_real(Y).1, 2.0, "the refused value was rolled back");
}

fn run(i: &Inst, from: usize, to: usize) -> f64 {
    for n in from..to {
        i.set_real(U, (n as f64 * 0.3).sin());
        assert_eq!(i.step(n as f64 * 0.01, 0.01), fmi2Status::fmi2OK);
    }
    i.get_real(Y).1
}

#[test]
fn reset_behaves_like_a_fresh_instance() {
    let a = Inst::new("reset-a");
    a.init(None);
    let first = run(&a, 0, 50);
    assert_eq!(a.call(Call::Reset), fmi2Status::fmi2OK);
    a.init(None);
    assert_eq!(run(&a, 0, 50).to_bits(), first.to_bits());
}

#[test]
fn fmu_state_round_trips_bit_identically() {
    let a = Inst::new("state-a");
    a.init(None);
    run(&a, 0, 20);
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instance and out-pointers.
    unsafe {
        assert_eq!(api::get_fmu_state::<Lag>(a.c, &mut st), fmi2Status::fmi2OK);
        let y1 = run(&a, 20, 40);
        assert_eq!(api::set_fmu_state::<Lag>(a.c, st), fmi2Status::fmi2OK);
        assert_eq!(run(&a, 20, 40).to_bits(), y1.to_bits());

        let mut size = 0usize;
        assert_eq!(api::serialized_fmu_state_size::<Lag>(a.c, st, &mut size), fmi2Status::fmi2OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(api::serialize_fmu_state::<Lag>(a.c, st, bytes.as_mut_ptr(), size), fmi2Status::fmi2OK);

        let b = Inst::new("state-b");
        let mut st2: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(api::deserialize_fmu_state::<Lag>(b.c, bytes.as_ptr(), size, &mut st2), fmi2Status::fmi2OK);
        assert_eq!(api::set_fmu_state::<Lag>(b.c, st2), fmi2Status::fmi2OK);
        assert_eq!(run(&b, 20, 40).to_bits(), y1.to_bits());

        // Every single-byte corruption and every truncation is refused.
        for k in 0..size {
            let mut bad = bytes.clone();
            bad[k] ^= 0x5a;
            let mut st3: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                api::deserialize_fmu_state::<Lag>(b.c, bad.as_ptr(), size, &mut st3),
                fmi2Status::fmi2Error,
                "byte {k}"
            );
            api::simple::<Lag>(b.c, Call::Reset);
        }
        for n in [0, 1, 10, size - 1] {
            let mut st3: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                api::deserialize_fmu_state::<Lag>(b.c, bytes.as_ptr(), n, &mut st3),
                fmi2Status::fmi2Error,
                "length {n}"
            );
            api::simple::<Lag>(b.c, Call::Reset);
        }
        // A pointer that is not a live state is refused without being touched.
        let mut junk = [0u64; 8];
        assert_eq!(api::set_fmu_state::<Lag>(b.c, junk.as_mut_ptr() as fmi2FMUstate), fmi2Status::fmi2Error);
        api::simple::<Lag>(b.c, Call::Reset);

        assert_eq!(api::free_fmu_state::<Lag>(a.c, &mut st), fmi2Status::fmi2OK);
        assert!(st.is_null());
        assert_eq!(api::free_fmu_state::<Lag>(b.c, &mut st2), fmi2Status::fmi2OK);
    }
}

#[test]
fn unknown_log_categories_are_refused() {
    let i = Inst::new("log");
    let cats = [CString::new("logEvents").unwrap(), CString::new("logNonsense").unwrap()];
    let ptrs: Vec<fmi2String> = cats.iter().map(|c| c.as_ptr()).collect();
    // SAFETY: two valid strings.
    let s = unsafe { api::set_debug_logging::<Lag>(i.c, 1, 2, ptrs.as_ptr()) };
    assert_eq!(s, fmi2Status::fmi2Error);
    assert!(i.last().contains("unknown log category \"logNonsense\""), "{}", i.last());
}

#[test]
fn warnings_from_the_model_reach_the_logger() {
    let i = Inst::new("warn");
    i.init(None);
    i.set_real(U, 1000.0);
    assert_eq!(i.step(0.0, 0.01), fmi2Status::fmi2Warning);
    assert_eq!(i.last(), "u is large");
}

#[test]
fn instances_on_threads_share_nothing() {
    let handles: Vec<_> = (0..8)
        .map(|k| {
            std::thread::spawn(move || {
                let i = Inst::new(&format!("thread-{k}"));
                i.init(None);
                run(&i, 0, 200).to_bits()
            })
        })
        .collect();
    let first = handles.into_iter().map(|h| h.join().unwrap()).collect::<Vec<_>>();
    let i = Inst::new("serial");
    i.init(None);
    let serial = run(&i, 0, 200).to_bits();
    assert!(first.iter().all(|&b| b == serial));
}
