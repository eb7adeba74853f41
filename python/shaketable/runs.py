"""One closed-loop run of a sweep, and the functions the workers execute.

A `Run` is a point of the sweep: preset, specimen (natural frequency, mass
ratio, damping ratio; or none: the bare table), compensator (none, or one of
DobController's `compensator` items switched on) and the signal (built-in
docs/test-signal.md reference: duration and seed). Its `key` names it in the
results file.

The worker functions take the FMUs as `FmuBlob`s (bytes), never as paths, and
return small picklable results: a flat dict of metrics per run (a row of the
results table); the bare run also returns its acceleration and PSD, the "vs
bare" reference of every run with the same preset, signal and compensator.
"""

import hashlib
import os
import socket
import time
from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from . import cosim, native, spectra
from .fmus import local_path
from .presets import M_T, PRESETS, specimen_parameters

# Version of the row layout below. 2: the `compensator` column, and each run's
# "vs bare" reference is the bare table under the same compensator (1: DOB off).
SCHEMA = 2

# The sweep's compensator settings. "none" is the controller with dob_enabled =
# false (its `compensator` left at the default); the others are that item of
# DobController's `compensator` with dob_enabled = true.
COMPENSATORS = ("none", "dob", "dob_corrected", "load_cell")

# Columns that are a run's result (the same for the same binaries and inputs).
METRIC_COLUMNS = [
    "finite",
    "vs_bare_max_abs_dev_db", "vs_bare_max_dev_db", "vs_bare_max_dev_freq_hz", "vs_bare_rms_dev_db",
    "vs_ref_max_abs_dev_db", "vs_ref_max_dev_db", "vs_ref_max_dev_freq_hz", "vs_ref_rms_dev_db",
    "nrmse_vs_ref", "nrmse_vs_bare",
    "rms_table_acceleration", "max_abs_table_acceleration", "max_abs_valve_command",
    "max_abs_piston_displacement", "max_abs_specimen_force", "reference_sha256", "acceleration_sha256",
]


@dataclass(frozen=True)
class Run:
    preset: str = "tuned"
    f_hz: Optional[float] = None  # specimen natural frequency (fixed base); None: bare table
    mass_ratio: Optional[float] = None  # M_b / M_t
    zeta: Optional[float] = None  # specimen damping ratio
    dob: Optional[bool] = None  # dob_enabled; None: from compensator (False if neither is given)
    duration_s: float = 40.0  # reference_duration (docs/test-signal.md)
    seed: int = 1  # reference_seed
    # "module:function" making a Python specimen (shaketable.specimens) from the run's
    # (mass, stiffness, damping); the plant then runs it with specimen_model = external.
    # Workers import the module, so it must be importable there (not __main__).
    specimen_factory: Optional[str] = None
    # One of COMPENSATORS; None: "dob" if dob else "none". Given with dob, the two must agree.
    compensator: Optional[str] = None

    def __post_init__(self):
        c = self.compensator
        if c is not None and c not in COMPENSATORS:
            raise ValueError(f"Run: unknown compensator {c!r} (known: {', '.join(COMPENSATORS)})")
        if c is None:
            c = "dob" if self.dob else "none"
        elif self.dob is not None and bool(self.dob) != (c != "none"):
            raise ValueError(f"Run: compensator {c!r} contradicts dob={self.dob!r} "
                             f"(compensator 'none' is dob=False, every other one dob=True)")
        object.__setattr__(self, "compensator", c)
        object.__setattr__(self, "dob", c != "none")
        if self.specimen_factory is not None:
            if self.f_hz is None:
                raise ValueError(f"Run: specimen_factory {self.specimen_factory!r} needs f_hz, mass_ratio and zeta")
            mod, _, fn = str(self.specimen_factory).partition(":")
            if not mod or not fn:
                raise ValueError(f"Run: specimen_factory {self.specimen_factory!r} is not 'module:function'")
        if self.preset not in PRESETS:
            raise ValueError(f"unknown preset {self.preset!r} (known: {', '.join(PRESETS)})")
        if self.duration_s * spectra.FS < spectra.NPERSEG:
            raise ValueError(
                f"duration {self.duration_s} s is shorter than one {spectra.NPERSEG}-point Welch "
                f"segment ({spectra.NPERSEG / spectra.FS:.2f} s)")

    @property
    def bare(self):
        return self.f_hz is None

    @property
    def signal_key(self):
        """Preset and signal: the runs that share one bare reference."""
        return f"{self.preset}/T{self.duration_s:g}/seed{self.seed}"

    @property
    def key(self):
        # none and dob keep the names they had before the compensator axis.
        d = {"none": "nodob", "dob": "dob"}.get(self.compensator, self.compensator)
        if self.bare:
            return f"{self.signal_key}/bare/{d}"
        py = f"/py:{self.specimen_factory}" if self.specimen_factory else ""
        return f"{self.signal_key}/f{self.f_hz:.6g}/mr{self.mass_ratio:.6g}/z{self.zeta:.6g}{py}/{d}"

    def bare_run(self):
        """The bare table under the same preset, signal and compensator: the
        "vs bare" reference, so that a metric shows what the specimen does to the
        table under that controller, not the compensator's effect on the bare table."""
        return Run(self.preset, None, None, None, None, self.duration_s, self.seed, compensator=self.compensator)

    def specimen(self, m_t=M_T):
        if self.bare:
            return (None, None, None)
        return specimen_parameters(self.f_hz, self.mass_ratio, self.zeta, m_t)

    def plant_start(self, m_t=M_T):
        if self.bare:
            return {"specimen_model": "none"}
        if self.specimen_factory:
            return {"specimen_model": "external"}
        m_b, k_b, c_b = self.specimen(m_t)
        return {"specimen_model": "linear", "M_b": m_b, "K_b": k_b, "C_b": c_b}

    def python_specimen(self, m_t=M_T):
        """The Python specimen of specimen_factory (imported here), or None."""
        if not self.specimen_factory:
            return None
        import importlib

        mod, _, fn = self.specimen_factory.partition(":")
        factory = getattr(importlib.import_module(mod), fn)
        m_b, k_b, c_b = self.specimen(m_t)
        return factory(mass=m_b, stiffness=k_b, damping=c_b)

    def ctrl_start(self):
        d = dict(PRESETS[self.preset])
        if self.compensator != "none":
            d["compensator"] = self.compensator
        d.update({
            "dob_enabled": self.compensator != "none",
            "reference_source": "builtin",
            "reference_duration": float(self.duration_s),
            "reference_seed": int(self.seed),
        })
        return d

    def as_dict(self):
        return asdict(self)


# The reference's PSD by the reference's sha256: every run of a signal in a
# worker has the same reference, so its Welch PSD is computed once.
_REFERENCE_PSD = {}


def _reference_psd(r, sha):
    got = _REFERENCE_PSD.get(sha)
    if got is None:
        if len(_REFERENCE_PSD) >= 8:  # a sweep has a few signals; stay bounded if it has many
            _REFERENCE_PSD.clear()
        got = _REFERENCE_PSD[sha] = spectra.psd(r)
    return got


def _deviation(prefix, f, p, p_ref):
    m = spectra.deviation_metrics_psd(f, p, p_ref)
    return {
        f"{prefix}_max_abs_dev_db": m["max_abs_dev_db"],
        f"{prefix}_max_dev_db": m["max_dev_db_signed"],
        f"{prefix}_max_dev_freq_hz": m["max_dev_freq_hz"],
        f"{prefix}_rms_dev_db": m["rms_dev_db"],
    }


def _nan_metrics():
    return {c: float("nan") for c in METRIC_COLUMNS if c.startswith(("vs_", "nrmse"))}


def which_master(run, master=None):
    """The master that steps `run`: `master` ("native", "python"; None: native
    where the extension imports). A Python specimen is stepped from Python, so
    those runs take the Python loop (and refuse master "native")."""
    if run.specimen_factory:
        if master == "native":
            raise ValueError(f"master 'native' cannot step the Python specimen {run.specimen_factory!r}; "
                             f"use master 'python' (or leave it unset)")
        return native.choose("python" if master is None else master)
    return native.choose(master)


# The columns a run's row is made of.
USED = ["table_acceleration", "acceleration_reference_used", "valve_command", "piston_displacement", "specimen_force"]


def _simulate(plant, ctrl, run, m_t, master=None):
    """Run the closed loop (Gauss-Seidel, h = Ts) for the record of the signal."""
    n = int(round(run.duration_s / cosim.H))
    used = which_master(run, master)
    if used == "native":
        out = native.run_closed_loop(local_path(plant), local_path(ctrl), run.plant_start(m_t), run.ctrl_start(), n,
                                     record=USED)
    else:
        out = cosim.run_closed_loop(local_path(plant), local_path(ctrl), run.plant_start(m_t), run.ctrl_start(), n,
                                    specimen=run.python_specimen(m_t))
    a = out["table_acceleration"]
    r = out["acceleration_reference_used"]
    finite = bool(np.all(np.isfinite(a)) and np.all(np.isfinite(out["valve_command"])))
    m_b, k_b, c_b = run.specimen(m_t)
    row = {
        "schema": SCHEMA,
        "key": run.key,
        "kind": "bare" if run.bare else "specimen",
        **run.as_dict(),
        "M_t": float(m_t), "M_b": m_b, "K_b": k_b, "C_b": c_b,
        "bare_key": run.bare_run().key,
        "finite": finite,
        "rms_table_acceleration": float(np.sqrt(np.mean(a * a))),
        "max_abs_table_acceleration": float(np.max(np.abs(a))),
        "max_abs_valve_command": float(np.max(np.abs(out["valve_command"]))),
        "max_abs_piston_displacement": float(np.max(np.abs(out["piston_displacement"]))),
        "max_abs_specimen_force": float(np.max(np.abs(out["specimen_force"]))),
        "reference_sha256": hashlib.sha256(np.ascontiguousarray(r).tobytes()).hexdigest(),
        "acceleration_sha256": hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest(),
        "warnings": out["warnings"][:2000],
        "n_steps": n,
        "loop_s": out["wall_s"],
        "us_per_step": 1e6 * out["wall_s"] / n,
        "master": used,
        "plant_sha256": plant.sha256,
        "controller_sha256": ctrl.sha256,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "error": "",
    }
    return a, r, row


def _error_row(run, plant, ctrl, m_t, exc, t0, c0):
    m_b, k_b, c_b = run.specimen(m_t)
    row = {
        "schema": SCHEMA, "key": run.key, "kind": "bare" if run.bare else "specimen", **run.as_dict(),
        "M_t": float(m_t), "M_b": m_b, "K_b": k_b, "C_b": c_b, "bare_key": run.bare_run().key,
        "finite": False, **_nan_metrics(),
        "plant_sha256": plant.sha256, "controller_sha256": ctrl.sha256,
        "host": socket.gethostname(), "pid": os.getpid(),
        "error": f"{type(exc).__name__}: {exc}"[:2000],
    }
    row["task_s"] = time.perf_counter() - t0
    row["cpu_s"] = time.thread_time() - c0
    row["finished_at"] = time.time()
    return row


def run_bare(plant, ctrl, run, m_t=M_T, master=None):
    """The bare table: its row, and its acceleration and PSD for the runs that
    use it as their "vs bare" reference. `master`: as for `which_master`."""
    t0, c0 = time.perf_counter(), time.thread_time()
    try:
        a, r, row = _simulate(plant, ctrl, run, m_t, master)
        if not row["finite"]:
            raise FloatingPointError("the bare table's response is not finite")
        f, p = spectra.psd(a)
        _, p_ref = _reference_psd(r, row["reference_sha256"])
        row.update(_deviation("vs_bare", f, p, p))  # zero by definition
        row.update(_deviation("vs_ref", f, p, p_ref))
        row["nrmse_vs_ref"] = spectra.nrmse(a, r)
        row["nrmse_vs_bare"] = 0.0
        row["task_s"] = time.perf_counter() - t0
        row["cpu_s"] = time.thread_time() - c0
        row["finished_at"] = time.time()
        return {"row": row, "a": a, "f": f, "psd": p}
    except Exception as exc:  # a failed run is a row, not a dead sweep
        return {"row": _error_row(run, plant, ctrl, m_t, exc, t0, c0), "a": None, "f": None, "psd": None}


def run_specimen(plant, ctrl, run, bare, m_t=M_T, master=None):
    """One specimen run against its bare reference (the result of run_bare)."""
    t0, c0 = time.perf_counter(), time.thread_time()
    try:
        if bare is None or bare.get("a") is None:
            raise RuntimeError(f"the bare reference {run.bare_run().key} failed")
        a, r, row = _simulate(plant, ctrl, run, m_t, master)
        if row["finite"]:
            f, p = spectra.psd(a)
            _, p_ref = _reference_psd(r, row["reference_sha256"])
            if not np.array_equal(f, bare["f"]):
                raise RuntimeError("the bare reference has other PSD bins")
            row.update(_deviation("vs_bare", f, p, bare["psd"]))
            row.update(_deviation("vs_ref", f, p, p_ref))
            row["nrmse_vs_ref"] = spectra.nrmse(a, r)
            row["nrmse_vs_bare"] = spectra.nrmse(a, bare["a"])
        else:
            row.update(_nan_metrics())
        row["task_s"] = time.perf_counter() - t0
        row["cpu_s"] = time.thread_time() - c0
        row["finished_at"] = time.time()
        return row
    except Exception as exc:
        return _error_row(run, plant, ctrl, m_t, exc, t0, c0)


def plant_m_t(plant):
    """The plant FMU's start value of M_t (Table 1), read from its bytes."""
    import io
    import xml.etree.ElementTree as ET
    import zipfile

    with zipfile.ZipFile(io.BytesIO(plant.data)) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    for sv in root.iter("ScalarVariable"):
        if sv.get("name") == "M_t":
            real = sv.find("Real")
            if real is not None and real.get("start") is not None:
                return float(real.get("start"))
    return M_T
