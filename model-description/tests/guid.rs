//! The GUID follows the table: same table, same GUID; any change, a new one.

mod common;
use common::*;
use model_description::guid::guid;
use model_description::*;

#[test]
fn format_is_fmi_style() {
    let g = guid(&SAMPLE);
    assert_eq!(g.len(), 38);
    assert!(g.starts_with('{') && g.ends_with('}'));
    let parts: Vec<usize> = g[1..37].split('-').map(str::len).collect();
    assert_eq!(parts, [8, 4, 4, 4, 12]);
    assert!(g[1..37].chars().all(|c| c == '-' || c.is_ascii_hexdigit()));
}

#[test]
fn same_table_same_guid() {
    assert_eq!(guid(&SAMPLE), guid(&with_variables(VARIABLES.to_vec())));
}

#[test]
fn any_change_changes_it() {
    let base = guid(&SAMPLE);
    let real = |start| Kind::Real { unit: Some("s"), start: Some(start), min: None, max: None };
    let changed = [
        with_changed("Ts", |v| v.kind = real(f64::from_bits(2e-4f64.to_bits() + 1))),
        with_changed("Ts", |v| v.kind = real(2e-4).clone_with_unit("1")),
        with_changed("Ts", |v| v.description = "other"),
        with_changed("Ts", |v| v.vr = 99),
        with_changed("Ts", |v| v.variability = Variability::Tunable),
        with_changed("valve_feedthrough", |v| v.depends_on = Some(&["valve_command"])),
        with_changed("table_displacement", |v| v.depends_on = Some(&[])),
        with_changed("noise_seed", |v| v.initial = None),
        with_changed("specimen_model", |v| v.kind = Kind::Enumeration { type_name: "SpecimenModel", start: Some(1) }),
        ModelInfo { model_identifier: "Other", ..SAMPLE },
        ModelInfo { description: "x", ..SAMPLE },
        ModelInfo { default_experiment: DefaultExperiment { stop_time: 41.0, ..SAMPLE.default_experiment }, ..SAMPLE },
        ModelInfo { enumerations: &[EnumType { description: "x", ..SPECIMEN_MODEL }], ..SAMPLE },
        with_variables(VARIABLES[..VARIABLES.len() - 1].to_vec()),
    ];
    for (i, info) in changed.iter().enumerate() {
        assert_ne!(guid(info), base, "change {i} kept the GUID");
    }
}

/// Tests only: the same Real kind with another unit.
trait WithUnit {
    fn clone_with_unit(self, unit: &'static str) -> Kind;
}
impl WithUnit for Kind {
    fn clone_with_unit(self, u: &'static str) -> Kind {
        match self {
            Kind::Real { start, min, max, .. } => Kind::Real { unit: Some(u), start, min, max },
            k => k,
        }
    }
}
