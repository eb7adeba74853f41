//! Packaging of the workspace's FMUs into `target/fmu/<modelIdentifier>.fmu`.
//!
//! The call chain, as run by `cargo run --release -p packaging`:
//! [`cargo::build_release`] builds the libraries listed in [`fmus::FMUS`];
//! [`library::FmuLibrary`] loads each through the `fmi-raw` importer and checks it (symbols, the XML it exports,
//! a probe of every value reference); [`html::index_html`] writes its
//! documentation page; [`archive::zip_bytes`] zips it all, reproducibly.
//! [`package`] does this for one FMU. With `--portable` the libraries come
//! from cargo-zigbuild for glibc 2.17 and [`symbols`] refuses any that needs
//! more; `--add-binary` adds libraries built on other platforms
//! ([`platforms`]), FMI 2.0 or 3.0 by the platform's name. [`fmi3`] builds and packages the FMI 3.0 variants into
//! `target/fmu/fmi3/`.

pub mod archive;
pub mod cargo;
pub mod fmi3;
pub mod fmus;
pub mod html;
pub mod icon;
pub mod import;
pub mod library;
pub mod platforms;
pub mod symbols;

use fmus::FmuCrate;
use platforms::AddedBinaries;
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

/// How to package: the build the Linux libraries come from, and the
/// libraries of other platforms to add.
#[derive(Debug, Clone)]
pub struct Options {
    pub build: cargo::Build,
    pub added: Vec<AddedBinaries>,
    /// Where the archives go (`target/fmu` by default).
    pub out_dir: PathBuf,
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
    /// The platforms of its binaries, as its documentation names them.
    pub platforms: Vec<String>,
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

/// Checks and packages one built FMU into `<out_dir>/<modelIdentifier>.fmu`.
pub fn package(ws: &cargo::Workspace, fmu: &FmuCrate, options: &Options) -> Result<Packaged, Vec<String>> {
    let one = |e: String| vec![e];
    let lib_path = cargo::library_path(ws, fmu, &options.build);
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
    let so = std::fs::read(&lib_path).map_err(|e| one(format!("{}: {e}", lib_path.display())))?;
    if let cargo::Build::Portable { .. } = options.build {
        symbols::check_glibc_floor(&so, symbols::GLIBC_FLOOR)
            .map_err(|e| one(format!("{}: {e}", lib_path.display())))?;
    }
    let mut binaries = vec![platforms::linux_binary(so).map_err(|e| one(format!("{}: {e}", lib_path.display())))?];
    binaries.extend(platforms::added_binaries(fmu, &options.added, 2).map_err(one)?);
    let lines: Vec<String> = binaries.iter().map(|b| b.description.clone()).collect();
    let html = html::index_html(&md, fragment.as_deref(), &lines);
    let platforms = lines;
    let files: Vec<(&str, &str, Vec<u8>)> = binaries.into_iter().map(|b| (b.dir, b.extension, b.bytes)).collect();
    let mut entries = archive::fmu_entries(fmu.model_identifier, &xml, &files, &html);
    if let Some(part) = icon::Part::of(fmu.model_identifier) {
        let data = icon::model_png(part).map_err(one)?;
        entries.insert(1, archive::Entry { name: "model.png".into(), data, executable: false });
    }
    let zip = archive::zip_bytes(&entries).map_err(one)?;

    let dir = &options.out_dir;
    std::fs::create_dir_all(dir).map_err(|e| one(format!("{}: {e}", dir.display())))?;
    let path = dir.join(format!("{}.fmu", fmu.model_identifier));
    std::fs::write(&path, &zip).map_err(|e| one(format!("{}: {e}", path.display())))?;
    Ok(Packaged {
        path,
        size: zip.len(),
        guid: md.guid.clone(),
        variables: md.model_variables.variables.len(),
        values_read,
        platforms,
    })
}
