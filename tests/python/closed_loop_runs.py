"""Scenario definitions and the worker of the closed-loop tests.

Kept out of the test module so that ProcessPoolExecutor workers can import it.
"""

import hashlib
import os

import numpy as np

import spectra
from cosim import H, run_closed_loop

# docs/presets.md (one definition, in the package).
from shaketable.presets import PRESETS  # noqa: E402
# Table 1 with docs/paper-reading.md#k_b reading of K_b2, K_b3: (M_b, K_b, C_b).
SPECIMENS = {
    "bare": None,
    "3.9Hz": (590.0, 3.47e5, 28.61),
    "6.6Hz": (590.0, 1.00e6, 48.71),
    "13.2Hz": (590.0, 4.06e6, 97.86),
}


def scenario_key(master, preset, specimen, dob):
    return f"{master}/{preset}/{specimen}/{'dob' if dob else 'nodob'}"


# docs/scenarios.md#the-degrading-specimen: resonance drifting from 6.55 to 3.86 Hz between 8 and 32 s
# (K_b from K_b2 to K_b1; the FMU makes f_n, not K_b, linear in time).
DEGRADING = {"specimen_model": "degrading", "M_b": 590.0, "K_b": 1.00e6, "C_b": 48.71,
             "K_b_end": 3.47e5, "degrading_t_start": 8.0, "degrading_t_end": 32.0}


def plant_start(specimen):
    if specimen == "degrading":
        return dict(DEGRADING)
    s = SPECIMENS[specimen]
    if s is None:
        return {"specimen_model": "none"}
    m_b, k_b, c_b = s
    return {"specimen_model": "linear", "M_b": m_b, "K_b": k_b, "C_b": c_b}


def ctrl_start(preset, dob, duration):
    d = dict(PRESETS[preset])
    d.update({"dob_enabled": bool(dob), "reference_source": "builtin", "reference_duration": float(duration)})
    return d


def run_scenario(args):
    """One closed-loop run; returns what the tests need (small, picklable)."""
    plant_path, ctrl_path, master, preset, specimen, dob, duration, tail, keep = args
    n_rec = int(round(duration / H))
    n_tail = int(round(tail / H))
    n = n_rec + n_tail
    out = run_closed_loop(plant_path, ctrl_path, plant_start(specimen), ctrl_start(preset, dob, duration), n, master)
    a_all = out["table_acceleration"]
    # The record (docs/metrics.md metrics) is the reference's duration; the
    # tail after it (reference 0) is only for the decay check.
    a = a_all[:n_rec]
    r = out["acceleration_reference_used"][:n_rec]
    half = n_tail // 2
    rms = lambda x: float(np.sqrt(np.mean(x ** 2)))
    res = {
        "key": scenario_key(master, preset, specimen, dob),
        "master": master, "preset": preset, "specimen": specimen, "dob": bool(dob),
        "duration_s": duration, "tail_s": tail, "n_steps": n,
        "rms_acc_record": rms(a),
        "rms_acc_tail_first_half": rms(a_all[n_rec:n_rec + half]) if half else None,
        "rms_acc_tail_second_half": rms(a_all[n_rec + half:]) if half else None,
        "max_abs_ref_tail": float(np.max(np.abs(out["acceleration_reference_used"][n_rec:]))) if n_tail else None, "wall_s": out["wall_s"], "pid": os.getpid(),
        "finite": bool(np.all(np.isfinite(a_all)) and np.all(np.isfinite(out["valve_command"]))),
        "max_abs_acc": float(np.max(np.abs(a_all))),
        "max_abs_ref": float(np.max(np.abs(r))),
        "max_abs_valve": float(np.max(np.abs(out["valve_command"]))),
        "max_abs_piston": float(np.max(np.abs(out["piston_displacement"]))),
        "ref_sha256": hashlib.sha256(r.tobytes()).hexdigest(),
        "warnings": out["warnings"],
        "a": a,
    }
    if n >= spectra.NPERSEG:
        res["psd_f"], res["psd"] = spectra.psd(a)
    if "ref" in keep:
        res["ref"] = r
    if "dob" in keep:
        res["disturbance_estimate"] = out["disturbance_estimate"]
        res["specimen_force"] = out["specimen_force"]
        res["dob_command"] = out["dob_command"]
    return res
