//! Makes sure `target/fmu/*.fmu` exist and are current, so that a fresh clone
//! needs one command. The runner never links the model crates: it builds the
//! FMUs the same way a developer does, `cargo run --release -p packaging`, and
//! then loads the archives like any other master.
//!
//! Packaging is not free when nothing changed (it re-zips and re-probes both
//! FMUs: about 7 s here), so it runs only when an archive is missing or older
//! than a source file of a crate that goes into it.

use crate::description::FmiVersion;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::SystemTime;

/// The FMU archives the runner loads.
pub const PLANT_FMU: &str = "ShakingTable.fmu";
pub const CONTROLLER_FMU: &str = "DobController.fmu";
pub const SPECIMEN_FMU: &str = "Specimen.fmu";

/// Crates whose sources end up in the FMUs (relative to the workspace root).
const SOURCE_DIRS: [&str; 10] = [
    "fmu-plant",
    "fmu-controller",
    "fmu-specimen",
    "table-physics",
    "dob-control",
    "fmi-raw",
    "fmi2-shell",
    // The FMI 3.0 archives (target/fmu/fmi3), which packaging writes in the same run.
    "fmi3-shell",
    "model-description",
    "packaging",
];

/// The workspace this binary was built from.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// Where packaging puts the archives: `$CARGO_TARGET_DIR/fmu` or `<workspace>/target/fmu`.
pub fn default_fmu_dir() -> PathBuf {
    ::packaging::fmu_dir()
}

/// Where packaging puts the archives of FMI `version`: [`default_fmu_dir`] for
/// 2.0, its `fmi3` subdirectory for 3.0.
pub fn default_fmu_dir_for(version: FmiVersion) -> PathBuf {
    match version {
        FmiVersion::V2 => default_fmu_dir(),
        FmiVersion::V3 => default_fmu_dir().join("fmi3"),
    }
}

fn modified(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// The newest modification time of any file under `dir` (skipping `target`).
fn newest_under(dir: &Path) -> Option<(SystemTime, PathBuf)> {
    let mut best: Option<(SystemTime, PathBuf)> = None;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            let Ok(ft) = e.file_type() else { continue };
            if ft.is_dir() {
                if e.file_name() != "target" && !e.file_name().to_string_lossy().starts_with('.') {
                    stack.push(p);
                }
            } else if let Some(t) = modified(&p) {
                if best.as_ref().is_none_or(|(b, _)| t > *b) {
                    best = Some((t, p));
                }
            }
        }
    }
    best
}

/// Why the plant and controller FMUs in `fmu_dir` need (re)building, if they do.
#[cfg(test)]
pub fn staleness(fmu_dir: &Path, root: &Path) -> Option<String> {
    staleness_of(fmu_dir, root, &[PLANT_FMU, CONTROLLER_FMU])
}

/// Why the archives `files` in `fmu_dir` need (re)building, if they do.
pub fn staleness_of(fmu_dir: &Path, root: &Path, files: &[&str]) -> Option<String> {
    let mut oldest: Option<SystemTime> = None;
    for &f in files {
        match modified(&fmu_dir.join(f)) {
            None => return Some(format!("{} is missing", fmu_dir.join(f).display())),
            Some(t) => oldest = Some(oldest.map_or(t, |o: SystemTime| o.min(t))),
        }
    }
    let oldest = oldest?;
    SOURCE_DIRS
        .iter()
        .filter_map(|d| newest_under(&root.join(d)))
        .filter(|(t, _)| *t > oldest)
        .max_by_key(|(t, _)| *t)
        .map(|(_, p)| format!("{} is newer than the FMUs", p.display()))
}

/// Builds the FMUs if they are missing or stale (Specimen.fmu too with
/// `specimen`). Packaging's output goes to stderr, so stdout keeps only the
/// runner's results.
pub fn ensure_built(fmu_dir: &Path, specimen: bool) -> Result<()> {
    let root = workspace_root();
    let has_sources = root.join("packaging").join("Cargo.toml").is_file();
    let files: &[&str] =
        if specimen { &[PLANT_FMU, CONTROLLER_FMU, SPECIMEN_FMU] } else { &[PLANT_FMU, CONTROLLER_FMU] };
    let Some(reason) = staleness_of(fmu_dir, &root, files) else { return Ok(()) };
    if !has_sources {
        bail!("{reason}, and the workspace that builds them ({}) is not here; pass --fmu-dir", root.display());
    }
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("shaketable: {reason}; building them: cargo run --release -p packaging");
    let stderr_copy = {
        use std::os::fd::AsFd;
        std::io::stderr().as_fd().try_clone_to_owned().context("duplicating stderr for cargo")?
    };
    let status = Command::new(&cargo)
        .args(["run", "--release", "-p", "packaging"])
        .current_dir(&root)
        .stdin(Stdio::null())
        .stdout(Stdio::from(stderr_copy))
        .status()
        .with_context(|| format!("starting {}", cargo.to_string_lossy()))?;
    if !status.success() {
        bail!("`cargo run --release -p packaging` failed ({status}); see its messages above");
    }
    if let Some(still) = staleness_of(fmu_dir, &root, files) {
        bail!("packaging finished but {still} (is CARGO_TARGET_DIR the same for both?)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_archives_are_stale() {
        let dir = tempfile::tempdir().unwrap();
        let why = staleness(dir.path(), dir.path()).unwrap();
        assert!(why.contains("ShakingTable.fmu is missing"), "{why}");
    }

    #[test]
    fn a_newer_source_makes_the_archives_stale() {
        let root = tempfile::tempdir().unwrap();
        let fmus = root.path().join("fmus");
        std::fs::create_dir_all(&fmus).unwrap();
        std::fs::create_dir_all(root.path().join("table-physics/src")).unwrap();
        std::fs::write(root.path().join("table-physics/src/lib.rs"), "old").unwrap();
        let past = SystemTime::now() - std::time::Duration::from_secs(100);
        let f = std::fs::File::options().write(true).open(root.path().join("table-physics/src/lib.rs")).unwrap();
        f.set_modified(past).unwrap();
        for n in [PLANT_FMU, CONTROLLER_FMU] {
            std::fs::write(fmus.join(n), "zip").unwrap();
        }
        assert_eq!(staleness(&fmus, root.path()), None);
        std::fs::write(root.path().join("table-physics/src/lib.rs"), "new").unwrap();
        let f = std::fs::File::options().write(true).open(root.path().join("table-physics/src/lib.rs")).unwrap();
        f.set_modified(SystemTime::now() + std::time::Duration::from_secs(100)).unwrap();
        assert!(staleness(&fmus, root.path()).unwrap().contains("lib.rs is newer"));
    }
}
