//! The FMI 3.0 variants: each FMU crate built with its feature `fmi3` (which
//! makes the library export `fmi3*` instead of `fmi2*`), in a target directory
//! of its own so that the FMI 2.0 libraries are never overwritten, then
//! checked and zipped into `<out_dir>/fmi3/<modelIdentifier>.fmu`.
//!
//! What differs from the FMI 2.0 archive: the XML is the FMI 3.0 one the
//! library exports; the binary goes under FMI 3.0's platform tuple
//! `binaries/x86_64-linux/`; the documentation page's fmpy example uses
//! fmpy's FMI 3.0 classes. Libraries of other platforms go in by FMI 3.0's
//! platform tuples (`--add-binary x86_64-windows=DIR`), FMI 2.0's names
//! (`win64`) into the FMI 2.0 archives.

use crate::cargo::{self, Build, Workspace};
use crate::fmus::FmuCrate;
use crate::{archive, html, icon, platforms, symbols, Options, Packaged};
use model_description::xml::ParsedDescription;
use std::ffi::{c_char, CStr};
use std::path::{Path, PathBuf};

/// The project's own export: `const char *fmi3shell_model_description_xml(void)`.
pub const XML_SYMBOL: &str = "fmi3shell_model_description_xml";

/// FMI 3.0's platform tuple for the Linux library built here.
pub const PLATFORM: &str = "x86_64-linux";

/// Where cargo builds the FMI 3.0 libraries: a target directory inside the
/// usual one, as the same crates with another feature would otherwise
/// replace the FMI 2.0 libraries in `target/release`.
pub fn target_dir(ws: &Workspace) -> PathBuf {
    ws.target_dir.join("fmi3-build")
}

/// The FMI 3.0 archives' directory, `<out_dir>/fmi3`.
pub fn out_dir(options: &Options) -> PathBuf {
    options.out_dir.join("fmi3")
}

/// `cargo build --release --features <fmu>/fmi3 ... --target-dir target/fmi3-build`.
pub fn build_release(ws: &Workspace, fmus: &[FmuCrate], build: &Build) -> Result<(), String> {
    let features: Vec<String> = fmus.iter().map(|f| format!("{}/fmi3", f.package)).collect();
    let extra = vec![
        "--features".to_string(),
        features.join(","),
        "--target-dir".to_string(),
        target_dir(ws).display().to_string(),
    ];
    cargo::build_release_with(ws, fmus, build, &extra)
}

/// The FMI 3.0 XML a library exports through [`XML_SYMBOL`].
pub fn model_description_xml(path: &Path) -> Result<String, String> {
    // SAFETY: loading runs the library's initialisers; it was built from this
    // workspace moments ago through the FMI 3.0 shell's export macro.
    let lib = unsafe { libloading::Library::new(path) }.map_err(|e| format!("{}: {e}", path.display()))?;
    // SAFETY: the shell exports this symbol with this signature.
    let f = unsafe { lib.get::<unsafe extern "C" fn() -> *const c_char>(XML_SYMBOL.as_bytes()) }
        .map_err(|e| format!("{}: no {XML_SYMBOL}: {e}", path.display()))?;
    // SAFETY: takes nothing; returns a static NUL-terminated string or null.
    let p = unsafe { f() };
    if p.is_null() {
        return Err(format!("{}: {XML_SYMBOL}() returned NULL", path.display()));
    }
    // SAFETY: non-null, NUL-terminated, and static while `lib` is loaded (it is copied here).
    let s = unsafe { CStr::from_ptr(p) };
    s.to_str().map(str::to_owned).map_err(|e| format!("{}: the XML is not UTF-8: {e}", path.display()))
}

/// The XML passes fmi-rs's port of the FMI project's FMI 3.0 validation and
/// names the expected modelIdentifier; returns its instantiationToken.
pub fn check_xml(xml: &str, model_identifier: &str) -> Result<String, Vec<String>> {
    let md = fmi_rs::model_description::fmi3::ModelDescription::from_string(xml)
        .map_err(|e| vec![format!("fmi-rs cannot read the FMI 3.0 XML: {e:?}")])?;
    let mut problems: Vec<String> =
        md.validate().into_iter().map(|p| format!("FMI 3.0 validation: {}", p.message)).collect();
    let id = md.coSimulation.as_ref().map(|c| c.modelIdentifier.as_str());
    if id != Some(model_identifier) {
        problems
            .push(format!("the FMI 3.0 XML declares modelIdentifier {id:?}, packaging expects {model_identifier:?}"));
    }
    if problems.is_empty() {
        Ok(md.instantiationToken)
    } else {
        Err(problems)
    }
}

/// Every function of the FMI 3.0 API is exported (whatever the FMU supports).
pub fn check_exports(path: &Path, so: &[u8]) -> Result<(), String> {
    platforms::check_exports(path, so, fmi_raw::fmi3::FUNCTION_NAMES)
}

/// The FMI 2.0 page's fmpy example, rewritten for fmpy's FMI 3.0 classes
/// (the page is otherwise the same: one variable table, one documentation).
fn fmi3_page(page: &str) -> String {
    [
        ("from fmpy.fmi2 import FMU2Slave", "from fmpy.fmi3 import FMU3Slave"),
        ("FMU2Slave(", "FMU3Slave("),
        (
            "fmu.setupExperiment(startTime=0.0)\nfmu.enterInitializationMode()",
            "fmu.enterInitializationMode(startTime=0.0)",
        ),
        ("fmu.setReal(", "fmu.setFloat64("),
        ("fmu.getReal(", "fmu.getFloat64("),
    ]
    .iter()
    .fold(page.to_string(), |p, (from, to)| p.replace(from, to))
}

/// Checks and packages one FMI 3.0 library into `<out_dir>/fmi3/<modelIdentifier>.fmu`.
/// `md2` is the FMI 2.0 description of the same table, for the documentation page.
pub fn package(
    ws: &Workspace,
    fmu: &FmuCrate,
    options: &Options,
    md2: &ParsedDescription,
) -> Result<Packaged, Vec<String>> {
    let one = |e: String| vec![e];
    let lib_path = cargo::library_path_in(&target_dir(ws), fmu, &options.build);
    let so = std::fs::read(&lib_path).map_err(|e| one(format!("{}: {e}", lib_path.display())))?;
    check_exports(&lib_path, &so).map_err(one)?;
    let xml = model_description_xml(&lib_path).map_err(one)?;
    let token = check_xml(&xml, fmu.model_identifier)?;
    if token != md2.guid {
        return Err(one(format!(
            "{}: the FMI 3.0 instantiationToken {token} is not the FMI 2.0 GUID {} of the same table",
            fmu.model_identifier, md2.guid
        )));
    }
    let glibc = if let Build::Portable { .. } = options.build {
        symbols::check_glibc_floor(&so, symbols::GLIBC_FLOOR)
            .map_err(|e| one(format!("{}: {e}", lib_path.display())))?
    } else {
        symbols::glibc_needed(&so).map_err(|e| one(format!("{}: {e}", lib_path.display())))?
    };
    let linux = match glibc {
        Some(v) => format!("{PLATFORM} (x86-64 Linux with glibc {v} or newer)"),
        None => format!("{PLATFORM} (x86-64 Linux)"),
    };
    let added = platforms::added_binaries(fmu, &options.added, 3).map_err(one)?;
    let platforms: Vec<String> = std::iter::once(linux).chain(added.iter().map(|b| b.description.clone())).collect();
    let fragment = std::fs::read_to_string(ws.root.join(fmu.doc_fragment())).ok();
    let page = fmi3_page(&html::index_html(md2, fragment.as_deref(), &platforms));
    let files: Vec<(&str, &str, Vec<u8>)> =
        std::iter::once((PLATFORM, "so", so)).chain(added.into_iter().map(|b| (b.dir, b.extension, b.bytes))).collect();
    let mut entries = archive::fmu_entries(fmu.model_identifier, &xml, &files, &page);
    if let Some(part) = icon::Part::of(fmu.model_identifier) {
        let data = icon::model_png(part).map_err(one)?;
        entries.insert(1, archive::Entry { name: "model.png".into(), data, executable: false });
    }
    let zip = archive::zip_bytes(&entries).map_err(one)?;
    let dir = out_dir(options);
    std::fs::create_dir_all(&dir).map_err(|e| one(format!("{}: {e}", dir.display())))?;
    let path = dir.join(format!("{}.fmu", fmu.model_identifier));
    std::fs::write(&path, &zip).map_err(|e| one(format!("{}: {e}", path.display())))?;
    Ok(Packaged {
        path,
        size: zip.len(),
        guid: token,
        variables: md2.model_variables.variables.len() + 1,
        values_read: 0,
        platforms,
    })
}

/// The FMI 2.0 description inside a packaged FMI 2.0 archive.
pub fn fmi2_description(fmu2: &Path) -> Result<ParsedDescription, String> {
    let zip = std::fs::read(fmu2).map_err(|e| format!("{}: {e}", fmu2.display()))?;
    let xml = archive::read(&zip, "modelDescription.xml").map_err(|e| format!("{}: {e}", fmu2.display()))?;
    model_description::xml::parse(&String::from_utf8_lossy(&xml))
}
