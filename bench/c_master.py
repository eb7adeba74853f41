#!/usr/bin/env python3
"""Our FMU pair against a pair of trivial FMUs, stepped by a C master (bench/c-master/).

Builds bench/c-master/master.c and trivial_fmu.c with the system's C compiler (-O3), extracts
ShakingTable.fmu and DobController.fmu (target/fmu/), reads the value references from their
modelDescription.xml, and runs the master twice: on a quiet machine, and with two busy processes
beside it (`yes` writing to /dev/null, one per core of this 2-core machine). Each run steps four pairings in
alternating chunks: our pair, the trivial pair, our plant beside a trivial controller, and a trivial
plant beside our controller. Targets (issue "Speed"): our pair at most 1.1x the trivial pair, each
seat at most 1.0x. Usage (from the workspace root, after `cargo run --release -p packaging`):

    .venv/bin/python bench/c_master.py [--steps 20000] [--chunks 21]

Writes target/bench/c_master.json.
"""

import argparse
import json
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
    """(library path, GUID, resources URI, {name: (vr, variable element)}) of an extracted FMU."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(into)
    root = ET.parse(into / "modelDescription.xml").getroot()
    ident = root.find("CoSimulation").get("modelIdentifier")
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


def build(work):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        sys.exit("bench/c_master.py: no C compiler (cc) on PATH")
    src = ROOT / "bench" / "c-master"
    flags = ["-O3", "-Wall", "-Wno-unused-parameter"]
    subprocess.run([cc, *flags, "-o", str(work / "c-master"), str(src / "master.c"), "-ldl", "-lm"], check=True)
    subprocess.run([cc, *flags, "-shared", "-fPIC", "-o", str(work / "trivial.so"), str(src / "trivial_fmu.c")],
                   check=True)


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
        argv = [str(work / "c-master"), str(a.steps), str(a.chunks), str(work / "trivial.so"),
                str(plant_so), plant_guid, plant_uri, str(ctrl_so), ctrl_guid, ctrl_uri, *map(str, vrs)]
        results = {"quiet": run(argv, 0), "loaded": run(argv, 2)}
    for k, r in results.items():
        print(f"{k:6} ({r['busy_processes']} busy): our pair {r['pair_ours']:.1f} ns/step, trivial pair "
              f"{r['pair_trivial']:.1f} ns -> {r['pair_ratio']:.2f}x (target 1.1); seats: plant "
              f"{r['seat_plant_ratio']:.2f}x, controller {r['seat_controller_ratio']:.2f}x (target 1.0)")
    out = a.out or target / "bench" / "c_master.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    print(f"written {out}")


if __name__ == "__main__":
    main()
