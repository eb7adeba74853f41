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

/// How the FMU libraries are built.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Build {
    /// `cargo build --release`: linked against this machine's glibc.
    Host,
    /// `cargo zigbuild --release --target x86_64-unknown-linux-gnu.2.17`:
    /// Zig links against glibc 2.17's symbol versions, so the libraries load
    /// on any x86-64 Linux since (RHEL 7, Ubuntu 14.04).
    Portable {
        /// The `cargo-zigbuild` executable.
        zigbuild: PathBuf,
    },
}

/// The Rust target of the portable build; Zig's glibc version is appended.
pub const PORTABLE_TARGET: &str = "x86_64-unknown-linux-gnu";

/// `cargo-zigbuild` on PATH, else in the workspace's `.venv/bin` (where
/// `tests/setup-python.sh` installs it with its Zig, `ziglang`).
pub fn find_zigbuild(ws: &Workspace) -> Result<PathBuf, String> {
    let venv = ws.root.join(".venv").join("bin");
    let on_path = std::env::var_os("PATH").map(|p| std::env::split_paths(&p).collect::<Vec<_>>()).unwrap_or_default();
    on_path.iter().chain(std::iter::once(&venv)).map(|d| d.join("cargo-zigbuild")).find(|p| p.is_file()).ok_or_else(
        || {
            format!(
                "--portable needs cargo-zigbuild, found neither on PATH nor in {}: run tests/setup-python.sh \
                 (it installs cargo-zigbuild and ziglang into .venv), or `pip install cargo-zigbuild ziglang`",
                venv.display()
            )
        },
    )
}

/// `cargo build --release -p <each FMU>` (or its zigbuild for
/// [`Build::Portable`]), its output streamed to ours.
pub fn build_release(ws: &Workspace, fmus: &[FmuCrate], build: &Build) -> Result<(), String> {
    build_release_with(ws, fmus, build, &[])
}

/// As [`build_release`], with `extra` arguments for cargo (features, target directory).
pub fn build_release_with(ws: &Workspace, fmus: &[FmuCrate], build: &Build, extra: &[String]) -> Result<(), String> {
    let mut cmd = match build {
        Build::Host => {
            let mut c = cargo();
            c.args(["build", "--release"]);
            c
        }
        Build::Portable { zigbuild } => {
            let mut c = Command::new(zigbuild);
            c.args(["zigbuild", "--release", "--target"]).arg(format!("{PORTABLE_TARGET}.2.17"));
            // cargo-zigbuild runs `python3 -m ziglang` when no `zig` is on
            // PATH: the Python beside it is the one that has ziglang.
            if let Some(dir) = zigbuild.parent() {
                let path = std::env::var_os("PATH").unwrap_or_default();
                let joined =
                    std::env::join_paths(std::iter::once(dir.to_path_buf()).chain(std::env::split_paths(&path)))
                        .map_err(|e| format!("cannot extend PATH with {}: {e}", dir.display()))?;
                c.env("PATH", joined);
            }
            c
        }
    };
    cmd.current_dir(&ws.root);
    for f in fmus {
        cmd.args(["-p", f.package]);
    }
    cmd.args(extra);
    eprintln!("packaging: running {cmd:?}");
    let status = cmd.status().map_err(|e| format!("cannot run {:?}: {e}", cmd.get_program()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("the release build of the FMU crates failed ({status}); see the compiler output above"))
    }
}

/// The release build of `fmu`'s shared library.
pub fn library_path(ws: &Workspace, fmu: &FmuCrate, build: &Build) -> PathBuf {
    library_path_in(&ws.target_dir, fmu, build)
}

/// The release build of `fmu`'s shared library under the target directory `target`.
pub fn library_path_in(target: &Path, fmu: &FmuCrate, build: &Build) -> PathBuf {
    let dir = match build {
        Build::Host => target.join("release"),
        Build::Portable { .. } => target.join(PORTABLE_TARGET).join("release"),
    };
    dir.join(format!("lib{}.so", fmu.lib_name))
}
