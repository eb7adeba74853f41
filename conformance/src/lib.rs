//! Test harness: the packaged FMUs (`target/fmu/<id>.fmu`), unzipped and loaded,
//! driven through their exported C functions exactly as an FMI 2.0 master would.
//!
//! Nothing here knows the shell or the models: the C types and the function
//! table are the standard's (crate `fmi-raw`, re-exported here), the variables
//! come from the `modelDescription.xml` inside the archive.
//!
//! Call chain of a test: [`Fmu::plant`] / [`Fmu::controller`] / [`Fmu::specimen`]
//! (unzip, load through the `fmi-raw` importer, parse the XML) → [`Instance::new`]
//! (fmi2Instantiate with a logger that records every message) → the methods of
//! [`Instance`], one per C function, each returning the raw [`Status`], an `int`
//! that may hold a value outside the enum.
//!
//! - [`fmu`]: the packaged FMU, unzipped and loaded;
//! - [`logger`]: the recording logger and the callbacks;
//! - [`instance`]: one instance, one method per C function;
//! - [`state`]: FMU states (get, set, free, serialize);
//! - [`raw`]: calls with raw pointers, for the NULL-argument cases;
//! - [`runs`]: the standard runs the tests share (inputs, quick parameters);
//! - [`support`]: timeouts, memory and the long-budget switch.

#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
compile_error!("the conformance harness reads the variadic fmi2 logger as a fixed-arity function, which is checked for x86-64 Linux (System V ABI) only");

pub mod closed_loop;
pub mod fmu;
pub mod instance;
pub mod logger;
pub mod raw;
pub mod runs;
pub mod state;
pub mod support;

pub use fmi_raw::fmi2::*;
pub use fmu::{is_real, packaged_fmu, target_dir, workspace_root, Fmu};
pub use instance::{Instance, InstantiateArgs};
pub use logger::{callbacks, orphan_messages, LogSink, Message};
pub use raw::instantiate_raw;
pub use runs::{fresh_run, input_signal, input_value, started, table_motion, H};
pub use state::FmuState;
pub use support::{long, vm_rss_kb, within};

/// `fmi2CallbackFunctions`, by its short name.
pub type CallbackFunctions = fmi2CallbackFunctions;

/// What every C function returns: `fmi2Status` as the `int` the FMU passed, so an
/// out-of-range value from a faulty FMU is observable instead of undefined behaviour.
pub type Status = fmi2Status;

pub const OK: Status = fmi2Status::fmi2OK;
pub const WARNING: Status = fmi2Status::fmi2Warning;
pub const DISCARD: Status = fmi2Status::fmi2Discard;
pub const ERROR: Status = fmi2Status::fmi2Error;
pub const FATAL: Status = fmi2Status::fmi2Fatal;
pub const PENDING: Status = fmi2Status::fmi2Pending;

/// Name of a status, for messages.
pub fn status_name(s: Status) -> &'static str {
    s.name()
}
