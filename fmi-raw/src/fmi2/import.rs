//! The one raw importer: a shared library loaded with `libloading`, every FMI 2.0
//! function resolved into a [`Functions`] table.

use super::functions::Functions;
use std::ffi::{c_char, CStr};
use std::path::{Path, PathBuf};

/// Why [`Library::load`] failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LoadError {
    /// The dynamic loader refused the file.
    Open { path: PathBuf, reason: String },
    /// The library loaded, but does not export these FMI 2.0 functions.
    MissingFunctions { path: PathBuf, names: Vec<&'static str> },
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadError::Open { path, reason } => write!(f, "cannot load {}: {reason}", path.display()),
            LoadError::MissingFunctions { path, names } => {
                write!(f, "{} does not export {}", path.display(), names.join(", "))
            }
        }
    }
}

impl std::error::Error for LoadError {}

/// A loaded FMI 2.0 library and its function table. The table's pointers are
/// valid while this value lives: the library is unloaded when it is dropped.
pub struct Library {
    /// Every fmi2 function of the library.
    pub f: Functions,
    path: PathBuf,
    lib: libloading::Library,
}

impl Library {
    /// Loads the shared library at `path` and resolves every FMI 2.0 function.
    ///
    /// # Safety
    /// Loading runs the library's initialisers, and each symbol it exports under
    /// an FMI 2.0 name must have the signature the standard gives it: the caller
    /// vouches for the library (an FMU it trusts to be FMI 2.0).
    pub unsafe fn load(path: &Path) -> Result<Library, LoadError> {
        // SAFETY: the caller vouches for the library's initialisers.
        let lib = unsafe { libloading::Library::new(path) }
            .map_err(|e| LoadError::Open { path: path.to_owned(), reason: e.to_string() })?;
        // SAFETY: the caller vouches for the signatures; `lib` is kept in the same
        // value as the table, so the pointers outlive neither.
        let f = unsafe { Functions::resolve(&lib) }
            .map_err(|names| LoadError::MissingFunctions { path: path.to_owned(), names })?;
        Ok(Library { f, path: path.to_owned(), lib })
    }

    /// The file loaded.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// An exported function outside the FMI table (a tool's own export), typed `F`.
    ///
    /// # Safety
    /// `F` must be the symbol's C signature, and the pointer must not be used after
    /// this `Library` is dropped.
    pub unsafe fn symbol<F: Copy>(&self, name: &str) -> Result<F, String> {
        let mut bytes = name.as_bytes().to_vec();
        bytes.push(0);
        // SAFETY: the caller states the signature and the lifetime.
        unsafe { self.lib.get::<F>(&bytes) }
            .map(|s| *s)
            .map_err(|e| format!("{}: no symbol {name}: {e}", self.path.display()))
    }

    /// `fmi2GetTypesPlatform()`, copied.
    pub fn types_platform(&self) -> String {
        // SAFETY: fmi2GetTypesPlatform takes nothing and returns a static string.
        unsafe { owned((self.f.get_types_platform)()) }
    }

    /// `fmi2GetVersion()`, copied.
    pub fn version(&self) -> String {
        // SAFETY: fmi2GetVersion takes nothing and returns a static string.
        unsafe { owned((self.f.get_version)()) }
    }
}

/// # Safety
/// `p` is null or a NUL-terminated string that lives during the call.
unsafe fn owned(p: *const c_char) -> String {
    if p.is_null() {
        return "<NULL>".into();
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}
