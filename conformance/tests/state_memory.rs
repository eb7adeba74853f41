//! fmi2FreeInstance frees the FMU states its instance made (FMI 2.0 §2.1.5:
//! it frees all memory the instance allocated). Was: 200 controller
//! instances, each with one state taken and never freed, grew resident
//! memory from 21 MB to 658 MB. Its own test binary, one test, so that
//! nothing else allocates in the process while it measures.

use conformance::*;

/// Instantiate, initialize, step, take an FMU state (and a deserialized
/// copy), never free them, free the instance.
fn cycle(fmu: &'static Fmu) {
    let mut i = Instance::new(fmu, "leak");
    i.init(None);
    i.drive(2);
    let (s, st) = i.get_state();
    assert_eq!(s, OK);
    let (_, bytes) = i.serialize(&st);
    let (s, _copy) = i.deserialize(&bytes);
    assert_eq!(s, OK, "{}", i.last());
    i.free();
}

/// 1000 cycles per FMU after a warm-up of 100. Each cycle leaves two states
/// unfreed by the master: at least 4 kB each serialized, and in memory the
/// plant's carries its cached discretisations (about 10 kB) and the
/// controller's its filters. Were they kept, 1000 cycles would add more than
/// 8 MB; the bound, 2 MiB, is above the allocator's noise (measured < 1 MiB
/// for the 100 000-cycle test in memory.rs).
#[test]
fn unfreed_fmu_states_go_with_their_instance() {
    const WARMUP: usize = 100;
    const CYCLES: usize = 1000;
    const BOUND_KB: u64 = 2 * 1024;
    for fmu in Fmu::all() {
        for _ in 0..WARMUP {
            cycle(fmu);
        }
        let before = vm_rss_kb();
        for _ in 0..CYCLES {
            cycle(fmu);
        }
        let after = vm_rss_kb();
        println!("{}: VmRSS {before} kB -> {after} kB over {CYCLES} cycles", fmu.model_identifier);
        assert!(
            after <= before + BOUND_KB,
            "{}: VmRSS grew from {before} kB to {after} kB over {CYCLES} cycles with unfreed FMU states",
            fmu.model_identifier
        );
    }
}
