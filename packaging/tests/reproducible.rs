//! Archives depend on the commit, not on when they were made: the XML's
//! generationDateAndTime is the commit's date, and packaging the same build
//! twice gives the same bytes.

use packaging::archive::read;
use packaging::cargo::{workspace, Build};
use packaging::fmus::FMUS;
use packaging::{package, Options};
use std::process::Command;

/// The commit's date as `YYYY-MM-DDThh:mm:ssZ`, from git itself.
fn commit_date() -> Option<String> {
    let out = Command::new("git")
        .args(["log", "-1", "--date=format-local:%Y-%m-%dT%H:%M:%SZ", "--format=%cd"])
        .env("TZ", "UTC")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

#[test]
fn generation_date_is_the_commits() {
    let Some(date) = commit_date() else {
        // A source tarball: build.rs leaves the attribute out (unless SOURCE_DATE_EPOCH is set).
        assert!(
            std::env::var_os("SOURCE_DATE_EPOCH").is_some()
                || model_description::xml::generation_date_and_time().is_none()
        );
        return;
    };
    if std::env::var_os("SOURCE_DATE_EPOCH").is_none() {
        assert_eq!(model_description::xml::generation_date_and_time(), Some(date.as_str()));
    }
    // The FMI 2.0 archives and their FMI 3.0 variants.
    let dirs = [packaging::fmu_dir(), packaging::fmu_dir().join("fmi3")];
    for (fmu, dir) in FMUS.iter().flat_map(|f| dirs.iter().map(move |d| (f, d))) {
        let path = dir.join(format!("{}.fmu", fmu.model_identifier));
        let zip = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e} (package first)", path.display()));
        let xml = String::from_utf8(read(&zip, "modelDescription.xml").unwrap()).unwrap();
        let want = format!("generationDateAndTime=\"{}\"", model_description::xml::generation_date_and_time().unwrap());
        assert!(xml.contains(&want), "{}: no {want} in its XML (a build older than the commit?)", fmu.model_identifier);
    }
}

#[test]
fn packaging_one_build_twice_gives_the_same_bytes() {
    let ws = workspace().unwrap();
    let build = if std::env::var("SHAKETABLE_PORTABLE").is_ok_and(|v| v == "1") {
        Build::Portable { zigbuild: "cargo-zigbuild".into() }
    } else {
        Build::Host
    };
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for fmu in FMUS {
        let once = |dir: &std::path::Path| {
            let options = Options { build: build.clone(), added: vec![], out_dir: dir.to_path_buf() };
            std::fs::read(package(&ws, fmu, &options).unwrap_or_else(|e| panic!("{e:?}")).path).unwrap()
        };
        let first = once(a.path());
        std::thread::sleep(std::time::Duration::from_millis(1100)); // a clock-dated archive would now differ
        assert_eq!(first, once(b.path()), "{}: two packagings differ", fmu.model_identifier);
    }
}
