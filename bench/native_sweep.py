#!/usr/bin/env python3
"""Sweeps through the native master against the Python loop.

1. CPU seconds of one 40 s run (200 000 closed-loop steps, the bare table,
   preset tuned, DOB on) in a Dask worker: the step loop alone
   (`native.run_closed_loop` with the columns a sweep task keeps /
   `cosim.run_closed_loop`, time.thread_time around the call: loading and
   instantiating the FMUs included) and the
   whole sweep task (`runs.run_bare`: the run, its two Welch PSDs and metrics;
   the row's cpu_s). Native and Python runs alternate, in one worker of a
   LocalCluster(2 workers, 1 thread), so that the machine's load hits both alike.
2. The python/README.md sweep (`--freq 1:20:16:log --mass-ratio 0.05:0.5:6:log
   --dob both --preset tuned --duration 40`: 192 specimen runs + 2 bare) as a
   user starts it, `python -m shaketable.sweep ... --master native` on 2 local
   workers: the wall time of the whole command (Python's start, the cluster's
   start, the runs, the table and the heat maps).

Usage (from the workspace root, after tests/setup-python.sh and
`cargo run --release -p packaging`):

    .venv/bin/python bench/native_sweep.py [--reps 5] [--no-sweep]

Writes target/bench/native_sweep.json. Targets (issue 15): at most 0.1 s of
CPU per 40 s run in a worker, at most 30 s for the sweep.
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
SWEEP = ["--grid", "--freq", "1:20:16:log", "--mass-ratio", "0.05:0.5:6:log", "--dob", "both", "--preset", "tuned",
         "--duration", "40"]


def one_run(plant, ctrl, master):
    """In a worker: the CPU and wall seconds of a 40 s loop, and of the whole sweep task."""
    from shaketable import cosim, native, runs
    from shaketable.fmus import local_path

    run = runs.Run(duration_s=40.0, compensator="dob")
    n = int(round(run.duration_s / cosim.H))
    args = (local_path(plant), local_path(ctrl), run.plant_start(), run.ctrl_start(), n)
    c0, t0 = time.thread_time(), time.perf_counter()
    if master == "native":  # the columns a sweep task keeps, as runs.run_bare asks for them
        native.run_closed_loop(*args, record=runs.USED)
    else:
        cosim.run_closed_loop(*args)
    cpu, wall = time.thread_time() - c0, time.perf_counter() - t0
    row = runs.run_bare(plant, ctrl, run, master=master)["row"]
    if row["error"] or row["master"] != master:
        raise RuntimeError(f"run_bare with master {master}: {row['error'] or row['master']}")
    return {"loop_cpu_s": cpu, "loop_wall_s": wall, "task_cpu_s": row["cpu_s"], "task_wall_s": row["task_s"]}


def per_run(reps):
    from distributed import Client

    from shaketable import native, sweep
    from shaketable.fmus import FmuBlob

    native.choose("native")  # refuse to measure without the extension
    plant = FmuBlob.from_path(sweep.default_fmu("ShakingTable"))
    ctrl = FmuBlob.from_path(sweep.default_fmu("DobController"))
    cluster = sweep.local_cluster(2, 1)
    try:
        with Client(cluster) as client:
            worker = sorted(client.scheduler_info()["workers"])[0]
            pf = client.scatter(plant, broadcast=True)
            cf = client.scatter(ctrl, broadcast=True)
            client.submit(one_run, pf, cf, "native", workers=[worker], pure=False).result()  # warm: extract, import
            got = {"native": [], "python": []}
            for _ in range(reps):
                for master in ("native", "python"):
                    got[master].append(client.submit(one_run, pf, cf, master, workers=[worker], pure=False).result())
    finally:
        cluster.close()
    out = {}
    for master, rs in got.items():
        out[master] = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
        out[master]["loop_cpu_s_all"] = [r["loop_cpu_s"] for r in rs]
    out["loop_cpu_ratio"] = out["python"]["loop_cpu_s"] / out["native"]["loop_cpu_s"]
    return out


def whole_sweep():
    with tempfile.TemporaryDirectory(prefix="native-sweep-") as d:
        cmd = [sys.executable, "-m", "shaketable.sweep", *SWEEP, "--out", d, "--master", "native", "--no-progress"]
        t0 = time.perf_counter()
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stderr[-3000:]}")
        s = json.loads((pathlib.Path(d) / "summary.json").read_text())
    return {"command": "python -m shaketable.sweep " + " ".join(SWEEP) + " --master native", "wall_s": wall,
            "run_sweep_wall_s": s["wall_s"], "runs": s["runs_ran"], "errors": s["errors"], "master": s["master"],
            "mean_cpu_s": s["mean_cpu_s"], "mean_task_s": s["mean_task_s"], "load_average": s["load_average"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--reps", type=int, default=5, help="40 s runs per master in the worker")
    p.add_argument("--no-sweep", action="store_true", help="skip the README's sweep (a few minutes)")
    a = p.parse_args()
    res = {"load_average_before": os.getloadavg(), "per_run": per_run(a.reps)}
    print(json.dumps(res["per_run"], indent=2))
    if not a.no_sweep:
        res["sweep"] = whole_sweep()
        print(json.dumps(res["sweep"], indent=2))
    out = ROOT / "target" / "bench" / "native_sweep.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    print(f"written {out}")


if __name__ == "__main__":
    main()
