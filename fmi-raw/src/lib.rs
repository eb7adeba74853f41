//! The raw C layer of FMI, shared by the exporting shell and every importer of
//! this workspace, so that the standard's types are declared once.
//!
//! - [`fmi2`]: FMI 2.0 — the C types of `fmi2TypesPlatform.h` and
//!   `fmi2FunctionTypes.h`, the table of every `fmi2*` function pointer
//!   ([`fmi2::Functions`]), and [`fmi2::Library`], which loads a shared library
//!   and resolves every function into that table.
//!
//! - [`fmi3`]: FMI 3.0 — the C types of `fmi3PlatformTypes.h` and the function
//!   types of the co-simulation calls the FMI 3.0 shell exports.

pub mod fmi2;
pub mod fmi3;
