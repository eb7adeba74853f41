#!/usr/bin/env python3
"""Our FMUs' share of the wall time of a Python Gauss-Seidel loop under fmpy.

The same loop runs twice: over ShakingTable.fmu + DobController.fmu, and over
no-op FMUs (bench/noop/noop_fmu.c, compiled here with gcc: every fmi2 function
returns fmi2OK and does nothing) carrying our own modelDescription.xml, so
fmpy loads them identically. The no-op run is the loop's overhead floor
(Python, ctypes, fmpy); the difference is what our FMUs cost:

    share = median over chunks of (wall_ours - wall_noop) / median of wall_ours

Two loops, both Gauss-Seidel as in runner/src/master.rs and
python/shaketable/cosim.py (plant outputs -> controller inputs -> controller
outputs -> plant input -> doStep both, t_n = n*h):

  fmpy    : fmpy's FMU2Slave.getReal/setReal/doStep methods, as a user writes it
            (3 plant outputs, 1 controller output);
  ctypes  : the project's fast path (shaketable.cosim): the C functions called
            through integer-address ctypes prototypes into preallocated numpy
            rows (6 plant outputs, 5 controller outputs recorded).

Both sets of FMUs are instantiated side by side and each loop runs over them
in alternating chunks of `--chunk` steps (so that the machine's changing speed
hits both alike); the FMUs' cost is the median over the chunks of the
difference ours - no-op, per step. Usage (from the workspace root, after
tests/setup-python.sh and `cargo run --release -p packaging`):

    .venv/bin/python bench/fmpy_overhead.py [--steps 200000] [--chunk 2000] [--fmu-dir DIR]

Writes target/bench/fmpy_overhead.json.
"""

import argparse
import ctypes
import json
import pathlib
import shutil
import statistics
import subprocess
import sys
import time
import zipfile
from ctypes import CFUNCTYPE, c_double, c_int, c_size_t, c_uint, c_void_p

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[1]
H = 2e-4
PLANT_TO_CTRL = ["piston_displacement", "table_acceleration_sensor", "cylinder_pressure"]
CTRL_IN = ["piston_displacement", "table_acceleration", "cylinder_pressure"]
PLANT_REC = PLANT_TO_CTRL + ["table_acceleration", "specimen_force", "table_displacement"]
CTRL_REC = ["valve_command", "disturbance_estimate", "acceleration_reference_used", "dob_command", "displacement_reference"]
# The 6.6 Hz specimen of Table 1 (docs/paper-reading.md reading), DOB on (default).
PLANT_START = {"specimen_model": 2, "M_b": 590.0, "K_b": 1.0e6, "C_b": 48.71}


def target_dir():
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--manifest-path", str(ROOT / "Cargo.toml")],
        check=True, capture_output=True, text=True,
    ).stdout
    return pathlib.Path(json.loads(out)["target_directory"])


def noop_fmus(target, ours):
    """Compiles the no-op binary and packages it with each of our XMLs."""
    out = target / "bench-noop"
    out.mkdir(parents=True, exist_ok=True)
    so = out / "noop_fmu.so"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(so), str(ROOT / "bench/noop/noop_fmu.c")], check=True)
    fmus = {}
    for key, path in ours.items():
        ident = read_model_description(str(path)).coSimulation.modelIdentifier
        with zipfile.ZipFile(path) as z:
            xml = z.read("modelDescription.xml")
        dst = out / f"{ident}.fmu"
        with zipfile.ZipFile(dst, "w") as z:
            z.writestr("modelDescription.xml", xml)
            z.write(so, f"binaries/linux64/{ident}.so")
        fmus[key] = dst
    return fmus


class Fmu:
    """One instantiated, initialized co-simulation FMU."""

    def __init__(self, path, name, start):
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.dir = extract(str(path))
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        for k, x in start.items():
            v = self.vars[k]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [x])
            else:
                self.slave.setInteger([v.valueReference], [x])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def vrs(self, names):
        return [self.vars[n].valueReference for n in names]

    def raw(self, fname, proto):
        return proto(ctypes.cast(getattr(self.slave.dll, fname), c_void_p).value)

    def component(self):
        c = self.slave.component
        return c.value if isinstance(c, c_void_p) else int(c)

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        self.slave.freeLibrary()
        shutil.rmtree(self.dir, ignore_errors=True)


class FmpyLoop:
    """Gauss-Seidel with fmpy's FMU2Slave methods (3 plant outputs, 1 controller output)."""

    def __init__(self, plant, ctrl, steps):
        self.p, self.c = plant.slave, ctrl.slave
        self.p_out, self.p_in = plant.vrs(PLANT_TO_CTRL), plant.vrs(["valve_command"])
        self.c_in, self.c_out = ctrl.vrs(CTRL_IN), ctrl.vrs(["valve_command"])

    def run(self, n0, n1):
        p, c = self.p, self.c
        p_out, p_in, c_in, c_out = self.p_out, self.p_in, self.c_in, self.c_out
        t0 = time.perf_counter()
        for n in range(n0, n1):
            t = n * H
            y = p.getReal(p_out)
            c.setReal(c_in, y)
            u = c.getReal(c_out)
            p.setReal(p_in, u)
            p.doStep(t, H)
            c.doStep(t, H)
        return time.perf_counter() - t0


GETSET = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)
DOSTEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)


class CtypesLoop:
    """Gauss-Seidel through integer-address ctypes prototypes into preallocated
    numpy rows, as python/shaketable/cosim.py (6 plant, 5 controller outputs)."""

    def __init__(self, plant, ctrl, steps):
        self.P = np.zeros((steps, len(PLANT_REC)))
        self.C = np.zeros((steps, len(CTRL_REC)))
        self.np, self.nc = len(PLANT_REC), len(CTRL_REC)
        self.arrays = (
            (c_uint * self.np)(*plant.vrs(PLANT_REC)),
            (c_uint * 1)(*plant.vrs(["valve_command"])),
            (c_uint * 3)(*ctrl.vrs(CTRL_IN)),
            (c_uint * self.nc)(*ctrl.vrs(CTRL_REC)),
        )
        self.addr = [ctypes.addressof(a) for a in self.arrays]
        self.pc, self.cc = plant.component(), ctrl.component()
        self.fns = [plant.raw("fmi2GetReal", GETSET), plant.raw("fmi2SetReal", GETSET), plant.raw("fmi2DoStep", DOSTEP),
                    ctrl.raw("fmi2GetReal", GETSET), ctrl.raw("fmi2SetReal", GETSET), ctrl.raw("fmi2DoStep", DOSTEP)]

    def run(self, n0, n1):
        p_get, p_set, p_step, c_get, c_set, c_step = self.fns
        pvr_a, pin_a, cin_a, cvr_a = self.addr
        pc, cc, np_, nc = self.pc, self.cc, self.np, self.nc
        pbase, cbase = self.P.ctypes.data, self.C.ctypes.data
        prow, crow = 8 * np_, 8 * nc
        t0 = time.perf_counter()
        for n in range(n0, n1):
            t = n * H
            pa = pbase + n * prow
            ca = cbase + n * crow
            s = p_get(pc, pvr_a, np_, pa)
            s |= c_set(cc, cin_a, 3, pa)
            s |= c_get(cc, cvr_a, nc, ca)
            s |= p_set(pc, pin_a, 1, ca)
            s |= p_step(pc, t, H, 1)
            s |= c_step(cc, t, H, 1)
            if s > 1:
                raise RuntimeError(f"an FMI call failed at step {n}")
        return time.perf_counter() - t0


def measure(loop_class, ours, noop, steps, chunk):
    """Runs the loop over our FMUs and over the no-op FMUs side by side, in
    alternating chunks of `chunk` steps (so that drifts of the machine's speed
    hit both alike); returns the per-chunk wall times of each."""
    fmus = {}
    loops = {}
    try:
        for which, paths in (("ours", ours), ("noop", noop)):
            fmus[which] = (Fmu(paths["plant"], f"plant-{which}", PLANT_START), Fmu(paths["controller"], f"controller-{which}", {}))
            loops[which] = loop_class(*fmus[which], steps + chunk)
        for which in loops:  # warm-up: first calls, page faults
            loops[which].run(0, chunk)
        walls = {"ours": [], "noop": []}
        for i, n0 in enumerate(range(chunk, steps + chunk, chunk)):
            order = ("noop", "ours") if i % 2 == 0 else ("ours", "noop")
            for which in order:
                walls[which].append(loops[which].run(n0, n0 + chunk))
        return walls
    finally:
        for pair in fmus.values():
            for f in pair:
                f.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200_000, help="closed-loop steps per run (default 40 s at 0.2 ms)")
    ap.add_argument("--chunk", type=int, default=2000, help="steps per timed chunk (default 2000 = 0.4 s)")
    ap.add_argument("--fmu-dir", type=pathlib.Path, help="where ShakingTable.fmu and DobController.fmu are (default target/fmu)")
    args = ap.parse_args()

    target = target_dir()
    fmu_dir = args.fmu_dir or target / "fmu"
    ours = {"plant": fmu_dir / "ShakingTable.fmu", "controller": fmu_dir / "DobController.fmu"}
    for p in ours.values():
        if not p.exists():
            sys.exit(f"{p} is missing: run `cargo run --release -p packaging` first")
    noop = noop_fmus(target, ours)

    results = {}
    for name, loop in (("fmpy", FmpyLoop), ("ctypes", CtypesLoop)):
        walls = measure(loop, ours, noop, args.steps, args.chunk)
        per_step = lambda xs: [x / args.chunk for x in xs]  # noqa: E731
        o, z = per_step(walls["ours"]), per_step(walls["noop"])
        diff = sorted(a - b for a, b in zip(o, z))
        q = lambda xs, f: xs[min(len(xs) - 1, int(f * len(xs)))]  # noqa: E731
        ours_s, noop_s, diff_s = statistics.median(o), statistics.median(z), statistics.median(diff)
        results[name] = {
            "steps": args.steps,
            "chunk": args.chunk,
            "ours_us_per_step": 1e6 * ours_s,
            "noop_us_per_step": 1e6 * noop_s,
            "fmu_ns_per_step": 1e9 * diff_s,
            "fmu_ns_per_step_quartiles": [1e9 * q(diff, 0.25), 1e9 * q(diff, 0.75)],
            "share": diff_s / ours_s,
        }
        r = results[name]
        print(f"{name:7s} loop: {r['ours_us_per_step']:.3f} us/step with our FMUs, {r['noop_us_per_step']:.3f} us/step "
              f"with no-op FMUs -> our FMUs {r['fmu_ns_per_step']:.0f} ns/step (quartiles "
              f"{r['fmu_ns_per_step_quartiles'][0]:.0f}..{r['fmu_ns_per_step_quartiles'][1]:.0f}) = {100 * r['share']:.1f} % of the loop")
    out = target / "bench"
    out.mkdir(parents=True, exist_ok=True)
    (out / "fmpy_overhead.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"written {out / 'fmpy_overhead.json'}")


if __name__ == "__main__":
    main()
