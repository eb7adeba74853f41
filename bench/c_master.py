#!/usr/bin/env python3
"""Our FMU pair against a pair of trivial FMUs, stepped by a C master (bench/c-master/).

Builds bench/c-master/master.c and trivial_fmu.c with the system's C compiler (-O3), extracts
ShakingTable.fmu and DobController.fmu (target/fmu/), reads the value references from their
modelDescription.xml, and runs the master twice: on a quiet machine, and with two busy processes
beside it (`yes` writing to /dev/null, one per core of this 2-core machine). Each run steps four pairings in
alternating chunks: our pair, the trivial pair, our plant beside a trivial controller, and a trivial
plant beside our controller. Targets (issue "Speed"): our pair at most 1.1x the trivial pair, each
seat at most 1.0x. Usage (from the workspace root, after `cargo run --release -p packaging`):

    .venv/bin/python bench/c_master.py [--steps 20000] [--chunks 21] [--instructions]

Writes target/bench/c_master.json. With --instructions, callgrind also counts each pairing's
instructions per step, stepped alone (the master's C_MASTER_ONLY), a figure the load does not move.

With --trivial-fmu, the trivial seats hold another FMI 2.0 co-simulation FMU instead of
trivial_fmu.c, for instance the Modelica Association's Reference FMUs' Feedthrough.fmu (from the
releases of github.com/modelica/Reference-FMUs; its FMI 2.0 build). Every get of such a seat reads
the Real variable --trivial-output, every set writes the Real --trivial-input, and the Integer
--trivial-integer is set where our controller's reference_source is; the defaults name Feedthrough's
variables. The output must not follow the input inside the FMU: our controller would then see its own
valve command as a sensor and diverge. The figures go to target/bench/c_master_<modelIdentifier>.json."""

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import zipfile
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parents[1]
SENSORS = ["piston_displacement", "table_acceleration_sensor", "cylinder_pressure"]
INPUTS = ["piston_displacement", "table_acceleration", "cylinder_pressure", "acceleration_reference"]


def target_dir():
    out = subprocess.run(["cargo", "metadata", "--format-version", "1", "--no-deps"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    return pathlib.Path(json.loads(out)["target_directory"])


def model(fmu, into):
    """(library path, GUID, resources URI, {name: (vr, variable element)}, root) of an extracted FMU."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(into)
    root = ET.parse(into / "modelDescription.xml").getroot()
    cs = root.find("CoSimulation")
    if root.get("fmiVersion") != "2.0" or cs is None:
        sys.exit(f"bench/c_master.py: {fmu} is not an FMI 2.0 co-simulation FMU")
    ident = cs.get("modelIdentifier")
    names = {v.get("name"): (int(v.get("valueReference")), v) for v in root.iter("ScalarVariable")}
    return into / "binaries" / "linux64" / f"{ident}.so", root.get("guid"), (into / "resources").as_uri(), names, root


def external_value(root, names):
    """The value of reference_source's `external` item."""
    _, var = names["reference_source"]
    type_name = var.find("Enumeration").get("declaredType")
    for t in root.iter("SimpleType"):
        if t.get("name") == type_name:
            for item in t.iter("Item"):
                if item.get("name") == "external":
                    return int(item.get("value"))
    sys.exit("bench/c_master.py: DobController has no reference_source item `external`")


def trivial_refs(names, fmu, output, input_, integer):
    """The value references of the trivial seat's output, input and integer, checked by type."""
    refs = []
    for name, kind in ((output, "Real"), (input_, "Real"), (integer, "Integer")):
        if name not in names or names[name][1].find(kind) is None:
            sys.exit(f"bench/c_master.py: {fmu} has no {kind} variable {name!r} "
                     f"(--trivial-output, --trivial-input, --trivial-integer name them)")
        refs.append(names[name][0])
    return refs


def build(work):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        sys.exit("bench/c_master.py: no C compiler (cc) on PATH")
    src = ROOT / "bench" / "c-master"
    flags = ["-O3", "-Wall", "-Wno-unused-parameter"]
    subprocess.run([cc, *flags, "-o", str(work / "c-master"), str(src / "master.c"), "-ldl", "-lm"], check=True)
    subprocess.run([cc, *flags, "-shared", "-fPIC", "-o", str(work / "trivial.so"), str(src / "trivial_fmu.c")],
                   check=True)


PAIRINGS = ["pair_ours", "pair_trivial", "seat_plant", "seat_controller"]


def instructions(argv, work):
    """Instructions per step of each pairing stepped alone (C_MASTER_ONLY), counted by callgrind inside
    the master's run(): the same calls as the timed chunks, a figure that does not move with the load."""
    if shutil.which("valgrind") is None:
        sys.exit("bench/c_master.py: --instructions needs valgrind (Debian package valgrind)")
    steps, chunks = int(argv[1]), int(argv[2])
    counted = steps // 10 + 1 + steps * chunks  # the warm-up run, then the chunks
    r = {}
    for j, name in enumerate(PAIRINGS):
        out = work / f"callgrind.{j}"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--collect-atstart=no",
                        "--toggle-collect=run", *argv], env={**os.environ, "C_MASTER_ONLY": str(j)}, check=True,
                       capture_output=True)
        total = next(int(line.split()[1]) for line in out.read_text().splitlines() if line.startswith("summary:"))
        r[name] = total / counted
    r["pair_ratio"] = r["pair_ours"] / r["pair_trivial"]
    r["seat_plant_ratio"] = r["seat_plant"] / r["pair_trivial"]
    r["seat_controller_ratio"] = r["seat_controller"] / r["pair_trivial"]
    return r


def run(argv, busy):
    hogs = [subprocess.Popen(["yes"], stdout=subprocess.DEVNULL) for _ in range(busy)]
    try:
        out = subprocess.run(argv, check=True, capture_output=True, text=True)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    r = json.loads(out.stdout)
    r["busy_processes"] = busy
    r["pair_ratio"] = r["pair_ours"] / r["pair_trivial"]
    r["seat_plant_ratio"] = r["seat_plant"] / r["pair_trivial"]
    r["seat_controller_ratio"] = r["seat_controller"] / r["pair_trivial"]
    return r


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=20000, help="steps per chunk")
    p.add_argument("--chunks", type=int, default=21, help="chunks per pairing (the median is reported)")
    p.add_argument("--fmu-dir", type=pathlib.Path, default=None)
    p.add_argument("--out", type=pathlib.Path, default=None, help="the JSON (default target/bench/c_master.json)")
    p.add_argument("--instructions", action="store_true",
                   help="also count each pairing's instructions per step with callgrind (needs valgrind)")
    p.add_argument("--trivial-fmu", type=pathlib.Path, default=None,
                   help="an FMI 2.0 FMU for the trivial seats instead of trivial_fmu.c (e.g. Reference FMUs' Feedthrough.fmu)")
    p.add_argument("--trivial-output", default="Float64_discrete_output", help="Real read from a --trivial-fmu seat")
    p.add_argument("--trivial-input", default="Float64_continuous_input", help="Real written to a --trivial-fmu seat")
    p.add_argument("--trivial-integer", default="Int32_input", help="Integer set on a --trivial-fmu controller seat")
    a = p.parse_args()
    target = target_dir()
    fmu_dir = a.fmu_dir or target / "fmu"
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        build(work)
        plant_so, plant_guid, plant_uri, plant, _ = model(fmu_dir / "ShakingTable.fmu", work / "plant")
        ctrl_so, ctrl_guid, ctrl_uri, ctrl, ctrl_root = model(fmu_dir / "DobController.fmu", work / "controller")
        vrs = [plant[n][0] for n in SENSORS] + [ctrl[n][0] for n in INPUTS]
        vrs += [ctrl["valve_command"][0], plant["valve_command"][0], ctrl["reference_source"][0],
                external_value(ctrl_root, ctrl)]
        trivial, extra, baseline = str(work / "trivial.so"), [], "bench/c-master/trivial_fmu.c"
        if a.trivial_fmu is not None:
            so, guid, uri, names, root = model(a.trivial_fmu, work / "trivial")
            trivial, baseline = str(so), f"{a.trivial_fmu.name} ({root.get('generationTool', 'unknown tool')})"
            extra = [guid, uri, *map(str, trivial_refs(names, a.trivial_fmu, a.trivial_output, a.trivial_input,
                                                      a.trivial_integer))]
        argv = [str(work / "c-master"), str(a.steps), str(a.chunks), trivial,
                str(plant_so), plant_guid, plant_uri, str(ctrl_so), ctrl_guid, ctrl_uri, *map(str, vrs), *extra]
        results = {"trivial": baseline, "quiet": run(argv, 0), "loaded": run(argv, 2)}
        if a.instructions:
            results["instructions"] = instructions([argv[0], argv[1], "1", *argv[3:]], work)
    print(f"trivial seats: {results['trivial']}")
    for k in ("quiet", "loaded"):
        r = results[k]
        print(f"{k:6} ({r['busy_processes']} busy): our pair {r['pair_ours']:.1f} ns/step, trivial pair "
              f"{r['pair_trivial']:.1f} ns -> {r['pair_ratio']:.2f}x (target 1.1); seats: plant "
              f"{r['seat_plant_ratio']:.2f}x, controller {r['seat_controller_ratio']:.2f}x (target 1.0)")
    if "instructions" in results:
        r = results["instructions"]
        print(f"instructions per step: our pair {r['pair_ours']:.0f}, trivial pair {r['pair_trivial']:.0f} -> "
              f"{r['pair_ratio']:.2f}x; seats: plant {r['seat_plant_ratio']:.2f}x, controller "
              f"{r['seat_controller_ratio']:.2f}x")
    default = "c_master.json" if a.trivial_fmu is None else f"c_master_{a.trivial_fmu.stem}.json"
    out = a.out or target / "bench" / default
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    print(f"written {out}")


if __name__ == "__main__":
    main()
