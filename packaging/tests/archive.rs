//! The .fmu zip: reproducible bytes and the FMI layout.

use packaging::archive::*;
use std::io::Cursor;
use zip::{CompressionMethod, DateTime, ZipArchive};

fn sample() -> Vec<Entry> {
    let lib: Vec<u8> = (0..50_000u32).map(|i| (i * 7 % 251) as u8).collect();
    fmu_entries("Sample", "<fmiModelDescription/>", &[("linux64", "so", lib)], "<html></html>")
}

#[test]
fn same_inputs_same_bytes() {
    let a = zip_bytes(&sample()).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1100)); // a clock-dated zip would now differ
    assert_eq!(a, zip_bytes(&sample()).unwrap());
}

#[test]
fn holds_the_fmu_layout() {
    let z = zip_bytes(&sample()).unwrap();
    let names: Vec<String> = list(&z).unwrap().into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["modelDescription.xml", "binaries/linux64/Sample.so", "documentation/index.html"]);
    assert_eq!(list(&z).unwrap()[1].1, 50_000);
    assert_eq!(read(&z, "modelDescription.xml").unwrap(), b"<fmiModelDescription/>");
    assert_eq!(read(&z, "binaries/linux64/Sample.so").unwrap(), sample()[1].data);
}

#[test]
fn entries_are_deflated_dated_and_permissioned() {
    let z = zip_bytes(&sample()).unwrap();
    let mut a = ZipArchive::new(Cursor::new(&z[..])).unwrap();
    for i in 0..a.len() {
        let f = a.by_index(i).unwrap();
        assert_eq!(f.compression(), CompressionMethod::Deflated);
        assert_eq!(f.last_modified(), Some(DateTime::default()));
        let want = if f.name().unwrap().ends_with(".so") { 0o755 } else { 0o644 };
        assert_eq!(f.unix_mode().map(|m| m & 0o777), Some(want), "{:?}", f.name());
    }
    assert!(z.len() < 50_000, "the library was compressed");
}

#[test]
fn changed_input_changes_bytes() {
    let mut s = sample();
    s[2].data = b"<html>x</html>".to_vec();
    assert_ne!(zip_bytes(&sample()).unwrap(), zip_bytes(&s).unwrap());
}
