//! Specimen.fmu's variable table: per-storey blocks, start values, and
//! errors that name the storey's variable.

use fmi2_shell::{Model, Values};
use fmu_specimen::variables::*;
use table_physics::{Building, BOUC_WEN_DEFAULT, STOREY_6_6HZ};

#[test]
fn start_values_are_the_6_6_hz_specimen_as_one_storey() {
    let v = Values::from_start(&INFO);
    assert_eq!(fmu_specimen::config(&v).unwrap(), Building::uniform(1, STOREY_6_6HZ));
}

#[test]
fn every_storey_has_its_block_of_variables() {
    for k in 1..=MAX_STOREYS as u32 {
        for (base, name) in [
            (MASS, "m_"),
            (STIFFNESS, "k_"),
            (DAMPING, "c_"),
            (YIELD_DRIFT, "yield_drift_"),
            (STOREY_DRIFT, "storey_drift_"),
            (STOREY_FORCE, "storey_force_"),
            (FLOOR_DISPLACEMENT, "floor_displacement_"),
            (FLOOR_ACCELERATION, "floor_acceleration_"),
            (STOREY_HYSTERESIS, "storey_hysteresis_"),
            (MODE_FREQUENCY, "mode_frequency_"),
        ] {
            assert_eq!(INFO.by_vr(base + k - 1).map(|v| v.name), Some(format!("{name}{k}").as_str()));
        }
    }
    let mut vrs: Vec<u32> = INFO.variables.iter().map(|v| v.vr).collect();
    vrs.sort();
    vrs.dedup();
    assert_eq!(vrs.len(), INFO.variables.len(), "value references are unique");
}

#[test]
fn bouc_wen_storeys_take_their_own_yield_drift() {
    let mut v = Values::from_start(&INFO);
    v.integer[STOREYS as usize] = 3;
    v.integer[STOREY_MODEL as usize] = STOREY_BOUC_WEN;
    v.real[(YIELD_DRIFT + 2) as usize] = 5e-3;
    let b = fmu_specimen::config(&v).unwrap();
    assert_eq!(b.storeys.len(), 3);
    assert_eq!(b.storeys[0].hysteresis, Some(BOUC_WEN_DEFAULT));
    assert_eq!(b.storeys[2].hysteresis.unwrap().yield_displacement, 5e-3);
}

#[test]
fn errors_name_the_storey_variable() {
    let mut v = Values::from_start(&INFO);
    v.integer[STOREYS as usize] = 3;
    v.real[(STIFFNESS + 2) as usize] = -1.0;
    let e = <fmu_specimen::Specimen as Model>::new(&v).err().unwrap();
    assert!(e.starts_with("k_3 = -1 N/m must be > 0"), "{e}");
    // Storeys above N are not checked: they are not simulated.
    v.integer[STOREYS as usize] = 2;
    assert!(<fmu_specimen::Specimen as Model>::new(&v).is_ok());
    v.integer[STOREY_MODEL as usize] = STOREY_BOUC_WEN;
    v.real[(YIELD_DRIFT + 1) as usize] = 0.0;
    let e = <fmu_specimen::Specimen as Model>::new(&v).err().unwrap();
    assert!(e.starts_with("yield_drift_2 = 0 m must be > 0"), "{e}");
}

/// The shell refuses a value outside a row's [min, max] at the set; it must
/// refuse nothing the physics would accept. So a value just outside either
/// bound (the next double) of a storey-1 or shared parameter is refused by
/// the physics too, for a one-storey Bouc–Wen building (which reads them all).
#[test]
fn bounds_refuse_only_what_the_physics_refuses() {
    use fmi2_shell::model_description::{Causality, Kind};
    let mut checked = 0;
    let storey_1 = |name: &str| !name.contains('_') || name.ends_with("_1") || name.starts_with("bouc_wen_");
    for var in INFO.variables.iter().filter(|v| v.causality == Causality::Parameter && storey_1(v.name)) {
        let Kind::Real { min, max, .. } = var.kind else { continue };
        for x in [min.map(f64::next_down), max.map(f64::next_up)].into_iter().flatten() {
            let mut v = Values::from_start(&INFO);
            v.integer[STOREY_MODEL as usize] = STOREY_BOUC_WEN;
            v.real[var.vr as usize] = x;
            let refused = fmu_specimen::config(&v).map_or(true, |b| b.validate().is_err());
            assert!(refused, "{} = {x:e} is outside the table's bounds but the physics accepts it", var.name);
            checked += 1;
        }
    }
    assert_eq!(checked, 16, "m_1, k_1, c_1, yield_drift_1 and the four bouc_wen_*, two bounds each");
}

/// Every Real parameter is read through its row (no value-reference
/// arithmetic elsewhere): set each to its own value, every one lands in the
/// storey (or the shared Bouc–Wen shape) its row names. Exact equality: the
/// values are copied, not computed.
#[test]
fn every_real_parameter_lands_where_its_row_says() {
    use fmi2_shell::model_description::{Causality, Kind};
    let mut v = Values::from_start(&INFO);
    v.integer[STOREYS as usize] = MAX_STOREYS as i32;
    v.integer[STOREY_MODEL as usize] = STOREY_BOUC_WEN;
    // Distinct, valid values: 1 + vr/1000 is in every parameter's bounds
    // (positive, alpha in [0, 1] excepted, n >= 1).
    let value = |vr: u32| if vr == BOUC_WEN_ALPHA { 0.25 } else { 1.0 + vr as f64 / 1000.0 };
    for row in &ROWS {
        if row.var.causality == Causality::Parameter && matches!(row.var.kind, Kind::Real { .. }) {
            assert!(row.read.is_some(), "{} has no field", row.var.name);
            v.real[row.var.vr as usize] = value(row.var.vr);
        }
    }
    let b = fmu_specimen::config(&v).unwrap();
    for (k, s) in b.storeys.iter().enumerate() {
        let k = k as u32;
        assert_eq!((s.mass, s.stiffness, s.damping), (value(MASS + k), value(STIFFNESS + k), value(DAMPING + k)));
        let h = s.hysteresis.unwrap();
        assert_eq!(h.yield_displacement, value(YIELD_DRIFT + k));
        assert_eq!(
            (h.alpha, h.beta, h.gamma, h.n),
            (0.25, value(BOUC_WEN_BETA), value(BOUC_WEN_GAMMA), value(BOUC_WEN_N))
        );
    }
}
