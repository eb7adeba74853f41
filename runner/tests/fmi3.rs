//! The runner's closed loop through the FMI 3.0 archives (`target/fmu/fmi3/`)
//! is bit-identical to the loop through the FMI 2.0 ones (`target/fmu/`): both
//! variants wrap the same model code and the same variable table, and the
//! master makes the same calls in the same order, so every recorded f64 must
//! be equal to the last bit (tolerance zero, compared with `to_bits`).

use runner::batch::{self, Baselines, Batch, Results};
use runner::fmu::{FmiVersion, Fmu};
use runner::master::MasterKind;
use runner::packaging::{default_fmu_dir_for, ensure_built, CONTROLLER_FMU, PLANT_FMU, SPECIMEN_FMU};
use runner::scenario::{Preset, Scenario, Settings, Specimen};
use std::sync::{Mutex, OnceLock};

/// The three archives of `version`, loaded by their explicit paths (built
/// first if missing or stale; both versions come from one packaging run, so
/// the build is serialised).
fn fmus(version: FmiVersion) -> [Fmu; 3] {
    static BUILD: OnceLock<Mutex<()>> = OnceLock::new();
    let dir = default_fmu_dir_for(version);
    {
        let _one_at_a_time = BUILD.get_or_init(|| Mutex::new(())).lock().unwrap_or_else(|e| e.into_inner());
        ensure_built(&dir, true).unwrap_or_else(|e| panic!("building the FMUs: {e:#}"));
    }
    [PLANT_FMU, CONTROLLER_FMU, SPECIMEN_FMU].map(|name| {
        let f = Fmu::load(&dir.join(name)).unwrap_or_else(|e| panic!("{e:#}"));
        // The version is the one the description declares, not the directory's name.
        assert_eq!(f.fmi_version(), version, "{}", f.path.display());
        f
    })
}

/// A 2 s run of `scenario` (and its derived bare-table baseline) through the archives of `version`.
fn run(version: FmiVersion, scenario: &Scenario, master: MasterKind) -> Results {
    let [plant, controller, specimen] = fmus(version);
    let out = tempfile::tempdir().unwrap();
    let b = Batch {
        plant: &plant,
        controller: &controller,
        specimen: Some(&specimen),
        settings: Settings {
            preset: Preset::Tuned,
            seed: None,
            duration: 2.0,
            master,
            step: None,
            external_reference: false,
            sets: vec![],
        },
        scenarios: vec![scenario.clone()],
        baselines: Baselines::Derived,
        out_dir: out.path().to_owned(),
        write_csv: false,
        reference: None,
        jobs: 2,
        trace: false,
    };
    batch::run(&b).unwrap_or_else(|e| panic!("{version}, {}: {e:#}", scenario.name))
}

/// Every recorded number of the two batches, compared bit for bit.
fn assert_bit_identical(v2: &Results, v3: &Results) {
    assert_eq!(v2.outcomes.len(), v3.outcomes.len());
    assert_eq!(v2.steps, 10_000, "2 s at Ts = 2e-4 s");
    for (a, b) in v2.outcomes.iter().zip(&v3.outcomes) {
        let (ra, rb) = (&a.rec, &b.rec);
        let what = &a.scenario.name;
        assert_eq!(what, &b.scenario.name);
        assert_eq!(ra.time.len(), v2.steps + 1, "{what}");
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        assert!(bits(&ra.time) == bits(&rb.time), "{what}: time");
        let names = |r: &runner::master::Recording| r.columns.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
        assert_eq!(names(ra), names(rb), "{what}");
        for (ca, cb) in ra.columns.iter().zip(&rb.columns) {
            if let Some(n) = ca.values.iter().zip(&cb.values).position(|(x, y)| x.to_bits() != y.to_bits()) {
                panic!(
                    "{what}: {} differs first at t = {} s: {:e} (FMI 2.0) vs {:e} (FMI 3.0)",
                    ca.name, ra.time[n], ca.values[n], cb.values[n]
                );
            }
        }
        // The values the FMUs report after initialization, and their warnings.
        assert_eq!(ra.settings, rb.settings, "{what}");
        assert_eq!(ra.warnings, rb.warnings, "{what}");
        assert!(a.metrics.nrmse_vs_reference.to_bits() == b.metrics.nrmse_vs_reference.to_bits(), "{what}");
    }
}

#[test]
fn a_table1_specimen_with_the_dob_is_bit_identical_through_fmi_3() {
    let sc = Scenario::from_flags("6.6".parse::<Specimen>().unwrap(), true);
    let v2 = run(FmiVersion::V2, &sc, MasterKind::GaussSeidel);
    let v3 = run(FmiVersion::V3, &sc, MasterKind::GaussSeidel);
    // The scenario and its bare-table baseline.
    assert_eq!(v3.outcomes.len(), 2);
    assert_bit_identical(&v2, &v3);
}

#[test]
fn the_specimen_fmu_coupling_is_bit_identical_through_fmi_3_with_either_master() {
    let sc = Scenario::specimen_fmu(true);
    for master in [MasterKind::GaussSeidel, MasterKind::Jacobi] {
        let (v2, v3) = (run(FmiVersion::V2, &sc, master), run(FmiVersion::V3, &sc, master));
        // Three FMUs ran: the specimen's outputs are recorded.
        assert!(v3.outcomes[0].rec.columns.iter().any(|c| c.name.starts_with("specimen.")), "{}", master.name());
        assert_bit_identical(&v2, &v3);
    }
}
