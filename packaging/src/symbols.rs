//! What a binary exports and which glibc it needs, read from the file itself
//! (ELF, PE or Mach-O, through the `object` crate) rather than by loading it:
//! a Windows or macOS library cannot be loaded here, and a Linux one that
//! needs a newer glibc would not load on the machines it is meant for.

use object::read::elf::ElfFile64;
use object::{Endianness, Object, ObjectSymbol};
use std::collections::BTreeMap;

/// The glibc floor of the portable build (manylinux2014): binaries that need
/// a later symbol version are refused.
pub const GLIBC_FLOOR: GlibcVersion = GlibcVersion(2, 17, 0);

/// A `GLIBC_x.y[.z]` symbol version.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct GlibcVersion(pub u32, pub u32, pub u32);

impl GlibcVersion {
    /// `GLIBC_2.17` → 2.17, `GLIBC_2.2.5` → 2.2.5; `GLIBC_PRIVATE` and
    /// other names → `None`.
    pub fn parse(name: &str) -> Option<GlibcVersion> {
        let mut parts = name.strip_prefix("GLIBC_")?.split('.').map(|p| p.parse::<u32>().ok());
        let (major, minor) = (parts.next()??, parts.next()??);
        let patch = parts.next().unwrap_or(Some(0))?;
        parts.next().is_none().then_some(GlibcVersion(major, minor, patch))
    }
}

impl std::fmt::Display for GlibcVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.2 {
            0 => write!(f, "{}.{}", self.0, self.1),
            z => write!(f, "{}.{}.{z}", self.0, self.1),
        }
    }
}

/// The undefined dynamic symbols of a 64-bit ELF library, by the glibc
/// version each one requires (symbols without a GLIBC_x.y version left out).
pub fn glibc_requirements(elf: &[u8]) -> Result<BTreeMap<GlibcVersion, Vec<String>>, String> {
    let file = ElfFile64::<Endianness>::parse(elf).map_err(|e| format!("not a 64-bit ELF library: {e}"))?;
    let endian = file.endian();
    let sections = file.elf_section_table();
    let versions = sections.versions(endian, elf).map_err(|e| format!("unreadable symbol versions: {e}"))?;
    let mut by_version: BTreeMap<GlibcVersion, Vec<String>> = BTreeMap::new();
    let Some(versions) = versions else { return Ok(by_version) };
    for symbol in file.dynamic_symbols().filter(|s| s.is_undefined()) {
        let index = versions.version_index(endian, symbol.index());
        let Some(version) = versions.version(index.index()).map_err(|e| format!("symbol version: {e}"))? else {
            continue;
        };
        let Some(glibc) = std::str::from_utf8(version.name()).ok().and_then(GlibcVersion::parse) else { continue };
        let name = symbol.name().map_err(|e| format!("symbol name: {e}"))?;
        by_version.entry(glibc).or_default().push(name.to_string());
    }
    for names in by_version.values_mut() {
        names.sort();
    }
    Ok(by_version)
}

/// The newest glibc version `elf` needs (`None`: no versioned glibc symbol).
pub fn glibc_needed(elf: &[u8]) -> Result<Option<GlibcVersion>, String> {
    Ok(glibc_requirements(elf)?.keys().next_back().copied())
}

/// Refuses a library that needs a glibc newer than `floor`, naming each
/// symbol that does and the version it needs.
pub fn check_glibc_floor(elf: &[u8], floor: GlibcVersion) -> Result<Option<GlibcVersion>, String> {
    let needs = glibc_requirements(elf)?;
    let newer: Vec<String> = needs
        .iter()
        .filter(|(v, _)| **v > floor)
        .map(|(v, names)| format!("GLIBC_{v} ({})", names.join(", ")))
        .collect();
    if newer.is_empty() {
        Ok(needs.keys().next_back().copied())
    } else {
        Err(format!("needs a glibc newer than {floor}: {}", newer.join("; ")))
    }
}

/// Names of the functions a library exports, whatever its format (ELF, PE,
/// Mach-O; Mach-O's leading underscore removed).
pub fn exported_functions(library: &[u8]) -> Result<Vec<String>, String> {
    let file = object::File::parse(library).map_err(|e| format!("not a shared library object can read: {e}"))?;
    let strip = matches!(file.format(), object::BinaryFormat::MachO);
    let exports = file.exports().map_err(|e| format!("unreadable export table: {e}"))?;
    let mut names: Vec<String> = exports
        .filter_map(|e| e.ok())
        .filter_map(|e| e.name().name().and_then(|n| std::str::from_utf8(n).ok()).map(str::to_owned))
        .map(|n| if strip { n.strip_prefix('_').unwrap_or(&n).to_string() } else { n })
        .collect();
    names.sort();
    names.dedup();
    Ok(names)
}

/// The binary format's name, for messages ("ELF", "PE", "Mach-O").
pub fn format_name(library: &[u8]) -> String {
    match object::FileKind::parse(library) {
        Ok(object::FileKind::Elf32 | object::FileKind::Elf64) => "ELF".into(),
        Ok(object::FileKind::Pe32 | object::FileKind::Pe64) => "PE".into(),
        Ok(object::FileKind::MachO32 | object::FileKind::MachO64 | object::FileKind::MachOFat32) => "Mach-O".into(),
        Ok(k) => format!("{k:?}"),
        Err(_) => "unknown".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_parse_and_order() {
        assert_eq!(GlibcVersion::parse("GLIBC_2.17"), Some(GlibcVersion(2, 17, 0)));
        assert_eq!(GlibcVersion::parse("GLIBC_2.2.5"), Some(GlibcVersion(2, 2, 5)));
        assert_eq!(GlibcVersion::parse("GLIBC_2.2.5").unwrap().to_string(), "2.2.5");
        assert_eq!(GlibcVersion::parse("GLIBC_PRIVATE"), None);
        assert_eq!(GlibcVersion::parse("GCC_3.0"), None);
        assert!(GlibcVersion(2, 34, 0) > GLIBC_FLOOR && GlibcVersion(2, 3, 4) < GLIBC_FLOOR);
    }

    /// This very test binary links glibc dynamically: its requirements are
    /// read, and a floor below its newest version is refused by name.
    #[test]
    fn the_test_binary_itself_is_read() {
        let me = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        let newest = glibc_needed(&me).unwrap().expect("a dynamically linked test binary");
        assert!(newest >= GlibcVersion(2, 2, 5), "{newest}");
        let err = check_glibc_floor(&me, GlibcVersion(2, 0, 0)).unwrap_err();
        assert!(err.contains(&format!("GLIBC_{newest}")), "{err}");
        assert!(exported_functions(b"not a library").is_err());
    }
}
