//! Packaging of the workspace's FMUs into `target/fmu/<modelIdentifier>.fmu`.
//!
//! The call chain, as run by `cargo run --release -p packaging`:
//! [`cargo::build_release`] builds the libraries listed in [`fmus::FMUS`];
//! [`library::FmuLibrary`] loads each through the `fmi-raw` importer and checks it (symbols, the XML it exports,
//! a probe of every value reference); [`html::index_html`] writes its
//! documentation page; [`archive::zip_bytes`] zips it all, reproducibly.
//! [`package`] does this for one FMU.

pub mod archive;
pub mod cargo;
pub mod fmus;
pub mod html;
pub mod import;
pub mod library;

use fmus::FmuCrate;
use std::path::{Path, PathBuf};

/// The workspace root (packaging/ sits directly in it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// Cargo's target directory: `$CARGO_TARGET_DIR` when set and not empty, else
/// `<workspace>/target`.
pub fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) if !t.is_empty() => PathBuf::from(t),
        _ => workspace_root().join("target"),
    }
}

/// Where the packaged FMUs are, `<target>/fmu`: [`package`] writes them there,
/// and the runner, the benchmarks and the conformance suite load them from there.
pub fn fmu_dir() -> PathBuf {
    target_dir().join("fmu")
}

/// What [`package`] produced, for the summary.
#[derive(Debug, Clone)]
pub struct Packaged {
    /// The `.fmu` written.
    pub path: PathBuf,
    /// Its size in bytes.
    pub size: usize,
    /// The GUID in its XML.
    pub guid: String,
    /// Number of ScalarVariables.
    pub variables: usize,
    /// Values read back through fmi2Get* by the probe.
    pub values_read: usize,
}

/// Checks an XML that came out of a library: it parses, it passes the FMI
/// project's validation (as ported by fmi-rs), and it names the expected
/// modelIdentifier. Returns the parsed description.
pub fn check_xml(xml: &str, model_identifier: &str) -> Result<model_description::xml::ParsedDescription, Vec<String>> {
    let md = model_description::xml::parse(xml).map_err(|e| vec![e])?;
    let mut problems = Vec::new();
    match fmi_rs::model_description::fmi2::ModelDescription::from_string(xml) {
        Err(e) => problems.push(format!("fmi-rs cannot read the XML: {e:?}")),
        Ok(m) => problems.extend(m.validate().into_iter().map(|p| format!("FMI 2.0 validation: {}", p.message))),
    }
    if md.model_identifier() != Some(model_identifier) {
        problems.push(format!(
            "the XML declares modelIdentifier {:?}, packaging expects {model_identifier:?}",
            md.model_identifier()
        ));
    }
    if problems.is_empty() {
        Ok(md)
    } else {
        Err(problems)
    }
}

/// Checks and packages one built FMU into `<target>/fmu/<modelIdentifier>.fmu`.
pub fn package(ws: &cargo::Workspace, fmu: &FmuCrate) -> Result<Packaged, Vec<String>> {
    let one = |e: String| vec![e];
    let lib_path = cargo::library_path(ws, fmu);
    let lib = library::FmuLibrary::load(&lib_path).map_err(one)?;
    let xml = lib.model_description_xml().map_err(one)?;
    let md = check_xml(&xml, fmu.model_identifier)?;
    eprintln!("packaging: {}: probing every value reference", fmu.model_identifier);
    let values_read = lib.probe(&md)?;
    drop(lib);

    let fragment_path = ws.root.join(fmu.doc_fragment());
    let fragment = std::fs::read_to_string(&fragment_path).ok();
    if fragment.is_none() {
        eprintln!("packaging: {}: no {}, the page has no model section", fmu.model_identifier, fragment_path.display());
    }
    let html = html::index_html(&md, fragment.as_deref());
    let so = std::fs::read(&lib_path).map_err(|e| one(format!("{}: {e}", lib_path.display())))?;
    let zip = archive::zip_bytes(&archive::fmu_entries(fmu.model_identifier, &xml, so, &html)).map_err(one)?;

    let dir = fmu_dir();
    std::fs::create_dir_all(&dir).map_err(|e| one(format!("{}: {e}", dir.display())))?;
    let path = dir.join(format!("{}.fmu", fmu.model_identifier));
    std::fs::write(&path, &zip).map_err(|e| one(format!("{}: {e}", path.display())))?;
    Ok(Packaged {
        path,
        size: zip.len(),
        guid: md.guid.clone(),
        variables: md.model_variables.variables.len(),
        values_read,
    })
}
