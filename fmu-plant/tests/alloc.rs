//! No heap allocation in doStep, get or set (the hot path of a master's loop),
//! for every specimen model. The plant is driven in process through the generic
//! entry points the exported fmi2* symbols call, with a counting allocator.

use fmi2_shell::fmi_raw::fmi2::fmi2Status;
use fmi2_shell::states::Call;
use fmi2_shell::testing::{allocations_in, CountingAllocator, Driver};
use fmu_plant::variables::*;
use fmu_plant::ShakingTable;
use table_physics::{SPECIMEN_13_2HZ, SPECIMEN_3_9HZ};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

const H: f64 = 2e-4;
/// Steps before counting: the first step computes (and caches) e^{Ah}.
const WARM_UP: usize = 10;
/// 1 s: the degrading specimen's drift (0.1-0.6 s below) lies inside.
const STEPS: usize = 5000;

/// What the runner reads at every step (the first three feed the controller).
const OUTPUTS: [u32; 6] = [
    PISTON_DISPLACEMENT,
    TABLE_ACCELERATION_SENSOR,
    CYLINDER_PRESSURE,
    TABLE_ACCELERATION,
    SPECIMEN_FORCE,
    TABLE_DISPLACEMENT,
];

fn ok(what: &str, s: fmi2Status) {
    assert_eq!(s, fmi2Status::fmi2OK, "{what}");
}

/// Steps `n` Gauss–Seidel rounds from step `k0`: get the outputs, set the valve
/// command (a small 5 Hz sine, far from saturation and the stroke limit) and,
/// for the external specimen, the force; then doStep.
fn gauss_seidel(p: &Driver<ShakingTable>, external: bool, k0: usize, n: usize) {
    let mut y = [0.0; OUTPUTS.len()];
    for k in k0..k0 + n {
        let t = k as f64 * H;
        let s = (std::f64::consts::TAU * 5.0 * t).sin();
        ok("fmi2GetReal", p.get_real(&OUTPUTS, &mut y));
        ok("fmi2SetReal", p.set_real(&[VALVE_COMMAND], &[0.01 * s]));
        if external {
            ok("fmi2SetReal", p.set_real(&[SPECIMEN_FORCE_EXTERNAL], &[500.0 * s]));
        }
        ok("fmi2DoStep", p.do_step(t, H));
    }
}

fn plant(name: &str, logging_on: bool, model: i32, reals: &[(u32, f64)], mode: Option<i32>) -> Driver<ShakingTable> {
    let p = Driver::<ShakingTable>::new(name, logging_on);
    ok("fmi2SetupExperiment", p.setup_experiment(0.0, None));
    ok("fmi2SetInteger", p.set_integer(&[SPECIMEN_MODEL], &[model]));
    if let Some(mode) = mode {
        ok("fmi2SetInteger", p.set_integer(&[DEGRADING_MODE], &[mode]));
    }
    for &(vr, x) in reals {
        ok("fmi2SetReal", p.set_real(&[vr], &[x]));
    }
    ok("enter", p.call(Call::EnterInitializationMode));
    ok("exit", p.call(Call::ExitInitializationMode));
    p
}

/// A name, a `specimen_model` and the Real parameters that differ from the defaults.
type Case = (&'static str, i32, &'static [(u32, f64)]);

#[test]
fn gauss_seidel_steps_allocate_nothing_for_any_specimen_model() {
    let cases: &[Case] = &[
        ("none", SPECIMEN_NONE, &[]),
        ("linear 3.9 Hz", SPECIMEN_LINEAR, &[(K_B, SPECIMEN_3_9HZ.k_b), (C_B, SPECIMEN_3_9HZ.c_b)]),
        ("linear 6.6 Hz", SPECIMEN_LINEAR, &[]),
        ("linear 13.2 Hz", SPECIMEN_LINEAR, &[(K_B, SPECIMEN_13_2HZ.k_b), (C_B, SPECIMEN_13_2HZ.c_b)]),
        ("degrading", SPECIMEN_DEGRADING, &[(DEGRADING_T_START, 0.1), (DEGRADING_T_END, 0.6)]),
        ("bouc-wen", SPECIMEN_BOUC_WEN, &[]),
        ("external", SPECIMEN_EXTERNAL, &[]),
        ("linear, noisy drifting sensor", SPECIMEN_LINEAR, &[(NOISE_STD, 0.02), (DRIFT_RATE, 0.01)]),
    ];
    for &(name, model, reals) in cases {
        // Logging on (every category), as the fmi-rs importer instantiates.
        let p = plant(name, true, model, reals, None);
        let external = model == SPECIMEN_EXTERNAL;
        gauss_seidel(&p, external, 0, WARM_UP);
        let ((), n) = allocations_in(|| gauss_seidel(&p, external, WARM_UP, STEPS));
        assert_eq!(n, 0, "{name}: {n} heap allocations in {STEPS} steps (get, set, doStep)");
        assert!(p.messages().is_empty(), "{name}: unexpected messages {:?}", p.messages());
    }
}

#[test]
fn the_energy_degrading_specimen_allocates_nothing() {
    let p = plant("energy-degrading", true, SPECIMEN_DEGRADING, &[], Some(DEGRADING_ENERGY));
    gauss_seidel(&p, false, 0, WARM_UP);
    let ((), n) = allocations_in(|| gauss_seidel(&p, false, WARM_UP, STEPS));
    assert_eq!(n, 0, "{n} heap allocations in {STEPS} steps (get, set, doStep)");
    assert!(p.messages().is_empty(), "unexpected messages {:?}", p.messages());
}

#[test]
fn a_step_longer_than_the_internal_step_allocates_nothing() {
    // 1 ms = five internal sub-steps, with a kink of the degrading stiffness inside one.
    let p =
        plant("long steps", false, SPECIMEN_DEGRADING, &[(DEGRADING_T_START, 0.0105), (DEGRADING_T_END, 0.5)], None);
    ok("warm-up", p.do_step(0.0, 1e-3));
    let ((), n) = allocations_in(|| {
        for k in 1..1000 {
            ok("fmi2SetReal", p.set_real(&[VALVE_COMMAND], &[0.01 * (k as f64 * 0.03).sin()]));
            ok("fmi2DoStep", p.do_step(k as f64 * 1e-3, 1e-3));
        }
    });
    assert_eq!(n, 0, "{n} heap allocations");
}
