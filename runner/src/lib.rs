//! The runner library (its binary is `shaketable`): runs the shaking-table FMUs (`target/fmu/ShakingTable.fmu`
//! and `DobController.fmu`) through an FMI co-simulation master (FMI 2.0, or the FMI 3.0 archives
//! in `target/fmu/fmi3/`) and
//! reproduces the experiments of Iwasaki et al. (IFAC 2005).
//!
//! The FMUs are loaded as any master loads them (unzip, modelDescription.xml,
//! shared library, variables by name); the model crates are not linked.
//!
//! Call chain: main (CLI) → batch (threads, one scenario each) → master (the
//! step loop) → fmu (fmi-rs) → the FMUs; then metrics/spectra → csv, report,
//! plots.
//!
//! The binary (`src/main.rs`) is the command line on top; the benchmarks and
//! the conformance closed loops use [`master`] and [`coupling`] from here.

pub mod batch;
pub mod calibrate;
pub mod coupling;
pub mod csv;
pub mod description;
pub mod fmu;
pub mod identify;
pub mod instance;
pub mod label;
pub mod master;
pub mod metrics;
pub mod narrative;
pub mod packaging;
pub mod pilot;
pub mod plots;
pub mod reference;
pub mod report;
pub mod scenario;
pub mod spectra;
pub mod summary;
