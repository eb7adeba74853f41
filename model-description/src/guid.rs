//! The GUID: a hash of everything in the table that shapes the FMU's interface.
//!
//! The binary checks it at fmi2Instantiate against the one in the XML it was
//! shipped with. Hashing the table (rather than drawing a random GUID per build)
//! makes the GUID change exactly when the interface does, and stay put across
//! rebuilds and machines.

use crate::table::{Kind, ModelInfo, LOG_CATEGORIES};
use crate::units;
use sha2::{Digest, Sha256};
use std::fmt::Write;

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from the first 16 bytes of the SHA-256
/// of [`canonical_text`].
pub fn guid(info: &ModelInfo) -> String {
    let h = Sha256::digest(canonical_text(info).as_bytes());
    let hex: String = h[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The text the GUID hashes: one line per item, strings `Debug`-quoted (so no
/// string can fake a separator) and reals as their bit patterns (so `0.1` and
/// `0.1000000000000001` differ).
pub fn canonical_text(info: &ModelInfo) -> String {
    let mut t = String::new();
    // `write!` to a String cannot fail.
    let mut line = |args: std::fmt::Arguments| {
        let _ = t.write_fmt(args);
        t.push('\n');
    };
    let r = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{:016x}", x.to_bits()));
    line(format_args!("fmi 2.0 model {:?} id {:?}", info.model_name, info.model_identifier));
    line(format_args!("description {:?} author {:?} version {:?}", info.description, info.author, info.version));
    let e = info.default_experiment;
    line(format_args!("experiment {} {} {}", r(Some(e.start_time)), r(Some(e.stop_time)), r(Some(e.step_size))));
    for (n, d) in LOG_CATEGORIES {
        line(format_args!("log {n:?} {d:?}"));
    }
    for ty in info.enumerations {
        line(format_args!("enum {:?} {:?}", ty.name, ty.description));
        for i in ty.items {
            line(format_args!("  item {:?} {} {:?}", i.name, i.value, i.description));
        }
    }
    for v in info.variables {
        line(format_args!(
            "var {} {:?} {:?} {:?} {:?} {:?} {:?}",
            v.vr, v.name, v.causality, v.variability, v.initial, v.description, v.depends_on
        ));
        let kind = match v.kind {
            Kind::Real { unit, start, min, max } => {
                // The unit's definition is part of the XML, so part of the interface.
                let def = unit
                    .and_then(units::unit)
                    .map(|u| (u.kg, u.m, u.s, u.a, u.k, u.mol, u.cd, u.rad, r(Some(u.factor))));
                format!("Real {unit:?} {def:?} {} {} {}", r(start), r(min), r(max))
            }
            Kind::Integer { start, min, max } => format!("Integer {start:?} {min:?} {max:?}"),
            Kind::Boolean { start } => format!("Boolean {start:?}"),
            Kind::String { start } => format!("String {start:?}"),
            Kind::Enumeration { type_name, start } => format!("Enumeration {type_name:?} {start:?}"),
        };
        line(format_args!("  {kind}"));
    }
    t
}
