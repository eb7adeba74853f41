//! No heap allocation in doStep, get or set (the hot path of a master's loop),
//! with the DOB on and off, either reference source, and a tunable set of
//! `dob_enabled` during the run. The controller is driven in process through
//! the generic entry points the exported fmi2* symbols call, with a counting
//! allocator.

use fmi2_shell::fmi_raw::fmi2::fmi2Status;
use fmi2_shell::states::Call;
use fmi2_shell::testing::{allocations_in, bytes_allocated_in, CountingAllocator, Driver};
use fmu_controller::variables::*;
use fmu_controller::DobController;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Steps before counting.
const WARM_UP: usize = 10;
/// Counted steps (1 s at 0.2 ms).
const STEPS: usize = 5000;

const INPUTS: [u32; 3] = [PISTON_DISPLACEMENT, TABLE_ACCELERATION, CYLINDER_PRESSURE];
/// What the runner reads at every step (the first feeds the plant).
const OUTPUTS: [u32; 5] =
    [VALVE_COMMAND, DISPLACEMENT_REFERENCE, DISTURBANCE_ESTIMATE, DOB_COMMAND, ACCELERATION_REFERENCE_USED];

fn ok(what: &str, s: fmi2Status) {
    assert_eq!(s, fmi2Status::fmi2OK, "{what}");
}

struct Case {
    name: &'static str,
    dob: bool,
    external_reference: bool,
    /// Communication step (0.2 ms = one sample per step; 1 ms = five).
    h: f64,
    /// Toggle `dob_enabled` (tunable) every this many steps (0 = never).
    toggle_every: usize,
    logging_on: bool,
}

/// Gauss–Seidel rounds from step `k0`: set the sensor inputs (synthetic sines of
/// plausible size) and the reference if external, get the outputs, doStep.
fn gauss_seidel(c: &Driver<DobController>, case: &Case, k0: usize, n: usize) {
    let mut y = [0.0; OUTPUTS.len()];
    for k in k0..k0 + n {
        let t = k as f64 * case.h;
        let s = |f: f64| (std::f64::consts::TAU * f * t).sin();
        if case.external_reference {
            ok("fmi2SetReal", c.set_real(&[ACCELERATION_REFERENCE], &[s(3.0)]));
        }
        ok("fmi2SetReal", c.set_real(&INPUTS, &[1e-3 * s(3.0), 0.9 * s(3.1), 2e5 * s(2.9)]));
        ok("fmi2GetReal", c.get_real(&OUTPUTS, &mut y));
        if case.toggle_every > 0 && k % case.toggle_every == 0 {
            let on = (k / case.toggle_every).is_multiple_of(2);
            ok("fmi2SetBoolean", c.set_boolean_raw(&[DOB_ENABLED], &[on as i32]));
        }
        ok("fmi2DoStep", c.do_step(t, case.h));
    }
}

#[test]
fn gauss_seidel_steps_allocate_nothing() {
    let base = Case { name: "", dob: true, external_reference: false, h: 2e-4, toggle_every: 0, logging_on: true };
    let cases = [
        Case { name: "DOB on, built-in reference", ..base },
        Case { name: "DOB off, built-in reference", dob: false, ..base },
        Case { name: "DOB on, external reference", external_reference: true, ..base },
        Case { name: "DOB on, 1 ms steps (five samples each)", h: 1e-3, ..base },
        // A tunable change is logged under logEvents when logging is on; with
        // logging off it must cost nothing either.
        Case { name: "dob_enabled toggled every 100 steps", toggle_every: 100, logging_on: false, ..base },
    ];
    for case in &cases {
        let c = Driver::<DobController>::new(case.name, case.logging_on);
        ok("fmi2SetupExperiment", c.setup_experiment(0.0, None));
        ok("fmi2SetBoolean", c.set_boolean_raw(&[DOB_ENABLED], &[case.dob as i32]));
        if case.external_reference {
            ok("fmi2SetInteger", c.set_integer(&[REFERENCE_SOURCE], &[SOURCE_EXTERNAL]));
        }
        ok("enter", c.call(Call::EnterInitializationMode));
        ok("exit", c.call(Call::ExitInitializationMode));
        gauss_seidel(&c, case, 0, WARM_UP);
        let ((), n) = allocations_in(|| gauss_seidel(&c, case, WARM_UP, STEPS));
        assert_eq!(n, 0, "{}: {n} heap allocations in {STEPS} steps (get, set, doStep)", case.name);
        assert!(c.messages().is_empty(), "{}: unexpected messages {:?}", case.name, c.messages());
    }
}

/// Bytes the heap is asked for from instantiation to the end of
/// initialization, with the given reference source.
fn initialization_bytes(source: i32, duration: f64) -> u64 {
    let ((), bytes) = bytes_allocated_in(|| {
        let c = Driver::<DobController>::new("initialization", false);
        ok("fmi2SetupExperiment", c.setup_experiment(0.0, None));
        ok("fmi2SetInteger", c.set_integer(&[REFERENCE_SOURCE], &[source]));
        ok("fmi2SetReal", c.set_real(&[REFERENCE_DURATION], &[duration]));
        ok("enter", c.call(Call::EnterInitializationMode));
        ok("exit", c.call(Call::ExitInitializationMode));
    });
    bytes
}

/// With an external reference the built-in signal (8 bytes per sample: 1.6 MB
/// for 40 s at 0.2 ms) is never generated, so a master that feeds the
/// reference keeps none of it in the caches. The built-in case shows that
/// the count would see it; its duration is one no other test uses, so the
/// process-wide cache of the last signal cannot already hold it.
#[test]
fn an_external_reference_builds_no_signal() {
    let duration = 40.125;
    let signal_bytes = (duration / 2e-4) as u64 * 8;
    let builtin = initialization_bytes(SOURCE_BUILTIN, duration);
    assert!(builtin >= signal_bytes, "built-in: {builtin} bytes, the signal alone is {signal_bytes}");
    let external = initialization_bytes(SOURCE_EXTERNAL, duration);
    assert!(external < signal_bytes / 10, "external: {external} bytes at initialization (signal: {signal_bytes})");
    println!("initialization: built-in reference {builtin} bytes, external {external} bytes");
}
