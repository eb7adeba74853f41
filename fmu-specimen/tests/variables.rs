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
