//! The `.fmu` archive: a zip with fixed timestamps and permissions, so the same
//! inputs always give the same bytes.

use std::io::{Cursor, Read, Write};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipArchive, ZipWriter};

/// One file of the archive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// Path inside the archive, with forward slashes.
    pub name: String,
    /// The file's bytes.
    pub data: Vec<u8>,
    /// Marked executable (mode 755 rather than 644), for shared libraries.
    pub executable: bool,
}

/// The entries of an FMI 2.0 FMU (FMI 2.0 §2.4): the XML at the root, each
/// library as `binaries/<platform>/<modelIdentifier>.<extension>` (in the
/// order given), and the documentation's `index.html`.
pub fn fmu_entries(model_identifier: &str, xml: &str, binaries: &[(&str, &str, Vec<u8>)], html: &str) -> Vec<Entry> {
    let mut entries =
        vec![Entry { name: "modelDescription.xml".into(), data: xml.as_bytes().to_vec(), executable: false }];
    entries.extend(binaries.iter().map(|(dir, ext, data)| Entry {
        name: format!("binaries/{dir}/{model_identifier}.{ext}"),
        data: data.clone(),
        executable: true,
    }));
    entries.push(Entry { name: "documentation/index.html".into(), data: html.as_bytes().to_vec(), executable: false });
    entries
}

/// The zip of `entries`, in the given order, deflated, each dated 1980-01-01 00:00
/// (the zip epoch) and without extra fields, so nothing depends on when or where
/// it was made.
pub fn zip_bytes(entries: &[Entry]) -> Result<Vec<u8>, String> {
    let mut w = ZipWriter::new(Cursor::new(Vec::new()));
    for e in entries {
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .compression_level(Some(9))
            .last_modified_time(DateTime::default())
            .unix_permissions(if e.executable { 0o755 } else { 0o644 });
        w.start_file(e.name.as_str(), options).map_err(|err| format!("zip: {}: {err}", e.name))?;
        w.write_all(&e.data).map_err(|err| format!("zip: {}: {err}", e.name))?;
    }
    Ok(w.finish().map_err(|e| format!("zip: {e}"))?.into_inner())
}

/// Name and uncompressed size of every file in a zip, in archive order.
pub fn list(zip: &[u8]) -> Result<Vec<(String, u64)>, String> {
    let mut a = ZipArchive::new(Cursor::new(zip)).map_err(|e| format!("not a zip: {e}"))?;
    (0..a.len())
        .map(|i| {
            let f = a.by_index(i).map_err(|e| format!("zip entry {i}: {e}"))?;
            let name = f.name().map_err(|e| format!("zip entry {i}: name: {e}"))?.into_owned();
            Ok((name, f.size()))
        })
        .collect()
}

/// The contents of file `name` in a zip.
pub fn read(zip: &[u8], name: &str) -> Result<Vec<u8>, String> {
    let mut a = ZipArchive::new(Cursor::new(zip)).map_err(|e| format!("not a zip: {e}"))?;
    let mut f = a.by_name(name).map_err(|e| format!("{name}: {e}"))?;
    let mut out = Vec::new();
    f.read_to_end(&mut out).map_err(|e| format!("{name}: {e}"))?;
    Ok(out)
}
