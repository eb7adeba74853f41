//! The packaged FMU: found by packaging's one function, unzipped once per
//! archive content, loaded through the `fmi-raw` importer, its XML parsed.

use fmi_raw::fmi2::{Functions, Library};
use fmi_rs::model_description::fmi2::{Causality, ModelDescription, ScalarVariable, VariableType};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A packaged FMU, unzipped and loaded once per test process.
pub struct Fmu {
    pub model_identifier: &'static str,
    /// The `.fmu` archive.
    pub archive: PathBuf,
    /// Where it was unzipped.
    pub dir: PathBuf,
    /// `modelDescription.xml` from the archive.
    pub xml: String,
    pub md: ModelDescription,
    pub guid: String,
    /// The library's function table (a copy of `lib.f`, for short calls).
    pub f: Functions,
    /// Keeps the library loaded while `f` is used.
    lib: Library,
}

pub use packaging::{target_dir, workspace_root};

/// `target/fmu/<id>.fmu`, from packaging's one function; if it is missing,
/// packaging runs first (the cargo that runs the tests, from `CARGO`).
pub fn packaged_fmu(model_identifier: &str) -> PathBuf {
    packaging::import::fmu_path(model_identifier).unwrap_or_else(|e| panic!("conformance: {e}"))
}

fn unzip(archive: &Path, model_identifier: &str) -> PathBuf {
    let bytes = std::fs::read(archive).unwrap_or_else(|e| panic!("{}: {e}", archive.display()));
    // One directory per archive content, so reruns reuse it and concurrent test
    // processes never see a half-written library.
    let hash = crc32fast::hash(&bytes);
    let base = target_dir().join("conformance-unpacked");
    let dir = base.join(format!("{model_identifier}-{hash:08x}-{}", bytes.len()));
    if dir.join("modelDescription.xml").exists() {
        return dir;
    }
    let tmp = base.join(format!("{model_identifier}-{hash:08x}.tmp{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("the .fmu is a zip archive");
    zip.extract(&tmp).expect("the .fmu unzips");
    if std::fs::rename(&tmp, &dir).is_err() {
        // Another process won the race; its copy is identical.
        let _ = std::fs::remove_dir_all(&tmp);
    }
    dir
}

impl Fmu {
    fn load(model_identifier: &'static str) -> Fmu {
        let archive = packaged_fmu(model_identifier);
        let dir = unzip(&archive, model_identifier);
        let xml =
            std::fs::read_to_string(dir.join("modelDescription.xml")).expect("modelDescription.xml in the archive");
        let md = ModelDescription::from_string(&xml)
            .unwrap_or_else(|e| panic!("{model_identifier}: the XML does not parse: {e:?}"));
        let so = dir.join("binaries").join("linux64").join(format!("{model_identifier}.so"));
        // SAFETY: loading runs the library's initialisers, and its fmi2 symbols are
        // taken to have the standard's signatures: it is the FMU under test, built
        // from this workspace through the shell's export macro.
        let lib = unsafe { Library::load(&so) }.unwrap_or_else(|e| panic!("{model_identifier}: {e}"));
        let f = lib.f;
        let guid = md.guid.clone();
        Fmu { model_identifier, archive, dir, xml, md, guid, f, lib }
    }

    /// ShakingTable.fmu, loaded once.
    pub fn plant() -> &'static Fmu {
        static F: OnceLock<Fmu> = OnceLock::new();
        F.get_or_init(|| Fmu::load("ShakingTable"))
    }

    /// DobController.fmu, loaded once.
    pub fn controller() -> &'static Fmu {
        static F: OnceLock<Fmu> = OnceLock::new();
        F.get_or_init(|| Fmu::load("DobController"))
    }

    /// Specimen.fmu, loaded once.
    pub fn specimen() -> &'static Fmu {
        static F: OnceLock<Fmu> = OnceLock::new();
        F.get_or_init(|| Fmu::load("Specimen"))
    }

    /// The plant and the controller (the closed-loop pair).
    pub fn both() -> [&'static Fmu; 2] {
        [Fmu::plant(), Fmu::controller()]
    }

    /// Every packaged FMU: what each conformance test that iterates the FMUs covers.
    pub fn all() -> [&'static Fmu; 3] {
        [Fmu::plant(), Fmu::controller(), Fmu::specimen()]
    }

    /// Another FMU than this one (the next in [`Fmu::all`]), for the wrong-FMU cases.
    pub fn other(&self) -> &'static Fmu {
        let all = Fmu::all();
        let k = all.iter().position(|f| f.model_identifier == self.model_identifier).expect("an FMU of Fmu::all()");
        all[(k + 1) % all.len()]
    }

    pub fn var(&self, name: &str) -> &ScalarVariable {
        self.md.variable_by_name(name).unwrap_or_else(|_| panic!("{}: no variable {name}", self.model_identifier))
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).valueReference
    }

    pub fn variables(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.md.modelVariables.iter()
    }

    /// A value reference no variable has.
    pub fn unused_vr(&self) -> u32 {
        let used: std::collections::BTreeSet<u32> = self.variables().map(|v| v.valueReference).collect();
        (0..).find(|vr| !used.contains(vr)).unwrap()
    }

    /// The items of an enumeration type, as (value, name). Read from the XML
    /// itself: fmi-rs 0.3.4 keeps only the first SimpleType of TypeDefinitions.
    pub fn enumeration_items(&self, type_name: &str) -> Vec<(i32, String)> {
        let doc = roxmltree::Document::parse(&self.xml).expect("the archive's XML parses");
        doc.descendants()
            .find(|n| n.has_tag_name("SimpleType") && n.attribute("name") == Some(type_name))
            .map(|t| {
                t.descendants()
                    .filter(|n| n.has_tag_name("Item"))
                    .map(|i| {
                        let value =
                            i.attribute("value").and_then(|v| v.parse().ok()).expect("an Item has an integer value");
                        (value, i.attribute("name").unwrap_or_default().to_owned())
                    })
                    .collect()
            })
            .unwrap_or_else(|| panic!("{}: no enumeration type {type_name}", self.model_identifier))
    }

    /// The outputs, as value references, in XML order.
    pub fn output_vrs(&self) -> Vec<u32> {
        self.variables().filter(|v| v.causality == Causality::Output && is_real(v)).map(|v| v.valueReference).collect()
    }

    /// Every Real variable, as value references, in XML order.
    pub fn real_vrs(&self) -> Vec<u32> {
        self.variables().filter(|v| is_real(v)).map(|v| v.valueReference).collect()
    }

    pub fn types_platform(&self) -> String {
        self.lib.types_platform()
    }

    pub fn version(&self) -> String {
        self.lib.version()
    }

    /// A second, different value of each start value a "variant" run uses, so
    /// that parallel runs differ (see the isolation test).
    pub fn start_real(&self, name: &str) -> f64 {
        match &self.var(name).variableType {
            VariableType::Real { start: Some(s), .. } => s.parse().unwrap(),
            _ => panic!("{name} has no Real start value"),
        }
    }
}

pub fn is_real(v: &ScalarVariable) -> bool {
    matches!(v.variableType, VariableType::Real { .. })
}
