#!/usr/bin/env python3
"""Packs every SSP source folder in ssp/ into target/ssp/<Name>.ssp (SSP 1.0).

A source folder is ssp/<Name>/ with a SystemStructure.ssd. The archive holds:
- every file of the folder (SystemStructure.ssd, any .ssv/.ssm/.ssb it refers to),
  at the same relative path;
- `parameters.ssv`: every component's ParameterBindings as one parameter set with
  names "component.variable", the form fmpy's `read_ssv` reads and its
  `simulate_ssp(..., parameter_set=...)` applies (fmpy does not apply the
  bindings themselves);
- for each Component (in the system and in nested systems) whose `source` is not
  a file of the folder, the FMU of that name from the FMU directory (default
  target/fmu/, built by `cargo run --release -p packaging`), stored at `source`
  (e.g. resources/ShakingTable.fmu).

Every referenced file must exist: a missing FMU or parameter file is an error
that names it. The archive is rebuilt on every call and is byte-for-byte
reproducible (sorted entries, fixed timestamps); FMUs are stored uncompressed
(they are zip archives already). Only the standard library is used.

Usage: python3 ssp/build.py [--fmu-dir DIR] [--out-dir DIR] [NAME ...]
"""

import argparse
import pathlib
import sys
import xml.etree.ElementTree as ET
import zipfile

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
SSD = "SystemStructure.ssd"
NS_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
NS_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
PARAMETERS = "parameters.ssv"
# A fixed timestamp (the earliest a zip can hold) makes the archive reproducible.
EPOCH = (1980, 1, 1, 0, 0, 0)


class BuildError(Exception):
    pass


def sources(folder):
    """Folders under `folder` that hold a SystemStructure.ssd, by name."""
    return sorted(p for p in folder.iterdir() if p.is_dir() and (p / SSD).is_file())


def referenced_files(ssd_path):
    """(component sources, other sources) that the SSD refers to, as relative paths."""
    try:
        root = ET.parse(ssd_path).getroot()
    except ET.ParseError as e:
        raise BuildError(f"{ssd_path}: not well-formed XML: {e}") from None
    if root.tag != f"{{{NS_SSD}}}SystemStructureDescription":
        raise BuildError(f"{ssd_path}: the root element is {root.tag}, not ssd:SystemStructureDescription")
    components, others = [], []
    for c in root.iter(f"{{{NS_SSD}}}Component"):
        src = c.get("source")
        if not src:
            raise BuildError(f"{ssd_path}: Component {c.get('name')!r} has no source")
        components.append(src)
    for tag in ("ParameterBinding", "ParameterMapping", "SignalDictionary"):
        for e in root.iter(f"{{{NS_SSD}}}{tag}"):
            if e.get("source"):
                others.append(e.get("source"))
    for s in components + others:
        p = pathlib.PurePosixPath(s)
        if p.is_absolute() or ".." in p.parts or ":" in s:
            raise BuildError(f"{ssd_path}: source {s!r} must be a relative path inside the archive")
    return components, others


def qualified_parameter_set(ssd_path):
    """The bytes of PARAMETERS: each top-level component's inline bindings, named "component.variable"."""
    root = ET.parse(ssd_path).getroot()
    ET.register_namespace("ssv", NS_SSV)
    out = ET.Element(f"{{{NS_SSV}}}ParameterSet", {"version": "1.0", "name": "default"})
    params = ET.SubElement(out, f"{{{NS_SSV}}}Parameters")
    system = root.find(f"{{{NS_SSD}}}System")
    for c in system.iter(f"{{{NS_SSD}}}Component"):
        for p in c.iter(f"{{{NS_SSV}}}Parameter"):
            b = p.find(f"{{{NS_SSV}}}Boolean")
            if b is not None and b.get("value") != "true":
                # fmpy 0.3.32 sets a Boolean to `value != 0.0`: the text "false" would arrive as true.
                raise BuildError(f"{ssd_path}: {c.get('name')}.{p.get('name')} = {b.get('value')}: fmpy would "
                                 f"apply a false Boolean as true; bind only true Booleans")
            q = ET.SubElement(params, f"{{{NS_SSV}}}Parameter", {"name": f"{c.get('name')}.{p.get('name')}"})
            q.extend(list(p))
    ET.indent(out)
    return ET.tostring(out, encoding="UTF-8", xml_declaration=True) + b"\n"


def build_one(folder, fmu_dir, out_dir):
    """Writes out_dir/<folder name>.ssp; returns its path and the archive's entries."""
    ssd_path = folder / SSD
    components, others = referenced_files(ssd_path)
    entries = {}  # archive path -> file on disk
    for f in sorted(folder.rglob("*")):
        if f.is_file() and "__pycache__" not in f.parts:
            entries[f.relative_to(folder).as_posix()] = f
    for s in others:
        if s not in entries:
            raise BuildError(f"{ssd_path} refers to {s!r}, which is not a file of {folder}")
    for s in components:
        if s in entries:
            continue
        fmu = fmu_dir / pathlib.PurePosixPath(s).name
        if not fmu.is_file():
            raise BuildError(
                f"{ssd_path}: component source {s!r} needs {fmu}, which does not exist "
                f"(build the FMUs with `cargo run --release -p packaging`)"
            )
        entries[s] = fmu
    if PARAMETERS in entries:
        raise BuildError(f"{folder / PARAMETERS}: this name is written by build.py; rename the file")
    entries[PARAMETERS] = qualified_parameter_set(ssd_path)
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / f"{folder.name}.ssp"
    tmp = out.with_suffix(".ssp.tmp")
    with zipfile.ZipFile(tmp, "w") as z:
        # SystemStructure.ssd first, then the rest in name order.
        for name in sorted(entries, key=lambda n: (n != SSD, n)):
            info = zipfile.ZipInfo(name, date_time=EPOCH)
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_STORED if name.endswith(".fmu") else zipfile.ZIP_DEFLATED
            data = entries[name]
            z.writestr(info, data if isinstance(data, bytes) else data.read_bytes())
    tmp.replace(out)
    return out, sorted(entries)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="folders of ssp/ to pack [default: all]")
    ap.add_argument("--fmu-dir", type=pathlib.Path, default=ROOT / "target" / "fmu")
    ap.add_argument("--out-dir", type=pathlib.Path, default=ROOT / "target" / "ssp")
    ap.add_argument("--src-dir", type=pathlib.Path, default=HERE, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    available = {p.name: p for p in sources(a.src_dir)}
    names = a.names or sorted(available)
    if not names:
        print(f"build.py: no folder with a {SSD} in {a.src_dir}", file=sys.stderr)
        return 1
    try:
        for n in names:
            if n not in available:
                raise BuildError(f"no {SSD} in {a.src_dir / n} (available: {', '.join(sorted(available)) or 'none'})")
            out, entries = build_one(available[n], a.fmu_dir, a.out_dir)
            print(f"{out}: {', '.join(entries)}")
    except BuildError as e:
        print(f"build.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
