//! The packaged archives' binaries: the glibc they need (and that their
//! documentation says so), and libraries added for other platforms.
//!
//! Reads `target/fmu/*.fmu` as `cargo run --release -p packaging` left them.
//! `tests/run.sh` packages with `--portable` and sets SHAKETABLE_PORTABLE=1,
//! under which every binary must need at most glibc 2.17.

use packaging::archive::{list, read};
use packaging::cargo::{library_path, library_path_in, workspace, Build};
use packaging::fmus::FMUS;
use packaging::platforms::{AddedBinaries, Platform};
use packaging::symbols::{check_glibc_floor, glibc_needed, glibc_requirements, GLIBC_FLOOR};
use packaging::{fmi3, package, Options};

/// The build `tests/run.sh` packaged with: portable under SHAKETABLE_PORTABLE=1.
fn build() -> Build {
    if std::env::var("SHAKETABLE_PORTABLE").is_ok_and(|v| v == "1") {
        Build::Portable { zigbuild: "cargo-zigbuild".into() }
    } else {
        Build::Host
    }
}

fn archive(id: &str) -> Vec<u8> {
    let path = packaging::fmu_dir().join(format!("{id}.fmu"));
    std::fs::read(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run `cargo run --release -p packaging` first)", path.display()))
}

#[test]
fn each_binary_needs_the_glibc_its_page_names() {
    let portable = std::env::var("SHAKETABLE_PORTABLE").is_ok_and(|v| v == "1");
    for fmu in FMUS {
        let zip = archive(fmu.model_identifier);
        let so = read(&zip, &format!("binaries/linux64/{}.so", fmu.model_identifier)).unwrap();
        let needs = glibc_requirements(&so).unwrap();
        let newest = glibc_needed(&so).unwrap().expect("the FMU links glibc dynamically");
        // The output the release note quotes: each version and what needs it.
        println!("{}: needs glibc {newest}", fmu.model_identifier);
        for (v, names) in &needs {
            println!("  GLIBC_{v}: {}", names.join(", "));
        }
        let html = String::from_utf8(read(&zip, "documentation/index.html").unwrap()).unwrap();
        let line = format!("x86-64 Linux with glibc {newest} or newer");
        assert!(html.contains(&line), "{}: the page does not say {line:?}", fmu.model_identifier);
        if portable {
            check_glibc_floor(&so, GLIBC_FLOOR).unwrap_or_else(|e| panic!("{}: {e}", fmu.model_identifier));
        }
    }
}

/// `--add-binary win64=DIR` with renamed copies of the Linux libraries: the
/// export check passes, the archive holds both platforms in FMI's layout, the
/// page names both; a library without the FMI functions is refused by name.
#[test]
fn added_binaries_go_into_the_archive() {
    let ws = workspace().unwrap();
    let build = build();
    let tmp = tempfile::tempdir().unwrap();
    let (win, out) = (tmp.path().join("win64"), tmp.path().join("fmu"));
    std::fs::create_dir_all(&win).unwrap();
    for fmu in FMUS {
        let so = library_path(&ws, fmu, &build);
        std::fs::copy(&so, win.join(Platform::Win64.cargo_file(fmu.lib_name)))
            .unwrap_or_else(|e| panic!("{}: {e} (run `cargo run --release -p packaging` first)", so.display()));
    }
    let added = vec![AddedBinaries::parse(&format!("win64={}", win.display())).unwrap()];
    let options = Options { build: build.clone(), added, out_dir: out.clone() };
    let fmu = &FMUS[0];
    let p = package(&ws, fmu, &options).unwrap_or_else(|e| panic!("{e:?}"));
    let zip = std::fs::read(&p.path).unwrap();
    let names: Vec<String> = list(&zip).unwrap().into_iter().map(|(n, _)| n).collect();
    let id = fmu.model_identifier;
    assert_eq!(
        names,
        [
            "modelDescription.xml".to_string(),
            "model.png".into(),
            format!("binaries/linux64/{id}.so"),
            format!("binaries/win64/{id}.dll"),
            "documentation/index.html".into()
        ]
    );
    assert_eq!(
        read(&zip, &format!("binaries/win64/{id}.dll")).unwrap(),
        std::fs::read(library_path(&ws, fmu, &build)).unwrap()
    );
    let html = String::from_utf8(read(&zip, "documentation/index.html").unwrap()).unwrap();
    assert!(html.contains("win64 (added, built elsewhere)"), "{html}");
    let part = packaging::icon::Part::of(id).unwrap();
    assert_eq!(read(&zip, "model.png").unwrap(), packaging::icon::model_png(part).unwrap());

    // This test binary exports no fmi2 function.
    std::fs::copy(std::env::current_exe().unwrap(), win.join(Platform::Win64.cargo_file(fmu.lib_name))).unwrap();
    let err = package(&ws, fmu, &options).unwrap_err().join("\n");
    assert!(err.contains("does not export fmi2GetTypesPlatform"), "{err}");
}

/// `--add-binary x86_64-windows=DIR` with renamed copies of the FMI 3.0
/// Linux libraries: they go into the FMI 3.0 archive under FMI 3.0's platform
/// tuple, the FMI 2.0 archive stays Linux-only, and each version refuses a
/// library that exports the other version's functions.
#[test]
fn added_fmi3_binaries_go_into_the_fmi3_archive_only() {
    let ws = workspace().unwrap();
    let build = build();
    let tmp = tempfile::tempdir().unwrap();
    let (win, out) = (tmp.path().join("x86_64-windows"), tmp.path().join("fmu"));
    std::fs::create_dir_all(&win).unwrap();
    let fmu = &FMUS[0];
    let (id, dll) = (fmu.model_identifier, Platform::X86_64Windows.cargo_file(fmu.lib_name));
    let so3 = library_path_in(&fmi3::target_dir(&ws), fmu, &build);
    std::fs::copy(&so3, win.join(&dll))
        .unwrap_or_else(|e| panic!("{}: {e} (run `cargo run --release -p packaging` first)", so3.display()));
    let added = vec![AddedBinaries::parse(&format!("x86_64-windows={}", win.display())).unwrap()];
    let options = Options { build: build.clone(), added, out_dir: out.clone() };
    let md2 = fmi3::fmi2_description(&packaging::fmu_dir().join(format!("{id}.fmu"))).unwrap();
    let p = fmi3::package(&ws, fmu, &options, &md2).unwrap_or_else(|e| panic!("{e:?}"));
    assert_eq!(p.path, out.join("fmi3").join(format!("{id}.fmu")));
    let zip = std::fs::read(&p.path).unwrap();
    let names: Vec<String> = list(&zip).unwrap().into_iter().map(|(n, _)| n).collect();
    assert_eq!(
        names,
        [
            "modelDescription.xml".to_string(),
            "model.png".into(),
            format!("binaries/x86_64-linux/{id}.so"),
            format!("binaries/x86_64-windows/{id}.dll"),
            "documentation/index.html".into()
        ]
    );
    assert_eq!(read(&zip, &format!("binaries/x86_64-windows/{id}.dll")).unwrap(), std::fs::read(&so3).unwrap());
    let html = String::from_utf8(read(&zip, "documentation/index.html").unwrap()).unwrap();
    assert!(html.contains("x86_64-windows (added, built elsewhere)"), "{html}");

    // The FMI 2.0 archive of the same options holds the Linux binary only.
    let p2 = package(&ws, fmu, &options).unwrap_or_else(|e| panic!("{e:?}"));
    let names2: Vec<String> = list(&std::fs::read(&p2.path).unwrap()).unwrap().into_iter().map(|(n, _)| n).collect();
    assert!(names2.iter().all(|n| !n.contains("windows") && !n.ends_with(".dll")), "{names2:?}");

    // An FMI 2.0 library under an FMI 3.0 name, and the reverse, are refused by the missing function.
    std::fs::copy(library_path(&ws, fmu, &build), win.join(&dll)).unwrap();
    let err = fmi3::package(&ws, fmu, &options, &md2).unwrap_err().join("\n");
    assert!(err.contains("does not export fmi3GetVersion"), "{err}");
    let win64 = tmp.path().join("win64");
    std::fs::create_dir_all(&win64).unwrap();
    std::fs::copy(&so3, win64.join(Platform::Win64.cargo_file(fmu.lib_name))).unwrap();
    let added = vec![AddedBinaries::parse(&format!("win64={}", win64.display())).unwrap()];
    let options = Options { build, added, out_dir: out };
    let err = package(&ws, fmu, &options).unwrap_err().join("\n");
    assert!(err.contains("does not export fmi2GetTypesPlatform"), "{err}");
}

#[test]
fn bad_add_binary_specs_are_refused_by_name() {
    for (spec, says) in [
        ("win64", "expected PLATFORM=DIR"),
        ("mac=dir", "unknown platform \"mac\""),
        ("x86_64-linux=dir", "x86_64-linux are built here"),
        ("win64=", "no directory"),
    ] {
        let err = AddedBinaries::parse(spec).unwrap_err();
        assert!(err.contains(says) && err.contains("--add-binary"), "{spec}: {err}");
    }
}
