//! The FMI 3.0 archives `target/fmu/fmi3/*.fmu`, as `cargo run --release -p
//! packaging` left them: layout, exports, the fmi-rs FMI 3.0 validation of
//! their XML, the same table as the FMI 2.0 archive, and (under
//! SHAKETABLE_PORTABLE=1, as in `tests/run.sh`) the glibc 2.17 floor.

use packaging::archive::{list, read};
use packaging::fmi3::{check_xml, fmi2_description, PLATFORM};
use packaging::fmus::FMUS;
use packaging::symbols::{check_glibc_floor, exported_functions, glibc_needed, GLIBC_FLOOR};

#[test]
fn each_fmi3_archive_is_valid_and_built_from_the_fmi2_table() {
    let portable = std::env::var("SHAKETABLE_PORTABLE").is_ok_and(|v| v == "1");
    for fmu in FMUS {
        let id = fmu.model_identifier;
        let path = packaging::fmu_dir().join("fmi3").join(format!("{id}.fmu"));
        let zip = std::fs::read(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (run `cargo run --release -p packaging` first)", path.display()));
        let names: Vec<String> = list(&zip).unwrap().into_iter().map(|(n, _)| n).collect();
        let so_name = format!("binaries/{PLATFORM}/{id}.so");
        assert!(names.contains(&so_name), "{id}: {names:?}");
        assert!(names.iter().all(|n| !n.starts_with("binaries/linux64/")), "{id}: {names:?}");

        let xml = String::from_utf8(read(&zip, "modelDescription.xml").unwrap()).unwrap();
        let token = check_xml(&xml, id).unwrap_or_else(|p| panic!("{id}: {}", p.join("\n")));
        let md2 = fmi2_description(&packaging::fmu_dir().join(format!("{id}.fmu"))).unwrap();
        assert_eq!(token, md2.guid, "{id}");

        let so = read(&zip, &so_name).unwrap();
        let exported = exported_functions(&so).unwrap();
        for f in fmi_raw::fmi3::FUNCTION_NAMES {
            assert!(exported.iter().any(|e| e == f), "{id} does not export {f}");
        }
        assert!(!exported.iter().any(|e| e.starts_with("fmi2")), "{id} exports FMI 2.0 functions");

        let newest = glibc_needed(&so).unwrap().expect("the FMU links glibc dynamically");
        println!("{id} (FMI 3.0): needs glibc {newest}");
        let html = String::from_utf8(read(&zip, "documentation/index.html").unwrap()).unwrap();
        let line = format!("{PLATFORM} (x86-64 Linux with glibc {newest} or newer)");
        assert!(html.contains(&line), "{id}: the page does not say {line:?}");
        assert!(html.contains("FMU3Slave") && !html.contains("FMU2Slave"), "{id}: the page's example is not FMI 3.0");
        if portable {
            check_glibc_floor(&so, GLIBC_FLOOR).unwrap_or_else(|e| panic!("{id}: {e}"));
        }
    }
}
