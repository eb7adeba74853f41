//! The importer's errors, and the table's names. Loading a real FMU through the
//! table is exercised by packaging's probe and by the conformance suite.

use fmi_raw::fmi2::{fmi2Status, Library, LoadError, FUNCTION_NAMES};
use std::path::Path;

#[test]
fn the_table_holds_every_function_of_the_standard_once() {
    // FMI 2.0 §2.1 and §4.2: 34 functions for a co-simulation FMU.
    assert_eq!(FUNCTION_NAMES.len(), 34);
    let mut sorted = FUNCTION_NAMES.to_vec();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), 34, "a name is listed twice");
    assert!(FUNCTION_NAMES.iter().all(|n| n.starts_with("fmi2")), "{FUNCTION_NAMES:?}");
}

#[test]
fn a_missing_file_is_an_open_error_naming_it() {
    let path = Path::new("/nonexistent/NoSuchFmu.so");
    // SAFETY: nothing is loaded: the file does not exist.
    let e = unsafe { Library::load(path) }.err().expect("loading a missing file fails");
    assert!(matches!(&e, LoadError::Open { path: p, .. } if p == path), "{e:?}");
    assert!(e.to_string().starts_with("cannot load /nonexistent/NoSuchFmu.so"), "{e}");
}

#[test]
fn a_library_without_the_functions_names_each_missing_one() {
    // The C library is loaded in every process already, and exports no fmi2 symbol.
    let path = Path::new("libc.so.6");
    // SAFETY: libc is already initialised in this process; no fmi2 symbol is typed.
    let e = unsafe { Library::load(path) }.err().expect("libc is not an FMU");
    match &e {
        LoadError::MissingFunctions { names, .. } => assert_eq!(names, FUNCTION_NAMES),
        other => panic!("expected MissingFunctions, got {other:?}"),
    }
    let text = e.to_string();
    assert!(text.starts_with("libc.so.6 does not export fmi2GetTypesPlatform, fmi2GetVersion,"), "{text}");
    assert!(text.ends_with("fmi2GetStringStatus"), "{text}");
}

#[test]
fn a_status_outside_the_enum_is_readable_and_named_as_such() {
    assert_eq!(format!("{:?}", fmi2Status::fmi2Error), "fmi2Error");
    assert_eq!(fmi2Status::fmi2Error.to_string(), "3");
    let odd = fmi2Status(7);
    assert_eq!(odd.name(), "<not an fmi2Status>");
    assert_eq!(format!("{odd:?}"), "fmi2Status(7)");
    // The order is the C values' order: worse statuses compare greater.
    assert!(fmi2Status::fmi2Warning < fmi2Status::fmi2Discard && fmi2Status::fmi2Error < fmi2Status::fmi2Fatal);
}
