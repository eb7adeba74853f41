//! Long runs of the closed loop: the final state is the same, bit for bit,
//! whether the run is done in one go or in pieces with the FMU state saved and
//! restored between them.
//!
//! Default: 10 minutes of simulated time (3 000 000 steps of 2e-4 s) in 30
//! pieces — measured at about 9 s per test on this machine, so the full length
//! is the default. CONFORMANCE_LONG=1: one hour (18 000 000 steps) in 60 pieces.

use conformance::closed_loop::{ClosedLoop, Variant, H};
use conformance::*;

fn budget() -> (u64, u64) {
    if long() {
        (18_000_000, 60)
    } else {
        (3_000_000, 30)
    }
}

fn one_go(name: &str, steps: u64) -> (Vec<u64>, Vec<u64>, u64) {
    let mut cl = ClosedLoop::new(name, &Variant::long_run());
    cl.run(steps);
    cl.signature()
}

/// Between pieces: fmi2GetFMUstate, a detour of 1000 steps with a different
/// valve command (so that restoring really matters), fmi2SetFMUstate.
#[test]
fn long_run_in_pieces_with_get_and_set_state() {
    let (steps, pieces) = budget();
    let t = std::time::Instant::now();
    let expected = one_go("long-one-go", steps);
    let t_one = t.elapsed();
    let mut cl = ClosedLoop::new("long-pieces", &Variant::long_run());
    for p in 0..pieces {
        cl.run(steps / pieces);
        if p + 1 == pieces {
            break;
        }
        let (s1, sp) = cl.plant.get_state();
        let (s2, sc) = cl.ctrl.get_state();
        assert_eq!((s1, s2), (OK, OK));
        let (n, trace) = (cl.n, cl.trace);
        for _ in 0..1000 {
            cl.step();
        }
        assert_eq!(cl.plant.set_state(&sp), OK);
        assert_eq!(cl.ctrl.set_state(&sc), OK);
        cl.n = n;
        cl.trace = trace;
        sp.free_with(&cl.plant);
        sc.free_with(&cl.ctrl);
    }
    assert_eq!(cl.n, steps);
    assert_eq!(
        cl.signature(),
        expected,
        "{} s simulated: the run in pieces differs from the run in one go",
        steps as f64 * H
    );
    println!(
        "long run: {} steps ({} s simulated): one go {:.1} s, total {:.1} s",
        steps,
        steps as f64 * H,
        t_one.as_secs_f64(),
        t.elapsed().as_secs_f64()
    );
}

/// Between pieces: serialize both FMU states, free both instances, instantiate
/// new ones, deserialize and set the states there, go on.
#[test]
fn long_run_in_pieces_with_serialized_state() {
    let (steps, pieces) = budget();
    let expected = one_go("long-one-go-ser", steps);
    let mut cl = ClosedLoop::new("long-ser", &Variant::long_run());
    for p in 0..pieces {
        cl.run(steps / pieces);
        if p + 1 == pieces {
            break;
        }
        for inst in [&mut cl.plant, &mut cl.ctrl] {
            let (s, st) = inst.get_state();
            assert_eq!(s, OK);
            let (s, bytes) = inst.serialize(&st);
            assert_eq!(s, OK);
            st.free_with(inst);
            let fresh = Instance::new(inst.fmu, &format!("long-ser-{p}"));
            let (s, st) = fresh.deserialize(&bytes);
            assert_eq!(s, OK, "{}", fresh.last());
            assert_eq!(fresh.set_state(&st), OK, "{}", fresh.last());
            st.free_with(&fresh);
            let old = std::mem::replace(inst, fresh);
            old.free();
        }
    }
    assert_eq!(cl.n, steps);
    assert_eq!(
        cl.signature(),
        expected,
        "{} s simulated: the run through serialized states differs from the run in one go",
        steps as f64 * H
    );
}
