"""Helpers of test_masters.py: the same closed loop through several FMI masters.

- the project's Rust runner (`shaketable run`), read from its CSV;
- fmpy with the hand-written master of cosim.py (Gauss-Seidel or Jacobi);
- fmpy.ssp.simulate_ssp on the SSP that ssp/build.py packs;
- libcosim and Ecos on the same SSP (or on one FMU), through fmi_tools.py in a
  subprocess.
"""

import importlib.util
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.signal

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SSP_SRC = ROOT / "ssp"
SSP_OUT = ROOT / "target" / "ssp"
TOOLS = HERE / "fmi_tools.py"


# ------------------------------------------------------------------ runner --
def _runner_sources():
    """The files whose change makes target/release/shaketable stale (it has no path dependencies)."""
    files = [ROOT / "Cargo.toml", ROOT / "Cargo.lock", ROOT / "runner" / "Cargo.toml"]
    for d in ("src", "scenarios", "assets"):  # not tests/: they are not part of the binary
        files += [p for p in (ROOT / "runner" / d).rglob("*") if p.is_file()]
    return files


def runner_binary():
    """target/release/shaketable, built by `cargo build --release -p runner` if missing or stale.

    tests/run.sh's `cargo test --workspace --release` has built it already, so
    normally nothing is run (cargo itself is not asked: a `-p` build may
    unify dependency features differently from the workspace build and
    rebuild them). SHAKETABLE_BIN overrides.
    """
    env = os.environ.get("SHAKETABLE_BIN")
    if env:
        return pathlib.Path(env)
    exe = ROOT / "target" / "release" / "shaketable"
    newest = max(p.stat().st_mtime for p in _runner_sources() if p.exists())
    if exe.is_file() and exe.stat().st_mtime >= newest:
        return exe
    cargo = shutil.which("cargo")
    if not cargo:
        raise FileNotFoundError(f"{exe} is {'stale' if exe.is_file() else 'missing'} and cargo is not on PATH")
    r = subprocess.run([cargo, "build", "--release", "--quiet", "-p", "runner"],
                       cwd=ROOT, capture_output=True, text=True, timeout=1800)
    if r.returncode != 0:
        raise RuntimeError(f"cargo build --release -p runner failed:\n{r.stderr[-4000:]}")
    return exe


def run_runner(exe, fmu_dir, args, out_dir):
    """`shaketable --no-build --fmu-dir FMU_DIR run ARGS --out OUT_DIR`; returns (columns, stdout).

    Columns: {"time": ..., "plant.table_acceleration": ..., ...} from the one CSV written.
    """
    cmd = [str(exe), "--no-build", "--fmu-dir", str(fmu_dir), "run", *args, "--no-baseline", "--csv", "--jobs", "1",
           "--out", str(out_dir)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr[-4000:]}")
    csvs = sorted(pathlib.Path(out_dir).glob("*.csv"))
    if len(csvs) != 1:
        raise RuntimeError(f"expected one CSV in {out_dir}, found {[c.name for c in csvs]}")
    return read_csv(csvs[0]), r.stdout


def cached_runner(fmu_dir, rows, report, prefix):
    """run(key, args) -> columns of `shaketable run ARGS` (see run_runner), run once
    per key: the wall time goes to report["runner_wall_s"][key], and the CSV must
    have `rows` rows. Fails the test (pytest.fail) if the runner is not available."""
    import pytest

    try:
        exe = runner_binary()
    except Exception as e:
        pytest.fail(f"the Rust runner is not available: {e}", pytrace=False)
    cache = {}

    def run(key, args):
        if key not in cache:
            with tempfile.TemporaryDirectory(prefix=prefix) as d:
                t0 = time.perf_counter()
                cols, _ = run_runner(exe, fmu_dir, args, d)
                report.setdefault("runner_wall_s", {})[key] = time.perf_counter() - t0
            assert len(cols["time"]) == rows, f"the runner wrote {len(cols['time'])} rows, not {rows}"
            cache[key] = cols
        return cache[key]

    return run


def read_csv(path):
    """A CSV in fmpy's result format: quoted names, then one row per point."""
    with open(path) as f:
        names = [n.strip().strip('"') for n in f.readline().strip().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i].copy() for i, n in enumerate(names)}


# --------------------------------------------------------------------- SSP --
def build_ssp(name, fmu_dir, out_dir=SSP_OUT):
    """Runs ssp/build.py for one folder; returns the .ssp path."""
    r = subprocess.run(
        [sys.executable, str(SSP_SRC / "build.py"), "--fmu-dir", str(fmu_dir), "--out-dir", str(out_dir), name],
        capture_output=True, text=True, timeout=120,
    )
    if r.returncode != 0:
        raise RuntimeError(f"ssp/build.py {name} failed:\n{r.stdout}{r.stderr}")
    return pathlib.Path(out_dir) / f"{name}.ssp"


def _typed(p):
    if p.type == "Real":
        return float(p.value)
    if p.type in ("Integer", "Enumeration"):
        return int(p.value)
    if p.type == "Boolean":
        v = str(p.value).strip().lower()
        if v not in ("true", "false", "1", "0"):
            raise ValueError(f"{p.name}: {p.value!r} is not an xs:boolean")
        return v in ("true", "1")
    return p.value


def ssp_bindings(ssp_path):
    """{component: {variable: typed value}} of every inline or referenced ParameterBinding."""
    from fmpy.ssp.ssd import Component, read_ssd

    ssd = read_ssd(str(ssp_path))  # validates against the SSP 1.0 schema
    out = {}
    for c in ssd.system.elements:
        if isinstance(c, Component):
            vals = out.setdefault(c.name, {})
            for b in c.parameterBindings:
                for ps in b.parameterValues:
                    for p in ps.parameters:
                        vals[p.name] = _typed(p)
    return out


def fmpy_parameter_set(bindings):
    """The bindings as the ParameterSet that fmpy.ssp.simulate_ssp takes.

    fmpy 0.3.32 reads ParameterBindings (read_ssd) but simulate_ssp applies only
    its `parameter_set` argument, with names "component.variable". Its
    set_value also needs typed values: it sets a Boolean to `value != 0.0`
    (so the string "false" would be true) and an Enumeration to int(value).
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet

    ps = ParameterSet(name="bindings")
    for comp, vals in bindings.items():
        for name, v in vals.items():
            ps.parameters.append(Parameter(name=f"{comp}.{name}", value=v))
    return ps


def accumulated_points(h, n):
    """t_0 = 0, t_(k+1) = t_k + h in double precision: fmpy.ssp's and Ecos's clock."""
    pts, t = [], 0.0
    for _ in range(n):
        pts.append(t)
        t += h
    return pts


def nanosecond_points(h, n):
    """libcosim's clock: t_k = (k * h_ns) ns as double, h_k = t_(k+1) - t_k."""
    ns = int(round(h * 1e9))
    t = [(k * ns) / 1e9 for k in range(n + 1)]
    return t[:-1], [t[k + 1] - t[k] for k in range(n)]


# ------------------------------------------------------------ other tools --
def tool_unavailable(tool):
    """None if `tool` can run here, else the concrete reason it cannot."""
    if tool == "libcosim":
        if importlib.util.find_spec("libcosimpy") is None:
            return ("libcosimpy is not installed in this Python (tests/setup-python.sh installs "
                    "tests/requirements-masters.txt). libcosimpy 0.0.6 is published as binary wheels only "
                    "(libcosimc prebuilt, e.g. cp311-manylinux_2_28_x86_64); where there is none, "
                    "libcosimc has to be built from source with conan")
    elif tool == "ecos":
        if importlib.util.find_spec("ecospy") is None:
            return ("ecospy is not installed in this Python (tests/setup-python.sh installs "
                    "tests/requirements-masters.txt). ecospy 0.7.2 is a py3-none-any wheel carrying "
                    "libecosc.so for x86_64 Linux (glibc >= 2.34) and libecosc.dll")
    else:
        raise ValueError(tool)
    r = subprocess.run([sys.executable, str(TOOLS), "probe", tool], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["(no message)"])[-1]
        hint = ""
        if tool == "ecos" and "libtbb" in r.stderr:
            hint = (" -- libecosc.so needs libtbb.so.12 (oneTBB): `pip install tbb==2023.2.0` "
                    "(tests/requirements-masters.txt) or `apt-get install libtbb12`")
        return f"{tool} is installed but its native library does not load here: {last}{hint}"
    return None


def run_tool(tool, job, timeout=300):
    """Runs fmi_tools.py TOOL on `job` in a subprocess; returns (arrays, meta, log)."""
    with tempfile.TemporaryDirectory(prefix=f"masters-{tool}-") as d:
        jp, op = pathlib.Path(d) / "job.json", pathlib.Path(d) / "out.npz"
        jp.write_text(json.dumps(job))
        r = subprocess.run([sys.executable, str(TOOLS), tool, str(jp), str(op)],
                           capture_output=True, text=True, timeout=timeout)
        log = (r.stdout + r.stderr).strip()
        if r.returncode != 0 or not op.is_file():
            raise RuntimeError(f"{tool} job failed (exit code {r.returncode}):\n{log[-6000:]}")
        with np.load(op) as z:
            arrays = {k: z[k].copy() for k in z.files if k != "meta"}
            meta = json.loads(str(z["meta"]))
    return arrays, meta, log


# ------------------------------------------------------------- comparison --
def rel_diff(x, y):
    """max |x - y| / max |y| (peak-normalised; absolute where y is all zeros)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape:
        raise ValueError(f"shapes {x.shape} and {y.shape}")
    scale = float(np.max(np.abs(y))) or 1.0
    return float(np.max(np.abs(x - y)) / scale)


def compare(a, b, names):
    """Per name: (rel_diff, bit-identical) of a[name] against b[name]."""
    return {n: {"max_rel_diff": rel_diff(a[n], b[n]), "bit_identical": bool(np.array_equal(a[n], b[n]))} for n in names}


# Tolerances against the runner, relative to each signal's peak. The same
# binaries and call sequence leave only clock rounding (about 1e-13); the DOB's
# estimate is a difference of nearly equal terms and its command passes it
# through a gain rising like s^3, so they get 1e-10.
TOL = 1e-12
TOL_DOB = 1e-10
DOB_COLS = ("controller.disturbance_estimate", "controller.dob_command")


def tol(col):
    return TOL_DOB if col in DOB_COLS else TOL


def outside(cmp):
    """'' if every column is within its tolerance, else one line per column that is not."""
    return "\n".join(f"  {n}: max rel diff {v['max_rel_diff']:.3e} > {tol(n):g}"
                     for n, v in cmp.items() if v["max_rel_diff"] > tol(n))


def ssp_verdict(res, wall, cmp, same, table_column):
    """Report of an fmpy.ssp run against the runner's Jacobi (`cmp`) and against
    cosim's Jacobi replayed on fmpy.ssp's accumulated clock (`same`); asserts both."""
    report = {
        "steps_made": len(res), "wall_s": wall,
        "max_rel_diff_table_acceleration": cmp[table_column]["max_rel_diff"],
        "max_rel_diff_any_column": max(v["max_rel_diff"] for v in cmp.values()),
        "max_rel_diff_per_column": {c: v["max_rel_diff"] for c, v in cmp.items()},
        "bit_identical_to_runner": all(v["bit_identical"] for v in cmp.values()),
        "bit_identical_to_jacobi_replay_on_its_clock": all(v["bit_identical"] for v in same.values()),
    }
    assert not outside(cmp), "fmpy.ssp and the runner's Jacobi disagree:\n" + outside(cmp)
    differ = [c for c, v in same.items() if not v["bit_identical"]]
    assert not differ, f"fmpy.ssp is not the Jacobi sequence on its accumulated clock in {differ}"
    return report


def psd_close_db(x, y, fs, nperseg=8192, band=(0.5, 20.0)):
    """max |10 log10(P_x / P_y)| over the band: Welch, Hann, 50 % overlap, constant detrend.

    8192-point segments (1.64 s at 5 kHz) because the records here are 4 s,
    shorter than the 32768-point segment of docs/metrics.md.
    """
    f, px = scipy.signal.welch(x, fs=fs, window="hann", nperseg=nperseg, noverlap=nperseg // 2, detrend="constant")
    _, py = scipy.signal.welch(y, fs=fs, window="hann", nperseg=nperseg, noverlap=nperseg // 2, detrend="constant")
    m = (f >= band[0]) & (f <= band[1])
    return float(np.max(np.abs(10 * np.log10(px[m] / py[m]))))
