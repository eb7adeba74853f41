//! The platforms an archive holds: the Linux library built here, and any
//! library built elsewhere (Windows, macOS) that the user adds with
//! `--add-binary PLATFORM=DIR`.

use crate::fmus::FmuCrate;
use crate::library::REQUIRED_FUNCTIONS;
use crate::symbols::{exported_functions, format_name, glibc_needed};
use std::path::{Path, PathBuf};

/// A platform other than the x86-64 Linux one built here. FMI 2.0 names
/// platforms `win64`, `darwin64`, ... (FMI 2.0 §2.4); FMI 3.0 by a tuple
/// `x86_64-windows`, `aarch64-darwin`, ... (FMI 3.0 §2.5.1.1). The name says
/// which archive a library goes into, since the two builds export different
/// functions (`fmi2*` or `fmi3*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    Win32,
    Win64,
    Linux32,
    Darwin64,
    X86Windows,
    X86_64Windows,
    X86Linux,
    Aarch64Linux,
    X86_64Darwin,
    Aarch64Darwin,
}

/// The operating systems, for file names and binary formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum System {
    Windows,
    Linux,
    Darwin,
}

impl Platform {
    pub const ALL: [Platform; 10] = [
        Platform::Win32,
        Platform::Win64,
        Platform::Linux32,
        Platform::Darwin64,
        Platform::X86Windows,
        Platform::X86_64Windows,
        Platform::X86Linux,
        Platform::Aarch64Linux,
        Platform::X86_64Darwin,
        Platform::Aarch64Darwin,
    ];

    /// The folder under `binaries/`.
    pub fn dir(self) -> &'static str {
        match self {
            Platform::Win32 => "win32",
            Platform::Win64 => "win64",
            Platform::Linux32 => "linux32",
            Platform::Darwin64 => "darwin64",
            Platform::X86Windows => "x86-windows",
            Platform::X86_64Windows => "x86_64-windows",
            Platform::X86Linux => "x86-linux",
            Platform::Aarch64Linux => "aarch64-linux",
            Platform::X86_64Darwin => "x86_64-darwin",
            Platform::Aarch64Darwin => "aarch64-darwin",
        }
    }

    /// The FMI version whose archives use this platform name: 2 or 3.
    pub fn fmi_version(self) -> u8 {
        match self {
            Platform::Win32 | Platform::Win64 | Platform::Linux32 | Platform::Darwin64 => 2,
            _ => 3,
        }
    }

    fn system(self) -> System {
        match self {
            Platform::Win32 | Platform::Win64 | Platform::X86Windows | Platform::X86_64Windows => System::Windows,
            Platform::Linux32 | Platform::X86Linux | Platform::Aarch64Linux => System::Linux,
            Platform::Darwin64 | Platform::X86_64Darwin | Platform::Aarch64Darwin => System::Darwin,
        }
    }

    /// The library's extension on this platform.
    pub fn extension(self) -> &'static str {
        match self.system() {
            System::Windows => "dll",
            System::Linux => "so",
            System::Darwin => "dylib",
        }
    }

    /// The file cargo writes for library `lib_name` on this platform.
    pub fn cargo_file(self, lib_name: &str) -> String {
        match self.system() {
            System::Windows => format!("{lib_name}.dll"),
            System::Linux | System::Darwin => format!("lib{lib_name}.{}", self.extension()),
        }
    }

    /// The binary format a library of this platform has.
    fn format(self) -> &'static str {
        match self.system() {
            System::Windows => "PE",
            System::Linux => "ELF",
            System::Darwin => "Mach-O",
        }
    }

    /// The functions a library of this platform must export: FMI 2.0's or FMI 3.0's.
    fn required_functions(self) -> &'static [&'static str] {
        match self.fmi_version() {
            2 => REQUIRED_FUNCTIONS,
            _ => fmi_raw::fmi3::FUNCTION_NAMES,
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
        let built_here = "linux64 and x86_64-linux are built here";
        let (platform, dir) = spec
            .split_once('=')
            .ok_or_else(|| format!("--add-binary {spec:?}: expected PLATFORM=DIR, PLATFORM one of {names}"))?;
        let platform = Platform::parse(platform).ok_or_else(|| {
            format!("--add-binary {spec:?}: unknown platform {platform:?} (one of {names}; {built_here})")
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

/// Reads `fmu`'s library from `added` and checks that it exports every
/// function of its platform's FMI version. A binary format other than the platform's is a warning
/// (printed), not a refusal, so the layout can be tested with any library.
pub fn added_binary(fmu: &FmuCrate, added: &AddedBinaries) -> Result<Binary, String> {
    let p = added.platform;
    let path = added.dir.join(p.cargo_file(fmu.lib_name));
    let bytes = std::fs::read(&path)
        .map_err(|e| format!("--add-binary {}={}: {}: {e}", p.dir(), added.dir.display(), path.display()))?;
    check_exports(&path, &bytes, p.required_functions())?;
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

/// The libraries of `added` for archives of FMI version `fmi_version`, in
/// the order of [`Platform::ALL`], each checked by [`added_binary`].
pub fn added_binaries(fmu: &FmuCrate, added: &[AddedBinaries], fmi_version: u8) -> Result<Vec<Binary>, String> {
    let mut added: Vec<&AddedBinaries> = added.iter().filter(|a| a.platform.fmi_version() == fmi_version).collect();
    added.sort_by_key(|a| a.platform);
    added.into_iter().map(|a| added_binary(fmu, a)).collect()
}

/// Refuses a library that does not export every function of `required`,
/// naming those it lacks.
pub fn check_exports(path: &Path, bytes: &[u8], required: &[&str]) -> Result<(), String> {
    let exports = exported_functions(bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let missing: Vec<&str> =
        required.iter().copied().filter(|f| exports.binary_search_by(|e| e.as_str().cmp(f)).is_err()).collect();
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
