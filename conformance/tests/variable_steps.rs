//! A master whose step size changes every step: every step OK and finite,
//! and an FMU state taken mid-run (in place or serialized into another
//! instance) continues bit for bit. Such steps take their own path in the
//! plant and the building (the exponential of a quantized step and a series
//! over the rest, with caches that a restored instance starts without).

use conformance::*;

/// Steps spread uniformly over [0.1, 0.2] ms, each unlike the last: the
/// additive recurrence of the golden ratio (h_k = 0.1 ms (1 + frac(k φ))).
fn step_sizes(n: usize) -> Vec<f64> {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    (1..=n).map(|k| 1e-4 * (1.0 + (k as f64 * phi).fract())).collect()
}

/// Steps `i` by each of `hs` with the FMU's standard inputs set first;
/// every step must be OK with finite outputs. Returns every Real's bits
/// after each step.
fn drive(i: &mut Instance, hs: &[f64], what: &str) -> Vec<Vec<u64>> {
    hs.iter()
        .map(|&h| {
            assert_eq!(i.set_inputs(), OK, "{what}: {}", i.last());
            let t = i.time;
            assert_eq!(i.step(h), OK, "{what}: fmi2DoStep at t = {t}, h = {h:e}: {}", i.last());
            let (s, y) = i.get_reals(&i.fmu.output_vrs());
            assert!(s == OK && y.iter().all(|x| x.is_finite()), "{what} at t = {t}: {y:?}");
            i.real_bits()
        })
        .collect()
}

/// A case: its name, the FMU and the enumerations set in initialization mode.
type Case = (&'static str, &'static Fmu, Vec<(&'static str, i32)>);

/// The cases: each FMU with the specimen laws whose steps differ.
fn cases() -> Vec<Case> {
    let (p, s) = (Fmu::plant(), Fmu::specimen());
    vec![
        ("bare table", p, vec![("specimen_model", 1)]),
        ("6.6 Hz specimen", p, vec![("specimen_model", 2)]),
        ("time-degrading specimen", p, vec![("specimen_model", 3), ("degrading_mode", 1)]),
        ("energy-degrading specimen", p, vec![("specimen_model", 3), ("degrading_mode", 2)]),
        ("Bouc–Wen specimen", p, vec![("specimen_model", 4)]),
        ("external specimen", p, vec![("specimen_model", 5)]),
        ("linear storey", s, vec![("storey_model", 1)]),
        ("Bouc–Wen storey", s, vec![("storey_model", 2)]),
    ]
}

#[test]
fn random_step_sizes_are_finite_and_restore_bit_for_bit() {
    let hs = step_sizes(600);
    for (what, fmu, ints) in cases() {
        let mut a = started(fmu, "vary-a", 0.0, &[], &ints);
        drive(&mut a, &hs[..200], what);
        let t0 = a.time;
        let (s, st) = a.get_state();
        assert_eq!(s, OK, "{what}: {}", a.last());
        let expected = drive(&mut a, &hs[200..], what);

        // Restored into the same instance.
        assert_eq!(a.set_state(&st), OK, "{what}: {}", a.last());
        a.time = t0;
        assert!(drive(&mut a, &hs[200..], what) == expected, "{what}: get/step/set/step differs");

        // Serialized into another instance, whose caches start empty.
        let (s, bytes) = a.serialize(&st);
        assert_eq!(s, OK, "{what}: {}", a.last());
        let mut b = started(fmu, "vary-b", 0.0, &[], &ints);
        let (s, st_b) = b.deserialize(&bytes);
        assert_eq!(s, OK, "{what}: {}", b.last());
        assert_eq!(b.set_state(&st_b), OK, "{what}: {}", b.last());
        b.time = t0;
        assert!(drive(&mut b, &hs[200..], what) == expected, "{what}: serialize/deserialize/step differs");
        st.free_with(&a);
        st_b.free_with(&b);
    }
}
