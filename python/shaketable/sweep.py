"""Sweeps over specimens, on a Dask cluster (local or remote).

    python -m shaketable.sweep --grid --freq 1:20:12:log --mass-ratio 0.05:0.5:4:log --out out/sweep

A sweep is a list of `Run`s (a grid or a random sample over specimen
frequency, mass ratio, damping ratio, compensator and preset). For every
(preset, signal, compensator) the bare table runs once; its PSD is the "vs
bare" reference of all runs with that preset, signal and compensator. Each
finished run appends one JSON line to `<out>/results.jsonl` at once; a sweep
started again with the same `--out` skips the runs already there (resume). The table of all runs is then
written as `results.parquet` and `results.csv`, and the heat maps as PNG + SVG.

Execution: a local Dask cluster on this machine by default
(`LocalCluster(n_workers=2, threads_per_worker=1)`), an existing cluster with
`--scheduler tcp://host:8786`, or in this process with `--serial`. The FMUs
travel to the workers as bytes (`client.scatter(..., broadcast=True)`); the
workers need this package and fmpy installed, nothing else (no shared file
system).
"""

import argparse
import itertools
import json
import logging
import math
import os
import pathlib
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from . import native
from .fmus import as_blob
from .presets import PRESETS, ZETA_PAPER
from .runs import COMPENSATORS, METRIC_COLUMNS, SCHEMA, Run, plant_m_t, run_bare, run_specimen

RESULTS = "results.jsonl"


# ---- the points of a sweep -------------------------------------------------

def parse_axis(text):
    """Values of one axis: "a,b,c" (a list), "lo:hi:n" (n linearly spaced)
    or "lo:hi:n:log" (n log-spaced)."""
    text = str(text).strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "lin")):
            raise ValueError(f"axis {text!r}: expected lo:hi:n or lo:hi:n:log")
        try:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise ValueError(f"axis {text!r}: lo and hi must be numbers and n an integer (lo:hi:n[:log])") from None
        if n < 1:
            raise ValueError(f"axis {text!r}: n must be >= 1")
        if n == 1:
            return [lo]
        if len(parts) == 4 and parts[3] == "log":
            return [float(v) for v in np.geomspace(lo, hi, n)]
        return [float(v) for v in np.linspace(lo, hi, n)]
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"axis {text!r}: expected numbers a,b,c or lo:hi:n[:log]") from None


def parse_compensators(text):
    """The list of --compensator: names of COMPENSATORS, comma-separated (or an
    iterable of them), each once, in the order given."""
    items = text.split(",") if isinstance(text, str) else list(text)
    names = [str(x).strip() for x in items if str(x).strip()]
    if not names:
        raise ValueError(f"--compensator {text!r}: give at least one of {', '.join(COMPENSATORS)}")
    for x in names:
        if x not in COMPENSATORS:
            raise ValueError(f"--compensator {text!r}: unknown compensator {x!r} (known: {', '.join(COMPENSATORS)})")
    return list(dict.fromkeys(names))


def compensator_settings(dob=None, compensators=None):
    """The compensators a sweep runs, from --dob and --compensator.

    --dob alone is the older form: off = none, on = dob, both = none,dob (also
    the default when neither is given). --compensator alone runs its list.
    Together, --dob says whether the listed compensators are on: on = all of
    them (none may not be listed), both = them and none, off = none only (no
    other compensator may be listed).
    """
    if dob not in (None, "both", "on", "off"):
        raise ValueError(f"--dob {dob!r}: expected both, on or off")
    if compensators is None:
        return {None: ["none", "dob"], "both": ["none", "dob"], "on": ["dob"], "off": ["none"]}[dob]
    names = parse_compensators(compensators)
    text = ",".join(names)
    on = [c for c in names if c != "none"]
    if dob == "on" and "none" in names:
        raise ValueError(f"--compensator {text}: 'none' contradicts --dob on (drop --dob, or drop none)")
    if dob == "off" and on:
        raise ValueError(f"--compensator {text}: {on[0]} contradicts --dob off (--dob off runs only none)")
    if dob == "both":
        if not on:
            raise ValueError(f"--compensator {text}: --dob both needs a compensator to switch on besides none")
        return ["none"] + on
    return names


def grid(freqs, mass_ratios, zetas=(ZETA_PAPER,), dob=None, presets=("tuned",), duration_s=40.0, seed=1,
         specimen_factory=None, compensators=None):
    """Every combination of the axes (specimen_factory: see Run; dob and
    compensators: see compensator_settings)."""
    comps = compensator_settings(dob, compensators)
    return [
        Run(p, float(f), float(mr), float(z), None, float(duration_s), int(seed), specimen_factory, c)
        for p, z, mr, f, c in itertools.product(presets, zetas, mass_ratios, freqs, comps)
    ]


def random_sample(n, freq_range=(1.0, 20.0), mass_ratio_range=(0.05, 0.5), zeta_range=(ZETA_PAPER, ZETA_PAPER),
                  dob=None, presets=("tuned",), duration_s=40.0, seed=1, sample_seed=0, specimen_factory=None,
                  compensators=None):
    """n specimens drawn at random: frequency log-uniform, mass ratio uniform,
    damping ratio log-uniform; each run with every compensator setting and
    preset (so the settings of one specimen share it)."""
    comps = compensator_settings(dob, compensators)
    rng = np.random.default_rng(sample_seed)
    lf = np.log(freq_range)
    lz = np.log(zeta_range)
    f = np.exp(rng.uniform(lf[0], lf[1], n))
    mr = rng.uniform(mass_ratio_range[0], mass_ratio_range[1], n)
    z = np.exp(rng.uniform(lz[0], lz[1], n))
    return [
        Run(p, float(fi), float(mi), float(zi), None, float(duration_s), int(seed), specimen_factory, c)
        for p in presets for fi, mi, zi in zip(f, mr, z) for c in comps
    ]


# ---- the results file ------------------------------------------------------

class ResultsFile:
    """JSON lines, one row per finished run, appended and synced at once."""

    def __init__(self, path):
        self.path = pathlib.Path(path)

    def load(self):
        rows = []
        if not self.path.exists():
            return rows
        with open(self.path, encoding="utf-8") as fh:
            for line in fh:
                line = line.strip()
                if not line:
                    continue
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError:
                    # A line cut by an interruption: that run is simply not done.
                    continue
        return rows

    def append(self, row):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a+b") as fh:
            fh.seek(0, os.SEEK_END)
            if fh.tell() > 0:
                fh.seek(-1, os.SEEK_END)
                if fh.read(1) != b"\n":  # the previous writer was cut mid-line
                    fh.write(b"\n")
            fh.write((json.dumps(row, sort_keys=True) + "\n").encode("utf-8"))
            fh.flush()
            os.fsync(fh.fileno())


def _bare_cache_path(out, bare, plant, ctrl):
    name = f"{bare.signal_key}-{bare.compensator}".replace("/", "_")  # one bare table per compensator
    return pathlib.Path(out) / "bare" / f"{name}-{plant.sha256[:12]}-{ctrl.sha256[:12]}.npz"


def _save_bare(path, res):
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".part.npz")
    np.savez(tmp, a=res["a"], f=res["f"], psd=res["psd"], row=json.dumps(res["row"]))
    os.replace(tmp, path)


def _load_bare(path):
    with np.load(path) as z:
        return {"a": z["a"], "f": z["f"], "psd": z["psd"], "row": json.loads(str(z["row"]))}


# ---- running ---------------------------------------------------------------

@dataclass
class SweepResult:
    table: "object"  # pandas.DataFrame of every current row in the results file
    ran: list = field(default_factory=list)  # keys run now (bare runs included)
    skipped: list = field(default_factory=list)  # keys found done in the results file
    wall_s: float = 0.0  # the whole execution, a new local cluster's start included
    run_s: float = 0.0  # from the first task sent (FMUs scattered) to the last result
    out: pathlib.Path = None
    files: list = field(default_factory=list)


def default_fmu(name):
    """target/fmu/<name>.fmu of the repository this package sits in, else of the cwd."""
    here = pathlib.Path(__file__).resolve()
    for root in (here.parents[2], pathlib.Path.cwd()):
        p = root / "target" / "fmu" / f"{name}.fmu"
        if p.is_file():
            return p
    raise FileNotFoundError(
        f"{name}.fmu not found under target/fmu: build it with `cargo run --release -p packaging` "
        f"or pass its path")


def local_cluster(n_workers=2, threads_per_worker=1, **kw):
    """The default cluster: worker processes on this machine.

    The workers are started with SIGINT ignored (a disposition a child process
    inherits, and that Python leaves in place), so that Ctrl-C stops the sweep
    once, in this process, instead of also printing a traceback per worker.

    They are started without the MALLOC_TRIM_THRESHOLD_=65536 that
    distributed gives its workers. Setting it turns glibc's adaptive mmap
    threshold off, so that every array over 128 kB (a 40 s column is 1.6 MB)
    is a fresh mapping, faulted in page by page: 16,674 page faults and
    40-60 ms of CPU per 40 s task, against none. Left unset, a worker keeps
    up to 32 MB of freed memory for its next task.
    """
    import signal

    import dask
    from distributed import LocalCluster

    kw.setdefault("dashboard_address", None)
    kw.setdefault("processes", True)
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
            return LocalCluster(n_workers=n_workers, threads_per_worker=threads_per_worker, **kw)
    finally:
        signal.signal(signal.SIGINT, previous)


def run_sweep(runs, out, plant=None, controller=None, client=None, scheduler=None, n_workers=2,
              threads_per_worker=1, serial=False, progress=True, plots=True, log=None, master=None):
    """Run the sweep `runs` (a list of Run) into the directory `out`.

    Where: `serial=True` in this process; else on `client` (a distributed.Client),
    or on the cluster at `scheduler` (an address), or on a new
    LocalCluster(n_workers, threads_per_worker) closed at the end.
    `plant`, `controller`: paths or FmuBlobs (default target/fmu/*.fmu).
    Runs already in <out>/results.jsonl with the same FMUs are skipped.
    `master`: "native" (the Rust master, shaketable.native), "python" (the
    ctypes loop, shaketable.cosim) or None: native wherever the extension
    imports, run by run (each row's `master` says which one ran).
    """
    log = log or (lambda msg: print(msg, file=sys.stderr))
    if master is not None and master not in native.MASTERS:
        raise ValueError(f"run_sweep: master = {master!r}; expected one of {', '.join(native.MASTERS)} or None")
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plant = as_blob(plant if plant is not None else default_fmu("ShakingTable"))
    ctrl = as_blob(controller if controller is not None else default_fmu("DobController"))
    m_t = plant_m_t(plant)
    results = ResultsFile(out / RESULTS)

    def current(row):
        return (row.get("plant_sha256") == plant.sha256 and row.get("controller_sha256") == ctrl.sha256
                and row.get("schema") == SCHEMA)

    rows = results.load()
    done = {r["key"] for r in rows if current(r)}
    stale = {r["key"] for r in rows if not current(r)} - done
    if stale:
        log(f"{len(stale)} run(s) in {results.path} were made with other FMUs or an older row layout: "
            f"they run again")

    specimen_runs = list(dict.fromkeys(r for r in runs if not r.bare))
    todo = [r for r in specimen_runs if r.key not in done]
    skipped = [r.key for r in specimen_runs if r.key in done]
    bares = list(dict.fromkeys(r.bare_run() for r in specimen_runs))
    needed = {r.bare_run() for r in todo}
    bare_todo, bare_cached = [], {}
    for b in bares:
        cache = _bare_cache_path(out, b, plant, ctrl)
        if b.key in done and cache.is_file():
            skipped.append(b.key)
            if b in needed:
                bare_cached[b] = _load_bare(cache)
        elif b.key in done and b not in needed:
            skipped.append(b.key)
        else:
            bare_todo.append(b)

    ran = []

    def on_bare(b, res):
        if res["a"] is not None:
            _save_bare(_bare_cache_path(out, b, plant, ctrl), res)
        results.append(res["row"])
        ran.append(b.key)

    def on_row(row):
        results.append(row)
        ran.append(row["key"])

    n_total = len(bare_todo) + len(todo)
    log(f"sweep: {len(specimen_runs)} runs + {len(bares)} bare; to run now: {len(todo)} + {len(bare_todo)} bare"
        f" ({len(skipped)} already in {results.path})")
    if master is None:
        here = "native" if native.available() else f"python ({native.UNAVAILABLE})"
        log(f"master: native wherever shaketable_native imports, else python (in this process: {here})")
    else:
        log(f"master: {master} (asked)")
    def finish(drawing_client):
        """The table, and the heat maps (drawn by the cluster's workers while it is up)."""
        table = build_table(results.load(), plant, ctrl)
        files = write_table(table, out)
        if plots and len(table):
            from .plots import heatmaps

            files += heatmaps(table, out, client=drawing_client, log=log)
        return table, files

    t0 = time.perf_counter()
    run_s = 0.0
    if n_total and not serial:
        own_cluster = None
        own_client = None
        if client is None:
            from distributed import Client

            if scheduler:
                own_client = Client(scheduler)
            else:
                own_cluster = local_cluster(n_workers, threads_per_worker)
                own_client = Client(own_cluster)
            client = own_client
        try:
            run_s = _run_dask(client, plant, ctrl, m_t, bare_todo, bare_cached, todo, on_bare, on_row, progress,
                              master)
            wall = time.perf_counter() - t0
            table, files = finish(client)
        finally:
            if own_client is not None:
                own_client.close()
            if own_cluster is not None:
                own_cluster.close()
    else:
        if n_total:
            run_s = _run_serial(plant, ctrl, m_t, bare_todo, bare_cached, todo, on_bare, on_row, progress, master)
        wall = time.perf_counter() - t0
        table, files = finish(None if serial else client)
    return SweepResult(table=table, ran=ran, skipped=skipped, wall_s=wall, run_s=run_s, out=out, files=files)


def _progress(total, enabled):
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="run", desc="sweep", disable=not enabled, file=sys.stderr, smoothing=0.1)


def _run_serial(plant, ctrl, m_t, bare_todo, bare_cached, todo, on_bare, on_row, progress, master):
    t0 = time.perf_counter()
    bare_res = dict(bare_cached)
    with _progress(len(bare_todo) + len(todo), progress) as bar:
        for b in bare_todo:
            res = run_bare(plant, ctrl, b, m_t, master)
            on_bare(b, res)
            bare_res[b] = res
            bar.update()
        for r in todo:
            on_row(run_specimen(plant, ctrl, r, bare_res.get(r.bare_run()), m_t, master))
            bar.set_postfix_str(r.key, refresh=False)
            bar.update()
    return time.perf_counter() - t0


def _run_dask(client, plant, ctrl, m_t, bare_todo, bare_cached, todo, on_bare, on_row, progress, master):
    from distributed import as_completed

    t0 = time.perf_counter()
    # The FMUs travel once to every worker (and on demand to workers that join later).
    pf = client.scatter(plant, broadcast=True, hash=True)
    cf = client.scatter(ctrl, broadcast=True, hash=True)
    bare_fut, which = {}, {}
    for b in bare_todo:
        fut = client.submit(run_bare, pf, cf, b, m_t, master, pure=False, priority=10)
        bare_fut[b] = fut
        which[fut.key] = ("bare", b)
    for b, res in bare_cached.items():
        bare_fut[b] = client.scatter([res])[0]  # a list: scatter would take a dict for a mapping
    futures = list(bare_fut[b] for b in bare_todo)
    for r in todo:
        fut = client.submit(run_specimen, pf, cf, r, bare_fut[r.bare_run()], m_t, master, pure=False)
        which[fut.key] = ("run", r)
        futures.append(fut)
    remaining = set(futures)
    try:
        with _progress(len(futures), progress) as bar:
            for fut in as_completed(futures):
                kind, r = which[fut.key]
                res = fut.result()
                if kind == "bare":
                    on_bare(r, res)
                else:
                    on_row(res)
                    bar.set_postfix_str(r.key, refresh=False)
                remaining.discard(fut)
                fut.release()
                bar.update()
    finally:
        if remaining:  # interrupted: what finished is in the results file already
            client.cancel(list(remaining))
    return time.perf_counter() - t0


# ---- the table -------------------------------------------------------------

COLUMNS = [
    "key", "kind", "preset", "f_hz", "mass_ratio", "zeta", "compensator", "dob", "duration_s", "seed",
    "M_t", "M_b", "K_b", "C_b",
] + METRIC_COLUMNS + [
    "error", "warnings", "n_steps", "loop_s", "task_s", "cpu_s", "us_per_step", "master", "host", "pid", "bare_key",
    "plant_sha256", "controller_sha256", "finished_at", "schema",
]


def build_table(rows, plant=None, ctrl=None):
    """A DataFrame of the rows (the last row of each key wins); with the FMUs
    given, only rows made with them and the current row layout."""
    import pandas as pd

    if plant is not None:
        rows = [r for r in rows if r.get("plant_sha256") == plant.sha256
                and r.get("controller_sha256") == ctrl.sha256 and r.get("schema") == SCHEMA]
    last = {}
    for r in rows:
        last[r["key"]] = r
    df = pd.DataFrame(list(last.values()))
    if df.empty:
        return pd.DataFrame(columns=COLUMNS)
    for c in COLUMNS:
        if c not in df:
            df[c] = None
    df = df[COLUMNS + [c for c in df.columns if c not in COLUMNS]]
    df["_bare"] = df["kind"] != "bare"
    df["_comp"] = [COMPENSATORS.index(c) if c in COMPENSATORS else len(COMPENSATORS) for c in df["compensator"]]
    df = df.sort_values(["preset", "duration_s", "seed", "_bare", "zeta", "mass_ratio", "f_hz", "_comp"],
                        na_position="first", kind="stable").drop(columns=["_bare", "_comp"]).reset_index(drop=True)
    return df


def write_table(table, out):
    out = pathlib.Path(out)
    files = []
    p = out / "results.parquet"
    table.to_parquet(p, index=False)
    files.append(p)
    p = out / "results.csv"
    table.to_csv(p, index=False)
    files.append(p)
    return files


def summarize(table):
    """Text: per specimen, max |dev vs bare| under each compensator (each
    against the bare table under the same compensator)."""
    s = table[(table["kind"] == "specimen")]
    if s.empty:
        return "no specimen runs"
    idx = ["preset", "duration_s", "seed", "zeta", "mass_ratio", "f_hz"]
    piv = s.pivot_table(index=idx, columns="compensator", values="vs_bare_max_abs_dev_db", aggfunc="first")
    comps = [c for c in COMPENSATORS if c in piv.columns]
    head = "".join(f" {c:>13s}" for c in comps)
    lines = [f"{'preset':7s} {'T':>4s} {'zeta':>7s} {'M_b/M_t':>8s} {'f [Hz]':>7s} {head}"
             f"   max |dev vs bare| [dB]"]
    for k, row in piv.iterrows():
        vals = "".join(f" {row.get(c, float('nan')):13.2f}" for c in comps)
        lines.append(f"{k[0]:7s} {k[1]:4g} {k[3]:7.4g} {k[4]:8.4g} {k[5]:7.3f} {vals}")
    return "\n".join(lines)


# ---- command line ----------------------------------------------------------

def _range(values):
    return (min(values), max(values))


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line (no usage block), exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser():
    p = _Parser(
        prog="python -m shaketable.sweep",
        description="Sweep specimens of the shaking table (ShakingTable.fmu + DobController.fmu) on Dask: "
                    "a table of the docs/metrics.md metrics per run and heat maps of the PSD deviation.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--grid", action="store_true", help="every combination of the axes (the default)")
    mode.add_argument("--random", type=int, metavar="N",
                      help="N specimens drawn at random within the axes' ranges (frequency and damping "
                           "log-uniform, mass ratio uniform), each with every compensator and --preset")
    p.add_argument("--freq", default="1:20:12:log",
                   help="specimen natural frequencies [Hz]: a,b,c | lo:hi:n | lo:hi:n:log (K_b = M_b (2 pi f)^2)")
    p.add_argument("--mass-ratio", default="0.05:0.5:4:log", help="M_b / M_t (M_t = 2700 kg): same forms")
    p.add_argument("--zeta", default=str(ZETA_PAPER), help="damping ratios (C_b = 2 zeta sqrt(K_b M_b)): same forms")
    p.add_argument("--compensator", default=None, metavar="LIST",
                   help=f"comma list of compensators ({', '.join(COMPENSATORS)}): none = dob_enabled false, "
                        "the others = that controller compensator on; each runs against the bare table under "
                        "the same compensator (default: none,dob, or what --dob says)")
    p.add_argument("--dob", choices=("both", "on", "off"), default=None,
                   help="the older form: off = none, on = dob, both = none,dob (the default); with "
                        "--compensator: on = every listed one on, both = them and none, off = none only")
    p.add_argument("--preset", default="tuned", help=f"comma list of presets ({', '.join(PRESETS)})")
    p.add_argument("--duration", type=float, default=40.0,
                   help="reference_duration [s] of the built-in signal (>= 6.6 s: one Welch segment)")
    p.add_argument("--seed", type=int, default=1, help="reference_seed of the built-in signal")
    p.add_argument("--sample-seed", type=int, default=0, help="seed of --random")
    p.add_argument("--specimen-factory", metavar="MODULE:FUNCTION", default=None,
                   help="a Python specimen (e.g. shaketable.specimens.examples:bouc_wen_sdof_specimen, an OpenSees "
                        "model) made by FUNCTION(mass=M_b, stiffness=K_b, damping=C_b) for each run, in place of "
                        "the plant's linear specimen; importable on the workers")
    p.add_argument("--out", required=True, type=pathlib.Path,
                   help="output directory (results.jsonl, results.parquet, results.csv, heat maps); "
                        "running again with the same --out resumes")
    p.add_argument("--plant", type=pathlib.Path, default=None, help="ShakingTable.fmu (default target/fmu/)")
    p.add_argument("--controller", type=pathlib.Path, default=None, help="DobController.fmu (default target/fmu/)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the existing Dask cluster at ADDRESS (e.g. tcp://10.0.0.5:8786)")
    where.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    p.add_argument("--workers", type=int, default=2, help="worker processes of the local cluster")
    p.add_argument("--threads-per-worker", type=int, default=1, help="threads per worker of the local cluster")
    p.add_argument("--master", choices=native.MASTERS, default=None,
                   help="who steps the FMUs: native (the Rust master, the shaketable_native extension) or python "
                        "(the ctypes loop); default: native wherever the extension imports, else python")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="no heat maps")
    p.add_argument("--dry-run", action="store_true", help="list the runs and stop")
    return p


def runs_from_args(a):
    presets = [s.strip() for s in a.preset.split(",") if s.strip()]
    freqs, mrs, zetas = parse_axis(a.freq), parse_axis(a.mass_ratio), parse_axis(a.zeta)
    if a.random:
        return random_sample(a.random, _range(freqs), _range(mrs), _range(zetas), a.dob, presets,
                             a.duration, a.seed, a.sample_seed, a.specimen_factory, a.compensator)
    return grid(freqs, mrs, zetas, a.dob, presets, a.duration, a.seed, a.specimen_factory, a.compensator)


class DaskCancelRace(logging.Filter):
    """Drops one record: distributed's sync() (2026.11) answers Ctrl-C by scheduling a cancel of the future it
    waits on, and when Ctrl-C comes before that future exists, the event loop logs the cancel's NameError with a
    traceback, after the sweep's own one-line message. Every other record passes."""

    def filter(self, record):
        exc = record.exc_info[1] if record.exc_info else None
        return not (isinstance(exc, NameError) and "future" in str(exc) and "sync.<locals>.cancel" in record.getMessage())


def main(argv=None):
    logging.getLogger("tornado.application").addFilter(DaskCancelRace())
    parser = build_parser()
    a = parser.parse_args(argv)
    try:
        runs = runs_from_args(a)
    except ValueError as e:  # a bad axis, preset or duration: one line, as for argparse's own errors
        parser.error(str(e))
    if a.master == "native" and a.specimen_factory:
        parser.error(f"--master native: the native master cannot step the Python specimen --specimen-factory "
                     f"{a.specimen_factory} (use --master python, or leave --master out)")
    if a.dry_run:
        for r in runs:
            print(r.key)
        print(f"{len(runs)} runs + {len({r.bare_run() for r in runs})} bare", file=sys.stderr)
        return 0
    try:
        res = run_sweep(runs, a.out, plant=a.plant, controller=a.controller, scheduler=a.scheduler,
                        n_workers=a.workers, threads_per_worker=a.threads_per_worker, serial=a.serial,
                        progress=not a.no_progress, plots=not a.no_plots, master=a.master)
    except KeyboardInterrupt:
        done = len(ResultsFile(a.out / RESULTS).load())
        print(f"\ninterrupted: {done} rows are in {a.out / RESULTS}; the same command resumes", file=sys.stderr)
        return 130
    t = res.table
    ran = t[t["key"].isin(res.ran)]
    summary = {
        "runs_ran": len(res.ran), "runs_skipped": len(res.skipped), "wall_s": res.wall_s, "run_s": res.run_s,
        "where": "serial" if a.serial else (a.scheduler or f"LocalCluster(n_workers={a.workers}, "
                                                              f"threads_per_worker={a.threads_per_worker})"),
        "duration_s": a.duration,
        # Which master stepped the runs that ran now (runs: count), e.g. {"native": 193}.
        "master": ran["master"].fillna("none (failed)").value_counts().to_dict() if len(ran) else {},
        "mean_task_s": float(ran["task_s"].mean()) if len(ran) else None,
        "mean_loop_s": float(ran["loop_s"].mean()) if len(ran) else None,
        "mean_cpu_s": float(ran["cpu_s"].mean()) if len(ran) else None,
        "mean_us_per_step": float(ran["us_per_step"].mean()) if len(ran) else None,
        "errors": int((t["error"].fillna("") != "").sum()),
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
    }
    if len(res.ran) and res.run_s > 0:
        summary["runs_per_s"] = len(res.ran) / res.run_s
        summary["run_s_per_run"] = res.run_s / len(res.ran)
        summary["task_s_per_40s_simulated"] = (summary["mean_task_s"] or math.nan) * 40.0 / a.duration
    (a.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(summarize(t))
    print("master: " + (", ".join(f"{k} ({v} runs)" for k, v in summary["master"].items()) or "no run ran"))
    print(json.dumps(summary, indent=2))
    for f in res.files:
        print(f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
