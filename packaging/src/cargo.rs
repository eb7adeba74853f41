//! Runs cargo: where the workspace and its target directory are, and the release
//! build of the FMU libraries.

use crate::fmus::FmuCrate;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root and the target directory, as `cargo metadata` reports them
/// (so `CARGO_TARGET_DIR` and `.cargo/config.toml` are honoured).
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Directory holding the workspace's `Cargo.toml`.
    pub root: PathBuf,
    /// Cargo's target directory.
    pub target_dir: PathBuf,
}

/// The cargo that runs us (`CARGO`, set by `cargo run`), else the one on PATH.
fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

/// Asks `cargo metadata` about the workspace this crate belongs to.
pub fn workspace() -> Result<Workspace, String> {
    // packaging/ sits directly in the workspace root.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
    let out = cargo()
        .args(["metadata", "--format-version", "1", "--no-deps", "--manifest-path"])
        .arg(&manifest)
        .output()
        .map_err(|e| format!("cannot run cargo metadata: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "cargo metadata --manifest-path {} failed ({}):\n{}",
            manifest.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let meta: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("cargo metadata printed no JSON: {e}"))?;
    let path = |key: &str| meta[key].as_str().map(PathBuf::from).ok_or_else(|| format!("cargo metadata has no {key}"));
    Ok(Workspace { root: path("workspace_root")?, target_dir: path("target_directory")? })
}

/// `cargo build --release -p <each FMU>`, its output streamed to ours.
pub fn build_release(ws: &Workspace, fmus: &[FmuCrate]) -> Result<(), String> {
    let mut cmd = cargo();
    cmd.current_dir(&ws.root).args(["build", "--release"]);
    for f in fmus {
        cmd.args(["-p", f.package]);
    }
    eprintln!("packaging: running {cmd:?}");
    let status = cmd.status().map_err(|e| format!("cannot run cargo build: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("cargo build --release of the FMU crates failed ({status}); see the compiler output above"))
    }
}

/// The release build of `fmu`'s shared library.
pub fn library_path(ws: &Workspace, fmu: &FmuCrate) -> PathBuf {
    ws.target_dir.join("release").join(format!("lib{}.so", fmu.lib_name))
}
