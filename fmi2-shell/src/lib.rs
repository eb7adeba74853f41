//! A generic FMI 2.0 co-simulation shell.
//!
//! Call chain, from the master down:
//! 1. [`export_fmu!`] emits the `#[no_mangle] extern "C"` functions of one FMU
//!    and holds its GUID and XML;
//! 2. [`api`] checks pointers, runs the state table ([`states`]), catches panics,
//!    and turns errors into fmi2Error/fmi2Fatal with a logged message;
//! 3. [`instance`] applies the standard's rules to the variable table in safe Rust
//!    (types, causality, variability, finite values, ranges);
//! 4. the model, through the [`Model`] trait, which knows nothing of FMI.
//!
//! `unsafe` code sits in three places, each block with its reason: [`api`]
//! (the master's pointers turned into references and slices), [`logging`] (the
//! call into the master's printf-like logger, and `Send` for the callbacks it
//! holds), and the macro's one-line forwards into [`api`]; apart from these, the
//! test-only `testing` module (feature `testing`: an in-process driver and a
//! counting allocator, never in a shipped FMU). The C types come from the
//! `fmi-raw` crate, re-exported as [`fmi_raw`].

pub mod api;
mod export;
pub mod fmustate;
pub mod instance;
pub mod logging;
pub mod model;
pub mod states;
#[cfg(feature = "testing")]
pub mod testing;

pub use fmi_raw;
pub use model::{cold, Log, Model, StepTime, Values};
pub use model_description;
