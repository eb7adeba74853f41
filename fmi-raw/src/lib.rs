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

/// A status type of the standard, as the `int` C passes rather than a Rust
/// enum, so an importer can read any value a faulty FMU returns (a Rust enum
/// holding an undeclared value would be undefined behaviour). The declared
/// values are associated constants, which also serve as match patterns;
/// `name()` gives the C name and `Display` the C value, as C would print it.
macro_rules! c_status {
    ($(#[$m:meta])* $t:ident { $($name:ident = $v:literal),+ $(,)? }) => {
        $(#[$m])*
        #[repr(transparent)]
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $t(pub std::ffi::c_int);

        impl $t {
            $(pub const $name: $t = $t($v);)+

            #[doc = concat!("The C name of the status, or `\"<not an ", stringify!($t), ">\"`.")]
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$name => stringify!($name),)+
                    _ => concat!("<not an ", stringify!($t), ">"),
                }
            }
        }

        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

pub mod fmi2;
pub mod fmi3;
