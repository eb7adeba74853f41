//! FMI 2.0: the C types, the function table and the importer.

mod functions;
mod import;
mod types;

pub use functions::*;
pub use import::{Library, LoadError};
pub use types::*;
