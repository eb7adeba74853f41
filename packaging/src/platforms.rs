//! The platforms an archive holds: the Linux library built here, and any
//! library built elsewhere (Windows, macOS) that the user adds with
//! `--add-binary PLATFORM=DIR`.

use crate::fmus::FmuCrate;
use crate::library::REQUIRED_FUNCTIONS;
use crate::symbols::{exported_functions, format_name, glibc_needed};
use std::path::{Path, PathBuf};

/// An FMI 2.0 platform other than the Linux one built here (FMI 2.0 §2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    Win32,
    Win64,
    Linux32,
    Darwin64,
}

impl Platform {
    pub const ALL: [Platform; 4] = [Platform::Win32, Platform::Win64, Platform::Linux32, Platform::Darwin64];

    /// The folder under `binaries/`.
    pub fn dir(self) -> &'static str {
        match self {
            Platform::Win32 => "win32",
            Platform::Win64 => "win64",
            Platform::Linux32 => "linux32",
            Platform::Darwin64 => "darwin64",
        }
    }

    /// The library's extension on this platform.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Win32 | Platform::Win64 => "dll",
            Platform::Linux32 => "so",
            Platform::Darwin64 => "dylib",
        }
    }

    /// The file cargo writes for library `lib_name` on this platform.
    pub fn cargo_file(self, lib_name: &str) -> String {
        match self {
            Platform::Win32 | Platform::Win64 => format!("{lib_name}.dll"),
            Platform::Linux32 | Platform::Darwin64 => format!("lib{lib_name}.{}", self.extension()),
        }
    }

    /// The binary format a library of this platform has.
    fn format(self) -> &'static str {
        match self {
            Platform::Win32 | Platform::Win64 => "PE",
            Platform::Linux32 => "ELF",
            Platform::Darwin64 => "Mach-O",
        }
    }

    fn parse(s: &str) -> Option<Platform> {
        Platform::ALL.into_iter().find(|p| p.dir() == s)
    }
}

/// `--add-binary PLATFORM=DIR`: DIR holds each FMU's library under the name
/// cargo gives it on PLATFORM (its `target/release`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AddedBinaries {
    pub platform: Platform,
    pub dir: PathBuf,
}

impl AddedBinaries {
    /// Parses `PLATFORM=DIR`, naming the option and value when it cannot.
    pub fn parse(spec: &str) -> Result<AddedBinaries, String> {
        let names = Platform::ALL.map(Platform::dir).join(", ");
        let (platform, dir) = spec
            .split_once('=')
            .ok_or_else(|| format!("--add-binary {spec:?}: expected PLATFORM=DIR, PLATFORM one of {names}"))?;
        let platform = Platform::parse(platform).ok_or_else(|| {
            format!("--add-binary {spec:?}: unknown platform {platform:?} (one of {names}; linux64 is built here)")
        })?;
        if dir.is_empty() {
            return Err(format!("--add-binary {spec:?}: no directory after '='"));
        }
        Ok(AddedBinaries { platform, dir: PathBuf::from(dir) })
    }
}

/// One library going into `binaries/<dir>/<modelIdentifier>.<extension>`.
#[derive(Debug, Clone)]
pub struct Binary {
    /// The folder under `binaries/` (`linux64`, `win64`, ...).
    pub dir: &'static str,
    pub extension: &'static str,
    pub bytes: Vec<u8>,
    /// What the documentation says of it.
    pub description: String,
}

/// Reads `fmu`'s library from `added` and checks that it exports every FMI
/// 2.0 function. A binary format other than the platform's is a warning
/// (printed), not a refusal, so the layout can be tested with any library.
pub fn added_binary(fmu: &FmuCrate, added: &AddedBinaries) -> Result<Binary, String> {
    let p = added.platform;
    let path = added.dir.join(p.cargo_file(fmu.lib_name));
    let bytes = std::fs::read(&path)
        .map_err(|e| format!("--add-binary {}={}: {}: {e}", p.dir(), added.dir.display(), path.display()))?;
    check_exports(&path, &bytes)?;
    let format = format_name(&bytes);
    if format != p.format() {
        eprintln!(
            "packaging: warning: {} is {format}, not the {} a {} library is; added as it is",
            path.display(),
            p.format(),
            p.dir()
        );
    }
    Ok(Binary {
        dir: p.dir(),
        extension: p.extension(),
        bytes,
        description: format!("{} (added, built elsewhere)", p.dir()),
    })
}

/// Refuses a library that does not export every FMI 2.0 function, naming
/// those it lacks.
pub fn check_exports(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let exports = exported_functions(bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let missing: Vec<&str> = REQUIRED_FUNCTIONS
        .iter()
        .copied()
        .filter(|f| exports.binary_search_by(|e| e.as_str().cmp(f)).is_err())
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!("{} does not export {}", path.display(), missing.join(", ")))
    }
}

/// The Linux library built here, described with the glibc it needs.
pub fn linux_binary(bytes: Vec<u8>) -> Result<Binary, String> {
    let floor = glibc_needed(&bytes)?;
    let description = match floor {
        Some(v) => format!("linux64 (x86-64 Linux with glibc {v} or newer)"),
        None => "linux64 (x86-64 Linux)".into(),
    };
    Ok(Binary { dir: "linux64", extension: "so", bytes, description })
}
