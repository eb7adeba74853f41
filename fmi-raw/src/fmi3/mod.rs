//! FMI 3.0: the C types of `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h`
//! that the co-simulation shell exports.

mod names;
mod types;

pub use names::FUNCTION_NAMES;
pub use types::*;
