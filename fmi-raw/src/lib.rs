//! The raw C layer of FMI, shared by the exporting shell and every importer of
//! this workspace, so that the standard's types are declared once.
//!
//! - [`fmi2`]: FMI 2.0 — the C types of `fmi2TypesPlatform.h` and
//!   `fmi2FunctionTypes.h`, the table of every `fmi2*` function pointer
//!   ([`fmi2::Functions`]), and [`fmi2::Library`], which loads a shared library
//!   and resolves every function into that table.
//!
//! An FMI 3.0 module would sit beside `fmi2` with its own types and table.

pub mod fmi2;
