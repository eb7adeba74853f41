//! Loading the packaged FMUs as any master does, for the workspace's tests:
//! unzip `target/fmu/<id>.fmu`, read its modelDescription.xml and open its
//! binary with the `fmi-rs` importer.
//!
//! This stays an independent importer on purpose: the shell and the `fmi-raw`
//! importer share one declaration of the C types, so a mistake in it would be
//! the same on both sides of the ABI; fmi-rs declares them on its own.

use fmi_rs::fmi2::types::fmi2Status;
use fmi_rs::fmi2::{log::Logger, CS, FMU2};
use fmi_rs::model_description::fmi2::ModelDescription;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

/// One unpacked FMU: its folder and its parsed description.
pub struct Unpacked {
    pub dir: PathBuf,
    pub description: ModelDescription,
    pub model_identifier: String,
}

/// Messages an instance logged, for tests to assert on.
#[derive(Default)]
pub struct Captured(pub Mutex<Vec<(fmi2Status, String)>>);

impl Logger for Captured {
    fn log_call(&self, _status: fmi2Status, _message: &str) {}
    fn log_message(&self, status: fmi2Status, _category: &str, message: &str) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push((status, message.to_owned()));
    }
}

impl Captured {
    pub fn last(&self) -> String {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).last().map(|m| m.1.clone()).unwrap_or_default()
    }
}

/// The `.fmu` of `model_identifier` in [`crate::fmu_dir`], packaged first if it
/// is missing (one packaging run at a time in this process).
pub fn fmu_path(model_identifier: &str) -> Result<PathBuf, String> {
    static BUILD: Mutex<()> = Mutex::new(());
    let _one_at_a_time = BUILD.lock().unwrap_or_else(|e| e.into_inner());
    let path = crate::fmu_dir().join(format!("{model_identifier}.fmu"));
    if !path.exists() {
        let ws = crate::cargo::workspace()?;
        eprintln!("{} is missing; running cargo run --release -p packaging", path.display());
        let status = std::process::Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
            .args(["run", "--release", "-p", "packaging", "--manifest-path"])
            .arg(ws.root.join("Cargo.toml"))
            .status()
            .map_err(|e| format!("cannot run packaging: {e}"))?;
        if !status.success() || !path.exists() {
            return Err(format!("packaging did not produce {}", path.display()));
        }
    }
    Ok(path)
}

/// Unpacks an FMU once per process (tests share the folder).
pub fn unpack(model_identifier: &str) -> Result<&'static Unpacked, String> {
    static CACHE: OnceLock<Mutex<Vec<&'static Unpacked>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(u) = c.iter().find(|u| u.model_identifier == model_identifier) {
        return Ok(u);
    }
    let fmu = fmu_path(model_identifier)?;
    // One folder per process: test binaries run concurrently.
    let ws = crate::cargo::workspace()?;
    let dir = ws.target_dir.join("fmu-unpacked").join(format!("{model_identifier}-{}", std::process::id()));
    fmi_rs::zip::extract_zip_archive(&fmu, &dir).map_err(|e| format!("cannot unzip {}: {e:?}", fmu.display()))?;
    let description = ModelDescription::from_path(&dir.join("modelDescription.xml"))
        .map_err(|e| format!("cannot read the modelDescription.xml of {}: {e:?}", fmu.display()))?;
    let u: &'static Unpacked =
        Box::leak(Box::new(Unpacked { dir, description, model_identifier: model_identifier.into() }));
    c.push(u);
    Ok(u)
}

impl Unpacked {
    /// A new co-simulation instance, with its messages captured.
    pub fn instantiate(&self, name: &str) -> Result<(Arc<FMU2<CS>>, Arc<Captured>), String> {
        let log = Arc::new(Captured::default());
        let fmu = FMU2::<CS>::new(
            &self.dir,
            &self.model_identifier,
            name,
            &self.description.guid,
            false,
            true,
            false,
            log.clone(),
            false,
        )
        .map_err(|e| format!("cannot instantiate {}: {e:?}", self.model_identifier))?;
        Ok((fmu, log))
    }

    /// The value reference of a variable, by name.
    pub fn vr(&self, name: &str) -> u32 {
        self.description
            .variable_by_name(name)
            .unwrap_or_else(|_| panic!("{} has no variable {name}", self.model_identifier))
            .valueReference
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }
}
