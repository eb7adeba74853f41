//! The variable table's start values are the physics crate's documented
//! defaults (Table 1, the 6.6 Hz specimen, the limits and a silent accelerometer).

use fmi2_shell::Values;
use fmu_plant::variables::*;
use table_physics::{Accelerometer, Limits, Specimen, SPECIMEN_3_9HZ, SPECIMEN_6_6HZ, TABLE1};

#[test]
fn start_values_are_table_1_and_the_documented_defaults() {
    let v = Values::from_start(&INFO);
    let cfg = fmu_plant::config(&v).unwrap();
    assert_eq!(cfg.params, TABLE1);
    assert_eq!(cfg.specimen, Specimen::None);
    assert_eq!(cfg.limits, Limits::default());
    assert_eq!(Accelerometer { seed: 0, ..cfg.sensor }, Accelerometer::default());
    assert_eq!((v.r(M_B), v.r(K_B), v.r(C_B)), (SPECIMEN_6_6HZ.m_b, SPECIMEN_6_6HZ.k_b, SPECIMEN_6_6HZ.c_b));
    assert_eq!(v.r(K_B_END), SPECIMEN_3_9HZ.k_b);
}

#[test]
fn physics_errors_name_the_fmu_variable() {
    let mut v = Values::from_start(&INFO);
    v.integer[SPECIMEN_MODEL as usize] = SPECIMEN_DEGRADING;
    v.real[DEGRADING_T_END as usize] = 1.0;
    let e = <fmu_plant::ShakingTable as fmi2_shell::Model>::new(&v).err().unwrap();
    assert!(e.starts_with("degrading_t_"), "{e}");
    let mut v = Values::from_start(&INFO);
    v.real[NOISE_STD as usize] = -1.0;
    let e = <fmu_plant::ShakingTable as fmi2_shell::Model>::new(&v).err().unwrap();
    assert!(e.starts_with("accelerometer_noise_std = -1"), "{e}");
}

#[test]
fn bouc_wen_and_energy_degrading_map_onto_the_physics() {
    use table_physics::{BOUC_WEN_DEFAULT, ENERGY_DAMAGE_DEFAULT};
    let s = SPECIMEN_6_6HZ;
    let mut v = Values::from_start(&INFO);
    v.integer[SPECIMEN_MODEL as usize] = SPECIMEN_BOUC_WEN;
    assert_eq!(
        fmu_plant::config(&v).unwrap().specimen,
        Specimen::BoucWen { m_b: s.m_b, k_b: s.k_b, c_b: s.c_b, law: BOUC_WEN_DEFAULT }
    );
    // degrading stays time-based by default (the docs/scenarios.md#the-degrading-specimen scenario) ...
    let mut v = Values::from_start(&INFO);
    v.integer[SPECIMEN_MODEL as usize] = SPECIMEN_DEGRADING;
    assert!(matches!(fmu_plant::config(&v).unwrap().specimen, Specimen::Degrading { .. }));
    // ... and energy-based on request.
    v.integer[DEGRADING_MODE as usize] = DEGRADING_ENERGY;
    assert_eq!(
        fmu_plant::config(&v).unwrap().specimen,
        Specimen::EnergyDegrading { m_b: s.m_b, k_b: s.k_b, c_b: s.c_b, damage: ENERGY_DAMAGE_DEFAULT }
    );
    v.real[DAMAGE_MAX as usize] = 1.0;
    let e = <fmu_plant::ShakingTable as fmi2_shell::Model>::new(&v).err().unwrap();
    assert!(e.starts_with("damage_max = 1 must be in [0, 1)"), "{e}");
    let mut v = Values::from_start(&INFO);
    v.integer[SPECIMEN_MODEL as usize] = SPECIMEN_BOUC_WEN;
    v.real[BOUC_WEN_GAMMA as usize] = 0.9;
    let e = <fmu_plant::ShakingTable as fmi2_shell::Model>::new(&v).err().unwrap();
    assert!(e.starts_with("bouc_wen_beta = 0.5 and bouc_wen_gamma = 0.9"), "{e}");
}

/// The shell refuses a value outside a row's [min, max] at the set; it must
/// refuse nothing the physics would accept. So a value just outside either
/// bound (the next double) is refused by the physics too, under one of the
/// specimen models that reads the field. The one exception is
/// load_cell_gain_error, whose ±0.5 is narrower than the physics' > -1 on purpose.
#[test]
fn bounds_refuse_only_what_the_physics_refuses() {
    use fmi2_shell::model_description::Kind;
    let models = [
        (SPECIMEN_LINEAR, DEGRADING_TIME),
        (SPECIMEN_DEGRADING, DEGRADING_TIME),
        (SPECIMEN_DEGRADING, DEGRADING_ENERGY),
        (SPECIMEN_BOUC_WEN, DEGRADING_TIME),
    ];
    let mut checked = 0;
    for row in ROWS.iter().filter(|r| r.read.is_some() && r.var.name != "load_cell_gain_error") {
        let Kind::Real { min, max, .. } = row.var.kind else { panic!("{} is not a Real", row.var.name) };
        for x in [min.map(f64::next_down), max.map(f64::next_up)].into_iter().flatten() {
            let refused = models.iter().any(|&(model, mode)| {
                let mut v = Values::from_start(&INFO);
                v.integer[SPECIMEN_MODEL as usize] = model;
                v.integer[DEGRADING_MODE as usize] = mode;
                v.real[row.var.vr as usize] = x;
                fmu_plant::config(&v).is_err()
            });
            assert!(refused, "{} = {x:e} is outside the table's bounds but the physics accepts it", row.var.name);
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} bounds checked");
}

/// A relation names both FMU variables, renamed through the table's rows.
#[test]
fn a_relation_names_both_fmu_variables() {
    let mut v = Values::from_start(&INFO);
    v.integer[SPECIMEN_MODEL as usize] = SPECIMEN_DEGRADING;
    v.real[DEGRADING_T_END as usize] = 1.0;
    let e = fmu_plant::config(&v).err().unwrap();
    assert_eq!(e, "degrading_t_start = 8 s must be < degrading_t_end = 1 s");
}
