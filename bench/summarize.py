#!/usr/bin/env python3
"""Collects the benchmark results into one Markdown table.

Reads criterion's estimates (target/criterion/**/new/estimates.json: the median
of the per-sample means, in ns per call or per step), the fmpy overhead
(target/bench/fmpy_overhead.json), the C master's ratios (target/bench/c_master.json), the native
master's sweep figures (target/bench/native_sweep.json), the OpenSees specimens' cost
(target/bench/opensees_cost.json), the runner's `paper` timing
(target/bench/paper_seconds.txt) and the callgrind instruction counts
(target/bench/instructions.json, from bench/instructions.sh; with
target/bench/instructions-before.json for a "before" column), and writes
target/bench/summary.md.
A criterion baseline saved as `before` (cargo bench -- --save-baseline before)
adds a "before" column. Standard library only.

    python3 bench/summarize.py [TARGET_DIR]
"""

import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]

# (criterion id, what it is, target): a target is ns, "<k>x:<id>" (at most k times that
# benchmark's median), a tuple of both, or None.
ROWS = [
    ("Closed loop through the C ABI (per 0.2 ms step)", None, None),
    ("closed_loop/gauss_seidel/none+dob", "Gauss–Seidel step, bare table, DOB on", 200),
    ("closed_loop/gauss_seidel/none", "Gauss–Seidel step, bare table, DOB off", 200),
    ("closed_loop/gauss_seidel/linear-3.9Hz+dob", "Gauss–Seidel step, 3.9 Hz specimen, DOB on", 200),
    ("closed_loop/gauss_seidel/linear-6.6Hz+dob", "Gauss–Seidel step, 6.6 Hz specimen, DOB on", 200),
    ("closed_loop/gauss_seidel/linear-13.2Hz+dob", "Gauss–Seidel step, 13.2 Hz specimen, DOB on", 200),
    ("closed_loop/gauss_seidel/degrading+dob", "Gauss–Seidel step, degrading specimen (drifting), DOB on", 200),
    ("closed_loop/gauss_seidel/bouc-wen+dob", "Gauss–Seidel step, Bouc–Wen specimen, DOB on",
     (200, "1.5x:closed_loop/gauss_seidel/linear-6.6Hz+dob")),
    ("closed_loop/gauss_seidel/energy-degrading+dob", "Gauss–Seidel step, energy-degrading specimen, DOB on",
     (200, "1.5x:closed_loop/gauss_seidel/linear-6.6Hz+dob")),
    ("closed_loop/gauss_seidel/external+dob", "Gauss–Seidel step, external specimen force, DOB on", 200),
    ("closed_loop/gauss_seidel_scalar/linear-6.6Hz+dob", "same, one value reference per call (10 get/set calls)", None),
    ("closed_loop/gauss_seidel_recording/linear-6.6Hz+dob", "same, reading 7 plant + 5 controller outputs (as the runner)", None),
    ("ShakingTable.fmu through the C ABI (per call)", None, None),
    ("plant/doStep/none", "fmi2DoStep, bare table", 100),
    ("plant/doStep/linear-3.9Hz", "fmi2DoStep, 3.9 Hz specimen", 100),
    ("plant/doStep/linear-6.6Hz", "fmi2DoStep, 6.6 Hz specimen", 100),
    ("plant/doStep/linear-13.2Hz", "fmi2DoStep, 13.2 Hz specimen", 100),
    ("plant/doStep/degrading", "fmi2DoStep, degrading specimen (drifting)", 100),
    ("plant/doStep/bouc-wen", "fmi2DoStep, Bouc–Wen specimen", 100),
    ("plant/doStep/energy-degrading", "fmi2DoStep, energy-degrading specimen", 100),
    ("plant/doStep/external", "fmi2DoStep, external specimen force", 100),
    ("plant/getReal_4", "fmi2GetReal, 4 sensor outputs, up to date", None),
    ("plant/setReal_1", "fmi2SetReal, valve_command", None),
    ("plant/setReal_1+getReal_4", "fmi2SetReal then fmi2GetReal (outputs recomputed)", None),
    ("DobController.fmu through the C ABI (per call)", None, None),
    ("controller/doStep/dob_on", "fmi2DoStep, DOB on", 100),
    ("controller/doStep/dob_off", "fmi2DoStep, DOB off", 100),
    ("controller/setReal_4", "fmi2SetReal, 4 sensor inputs", None),
    ("controller/setReal_4+getReal_1", "fmi2SetReal then fmi2GetReal of valve_command (output recomputed)", None),
    ("Physics and controller without FMI", None, None),
    ("physics/Plant::step/none", "Plant::step, bare table", None),
    ("physics/Plant::step/linear-3.9Hz", "Plant::step, 3.9 Hz specimen", None),
    ("physics/Plant::step/linear-6.6Hz", "Plant::step, 6.6 Hz specimen", None),
    ("physics/Plant::step/linear-13.2Hz", "Plant::step, 13.2 Hz specimen", None),
    ("physics/Plant::step/degrading", "Plant::step, degrading specimen (drifting)", None),
    ("physics/Plant::step/bouc-wen", "Plant::step, Bouc–Wen specimen", None),
    ("physics/Plant::step/energy-degrading", "Plant::step, energy-degrading specimen", None),
    ("physics/Plant::step/external", "Plant::step, external specimen force", None),
    ("physics/Plant::outputs", "Plant::outputs", None),
    ("control/Controller::step/dob_on", "Controller::step, DOB on", None),
    ("control/Controller::step/dob_off", "Controller::step, DOB off", None),
    ("control/Controller::output", "Controller::output (feedthrough only)", None),
    ("FMU states and variable steps (issue: states in microseconds, variable h at most 2x fixed)", None, None),
    ("states/getFMUstate/plant/linear-6.6Hz+dob", "fmi2GetFMUstate, plant, 6.6 Hz specimen", 10_000),
    ("states/setFMUstate/plant/linear-6.6Hz+dob", "fmi2SetFMUstate, plant, 6.6 Hz specimen", 10_000),
    ("states/getFMUstate/controller/linear-6.6Hz+dob", "fmi2GetFMUstate, controller", 10_000),
    ("states/setFMUstate/controller/linear-6.6Hz+dob", "fmi2SetFMUstate, controller", 10_000),
    ("states/getFMUstate/plant/bouc-wen+dob", "fmi2GetFMUstate, plant, Bouc–Wen specimen", 10_000),
    ("states/setFMUstate/plant/bouc-wen+dob", "fmi2SetFMUstate, plant, Bouc–Wen specimen", 10_000),
    ("states/getFMUstate/plant-after-random-steps/bouc-wen+dob", "fmi2GetFMUstate, plant, Bouc–Wen, after 20,000 steps of random h", 10_000),
    ("states/setFMUstate/plant-after-random-steps/bouc-wen+dob", "fmi2SetFMUstate, plant, Bouc–Wen, after 20,000 steps of random h", 10_000),
    ("variable_step/fixed/linear-6.6Hz", "plant fmi2DoStep, h = 0.2 ms, 6.6 Hz specimen", None),
    ("variable_step/random/linear-6.6Hz", "plant fmi2DoStep, h random in [0.1, 0.2] ms, 6.6 Hz specimen", "2x:variable_step/fixed/linear-6.6Hz"),
    ("variable_step/fixed/external", "plant fmi2DoStep, h = 0.2 ms, external specimen", None),
    ("variable_step/random/external", "plant fmi2DoStep, h random, external specimen", "2x:variable_step/fixed/external"),
    ("variable_step/fixed/bouc-wen", "plant fmi2DoStep, h = 0.2 ms, Bouc–Wen specimen", None),
    ("variable_step/random/bouc-wen", "plant fmi2DoStep, h random, Bouc–Wen specimen", "2x:variable_step/fixed/bouc-wen"),
    ("Initialization", None, None),
    ("signal/generate_40s", "built-in reference, 40 s at 5 kHz (signal::generate)", 50e6),
]


def target_dir():
    if len(sys.argv) > 1:
        return pathlib.Path(sys.argv[1])
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--manifest-path", str(ROOT / "Cargo.toml")],
        check=True, capture_output=True, text=True,
    ).stdout
    return pathlib.Path(json.loads(out)["target_directory"])


def estimates(criterion):
    """{full_id: {baseline: median ns}} for every benchmark criterion ran."""
    found = {}
    for bj in criterion.glob("**/new/benchmark.json"):
        full_id = json.loads(bj.read_text())["full_id"]
        for baseline in ("new", "before"):
            est = bj.parent.parent / baseline / "estimates.json"
            if est.exists():
                found.setdefault(full_id, {})[baseline] = json.loads(est.read_text())["median"]["point_estimate"]
    return found


def show(ns):
    if ns is None:
        return ""
    if ns >= 1e6:
        return f"{ns / 1e6:.1f} ms"
    if ns >= 1e4:
        return f"{ns / 1e3:.1f} µs"
    return f"{ns:.0f} ns"


SPECIMENS = [
    ("none", "bare table"),
    ("linear-6.6Hz", "6.6 Hz specimen"),
    ("degrading", "degrading specimen (drifting)"),
    ("bouc-wen", "Bouc–Wen specimen"),
    ("energy-degrading", "energy-degrading specimen"),
    ("external", "external specimen force"),
]


# The Specimen FMU's building alone (bench/src/bin/building_loop.rs): its
# ShearBuilding::step in the Plant::step columns, with the 2x target (the
# FMU's doStep around it can only lower the ratio).
BUILDINGS = [
    ("building-linear", "Specimen.fmu building, 10 linear storeys (ShearBuilding::step, 40 s)"),
    ("building-bouc-wen", "Specimen.fmu building, 10 Bouc–Wen storeys (ShearBuilding::step, 4 s)"),
]


def instruction_table(bench):
    """The callgrind counts as a second table (empty if not measured)."""
    path = bench / "instructions.json"
    if not path.exists():
        return []
    now = json.loads(path.read_text())
    old_path = bench / "instructions-before.json"
    old = json.loads(old_path.read_text()) if old_path.exists() else {}
    head = ("| Instructions per 0.2 ms step (callgrind) | closed loop, DOB on | Plant::step "
            "| Plant::step, h random in [0.1, 0.2] ms | plant fmi2DoStep | fmi2DoStep, h random (target ≤ 2×) |")
    rule = "|---|---:|---:|---:|---:|---:|"
    if old:
        head += " closed loop before |"
        rule += "---:|"
    lines = ["", head, rule]

    def against(r, fixed, target):
        if r is None or not fixed:
            return ""
        mark = "" if target is None else (" ✓" if r <= target * fixed else " ✗")
        return f"{r:,} ({r / fixed:.2f}×{mark})"

    for key, what in SPECIMENS:
        if key not in now:
            continue
        n = now[key]
        ratio = against(n.get("plant_step_random"), n["plant_step"], None)
        dostep = n.get("plant_dostep")
        dostep_random = against(n.get("plant_dostep_random"), dostep, 2)
        closed = f"{n['closed_loop']:,}"
        linear = now.get("linear-6.6Hz", {}).get("closed_loop")
        if key in ("bouc-wen", "energy-degrading") and linear:
            # The hysteretic specimens' target: at most 1.5x the linear specimen's step.
            k = n["closed_loop"] / linear
            closed += f" ({k:.2f}× linear, target ≤ 1.5×{' ✓' if k <= 1.5 else ' ✗'})"
        row = (f"| {what} | {closed} | {n['plant_step']:,} | {ratio} "
               f"| {'' if dostep is None else f'{dostep:,}'} | {dostep_random} |")
        if old:
            before = old.get(key, {}).get("closed_loop")
            row += f" {before:,} |" if before else " |"
        lines.append(row)
    for key, what in BUILDINGS:
        if key not in now:
            continue
        fixed = now[key]["building_step"]
        ratio = against(now[key]["building_step_random"], fixed, 2)
        lines.append(f"| {what} | | {fixed:,} | {ratio} | | |" + (" |" if old else ""))
    return lines


def opensees_rows(bench, before):
    """The OpenSees specimens' cost per step against Specimen.fmu's (bench/opensees_cost.py)."""
    path = bench / "opensees_cost.json"
    if not path.exists():
        return []
    r = json.loads(path.read_text())
    pad = " |" if before else ""
    lines = [f"| **OpenSees specimens vs Specimen.fmu, per 0.2 ms step ({r['duration_s']:g} s, Python master)** | | |{pad}"]
    for name, x in r["examples"].items():
        twin = "Specimen.fmu" if x["fmu_twin"] else "Specimen.fmu's linear SDOF (no twin)"
        calls = x.get("specimen_us_by_call", {})
        top = ", ".join(f"{k} {v:.1f} µs" for k, v in list(calls.items())[:3])
        free = x.get("opensees_specimen_no_anchor_us")
        free = f"; without re-anchoring {free:.1f} µs" if free else ""
        lines.append(f"| OpenSees {name}: specimen alone (against {twin} {x['fmu_specimen_us']:.2f} µs; {top}{free}) "
                     f"| {x['opensees_specimen_us']:.1f} µs | |{pad}")
        lines.append(f"| OpenSees {name}: whole closed-loop step (against {x['fmu_loop_us']:.1f} µs) "
                     f"| {x['opensees_loop_us']:.1f} µs | |{pad}")
    return lines


def c_master_rows(path, before):
    """Our pair and each seat against the trivial pair under the C master (bench/c_master.py); the
    trivial seats hold trivial_fmu.c, or the FMU the file names (c_master_<FMU>.json, --trivial-fmu)."""
    if not path.exists():
        return []
    pad = " |" if before else ""
    r_all = json.loads(path.read_text())
    trivial = r_all.get("trivial", "bench/c-master/trivial_fmu.c")
    if trivial.startswith("bench/"):
        lines = [f"| **C master (bench/c-master/): our FMUs against trivial C FMUs, per 0.2 ms step** | | |{pad}"]
        other = "trivial"
    else:
        lines = [f"| **C master (bench/c-master/): our FMUs against {trivial}, per 0.2 ms step** | | |{pad}"]
        other = path.stem.removeprefix("c_master_")
    for key, what in (("quiet", "alone"), ("loaded", "beside two busy processes")):
        r = r_all.get(key)
        if r is None:
            continue
        for name, ratio, goal in (("our pair", "pair_ratio", 1.1), (f"our plant + {other} controller", "seat_plant_ratio", 1.0),
                                  (f"{other} plant + our controller", "seat_controller_ratio", 1.0)):
            ok = " ✓" if r[ratio] <= goal else " ✗"
            ns = {"pair_ratio": r["pair_ours"], "seat_plant_ratio": r["seat_plant"],
                  "seat_controller_ratio": r["seat_controller"]}[ratio]
            lines.append(f"| {name}, {what}: {ns:.0f} ns/step against the {other} pair's {r['pair_trivial']:.0f} ns "
                         f"| {r[ratio]:.2f}×{ok} | ≤ {goal}× |{pad}")
    r = r_all.get("instructions")
    if r is not None:
        for name, ratio, key, goal in (("our pair", "pair_ratio", "pair_ours", 1.1),
                                       (f"our plant + {other} controller", "seat_plant_ratio", "seat_plant", 1.0),
                                       (f"{other} plant + our controller", "seat_controller_ratio", "seat_controller", 1.0)):
            ok = " ✓" if r[ratio] <= goal else " ✗"
            lines.append(f"| {name}, instructions (callgrind): {r[key]:,.0f} per step against the {other} pair's "
                         f"{r['pair_trivial']:,.0f} | {r[ratio]:.2f}×{ok} | ≤ {goal}× |{pad}")
    return lines


def native_sweep_rows(path, before):
    """The sweep's native master against its Python loop (bench/native_sweep.py)."""
    if not path.exists():
        return []
    r = json.loads(path.read_text())
    pad = " |" if before else ""
    nat, py = r["per_run"]["native"], r["per_run"]["python"]
    ok = " ✓" if nat["loop_cpu_s"] <= 0.1 else " ✗"
    lines = [f"| **Sweeps: one 40 s run in a Dask worker (bench/native_sweep.py)** | | |{pad}",
             f"| native master (shaketable_native, keeping the 5 columns a sweep task uses), CPU of the run "
             f"(median of {len(nat['loop_cpu_s_all'])}, range {min(nat['loop_cpu_s_all']):.3f}–"
             f"{max(nat['loop_cpu_s_all']):.3f} s); Python loop {py['loop_cpu_s']:.2f} s "
             f"({r['per_run']['loop_cpu_ratio']:.1f}× the native); whole task {nat['task_cpu_s']:.2f} s "
             f"| {nat['loop_cpu_s']:.3f} s{ok} | ≤ 0.1 s |{pad}"]
    if "sweep" in r:
        s = r["sweep"]
        ok = " ✓" if s["wall_s"] <= 30 and not s["errors"] else " ✗"
        lines.append(f"| python/README.md sweep ({s['runs']} runs, 2 local workers, cluster start included; "
                     f"load average {s['load_average'][0]:.1f}), wall time | {s['wall_s']:.1f} s{ok} | ≤ 30 s |{pad}")
    return lines


def variable_step_rows(bench, before):
    """The plant's doStep with random against fixed steps in alternating chunks
    (closed_loop SPECIMEN dob STEPS plant-ratio), against the 2x target."""
    pad = " |" if before else ""
    lines = []
    for key, what in SPECIMENS:
        path = bench / f"variable_step_ratio-{key}.json"
        if not path.exists():
            continue
        r = json.loads(path.read_text())
        ok = " ✓" if r["ratio"] <= 2 else " ✗"
        lines.append(f"| plant fmi2DoStep, h random in [0.1, 0.2] ms against h = 0.2 ms, {what}, alternating "
                     f"chunks ({r['random_ns']:.0f} against {r['fixed_ns']:.0f} ns; quartiles of the ratio "
                     f"{r['ratio_q1']:.2f}–{r['ratio_q3']:.2f}) | {r['ratio']:.2f}×{ok} | ≤ 2× |{pad}")
    return lines


def goal_cells(est, ns, goal):
    """The ✓/✗ (and ratio) after the median, and the target cell, of one row."""
    if goal is None:
        return " | |"
    marks, targets = "", []
    for g in goal if isinstance(goal, tuple) else (goal,):
        if isinstance(g, str):
            # "2x:<id>": at most twice that benchmark's median.
            factor, ref = g.split(":", 1)
            ref_ns = est.get(ref, {}).get("new")
            versus = "fixed" if ref.startswith("variable_step/") else "linear"
            if ref_ns:
                ok = " ✓" if ns <= float(factor.rstrip("x")) * ref_ns else " ✗"
                marks += f" ({ns / ref_ns:.2f}× {versus}{ok})"
            targets.append(f"≤ {factor} {versus}")
        else:
            marks += " ✓" if ns <= g else " ✗"
            targets.append(f"≤ {show(g)}")
    return f"{marks} | {', '.join(targets)} |"


def main():
    target = target_dir()
    est = estimates(target / "criterion")
    before = any("before" in v for v in est.values())
    head = "| | median | target |" + (" before |" if before else "")
    lines = [head, "|---|---:|---:|" + ("---:|" if before else "")]
    for key, what, goal in ROWS:
        if what is None:
            lines.append(f"| **{key}** | | |" + (" |" if before else ""))
            continue
        e = est.get(key, {})
        if "new" not in e:
            continue
        row = f"| {what} | {show(e['new'])}{goal_cells(est, e['new'], goal)}"
        if before:
            row += f" {show(e.get('before'))} |"
        lines.append(row)
    fmpy = target / "bench" / "fmpy_overhead.json"
    if fmpy.exists():
        r = json.loads(fmpy.read_text())
        lines.append("| **Python Gauss–Seidel loop (fmpy), 40 s at 0.2 ms** | | |" + (" |" if before else ""))
        for name, what in (("fmpy", "fmpy's FMU2Slave methods"), ("ctypes", "ctypes fast path (python/shaketable/cosim.py)")):
            if name in r:
                x = r[name]
                share = 100 * x["share"]
                ok = " ✓" if share <= 5 else " ✗"
                q = x.get("fmu_ns_per_step_quartiles", [float("nan")] * 2)
                lines.append(
                    f"| {what}: our FMUs' share of the loop ({x['ours_us_per_step']:.2f} µs/step; no-op floor "
                    f"{x['noop_us_per_step']:.2f} µs/step; our FMUs {x['fmu_ns_per_step']:.0f} ns/step, quartiles "
                    f"{q[0]:.0f}–{q[1]:.0f}) | {share:.1f} %{ok} | ≤ 5 % |" + (" |" if before else "")
                )
    lines += variable_step_rows(target / "bench", before)
    lines += c_master_rows(target / "bench" / "c_master.json", before)
    for other in sorted((target / "bench").glob("c_master_*.json")):
        lines += c_master_rows(other, before)
    lines += native_sweep_rows(target / "bench" / "native_sweep.json", before)
    sizes = target / "bench" / "state_sizes.json"
    if sizes.exists():
        pad = " |" if before else ""
        for name, n in json.loads(sizes.read_text()).items():
            ok = " ✓" if n <= 16 * 1024 else " ✗"
            lines.append(f"| serialized FMU state, {name} | {n:,} bytes{ok} | ≤ 16 kB |{pad}")
    lines += opensees_rows(target / "bench", before)
    paper = target / "bench" / "paper_seconds.txt"
    if paper.exists():
        lines.append(
            f"| `cargo run --release -- paper` (every scenario, with figures), wall time | {float(paper.read_text()):.1f} s | a few s |"
            + (" |" if before else "")
        )
    lines += instruction_table(target / "bench")
    text = "\n".join(lines) + "\n"
    out = target / "bench" / "summary.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(text, end="")
    print(f"written {out}")


if __name__ == "__main__":
    main()
