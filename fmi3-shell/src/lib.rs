//! The FMI 3.0 co-simulation shell.
//!
//! It exports the models of the FMI 2.0 shell (`fmi2_shell::Model`) through
//! FMI 3.0's C API: [`export_fmu3!`] emits every `fmi3*` function, [`api`]
//! runs FMI 3.0's state table ([`states`]) and turns FMI 3.0's signatures
//! into calls of the FMI 2.0 shell's instance, which keeps the value checks,
//! the model calls and the FMU states in one place. A message of that
//! instance reaches the master in FMI 3.0's names ([`states::rename`]).
//!
//! One shared library exports one standard: an FMU crate builds its FMI 3.0
//! variant with its cargo feature `fmi3`, which invokes [`export_fmu3!`]
//! instead of `fmi2_shell::export_fmu!` (a library exporting both `fmi2DoStep`
//! and `fmi3DoStep` is legal but confuses importers that probe for symbols).

pub mod api;
mod export;
pub mod states;

pub use fmi2_shell;
pub use fmi_raw;
