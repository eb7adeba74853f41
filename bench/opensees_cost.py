#!/usr/bin/env python3
"""Cost per 0.2 ms step of the OpenSees example specimens against Specimen.fmu's.

For each example (shaketable.specimens.examples) the closed loop (ShakingTable.fmu
external + DobController.fmu, Gauss-Seidel, DOB on, `tuned`, the built-in signal
of --duration s) runs with the OpenSees specimen, and with Specimen.fmu holding
the same storeys where it can (linear SDOF, Bouc-Wen SDOF, two-storey frame; the
fibre column has no FMU twin: its row compares with the linear SDOF's FMU run).
Reported per step, median of --repeat runs:

  loop_us       the whole closed-loop step (plant + controller + specimen + master)
  specimen_us   the specimen alone, replaying the table motion recorded in the
                closed loop (set_motion / set_acceleration / step, or the FMU's
                fmi2SetReal / fmi2GetReal / fmi2DoStep through ctypes); for
                OpenSees also with anchor=False (no re-anchoring)

and, from cProfile of the OpenSees specimen alone, the time per step inside
each OpenSees call (analyze; domainChange, nodeDisp/nodeVel and
setNodeDisp/setNodeVel: the re-anchoring; updateParameter: the excitation;
reactions, nodeReaction: the base force) and in the rest (Python).

    .venv/bin/python bench/opensees_cost.py [--duration 4] [--repeat 3]

Writes target/bench/opensees_cost.json.
"""

import argparse
import cProfile
import ctypes
import json
import pathlib
import pstats
import re
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from shaketable import cosim  # noqa: E402
from shaketable.presets import PRESETS  # noqa: E402
from shaketable.specimens import examples as ex  # noqa: E402

EXTERNAL = {"specimen_model": "external"}


def fmu_start(example):
    """Specimen.fmu's parameters for the example's storeys (None: no FMU twin)."""
    one = {"storeys": 1, "storey_model": "linear", "m_1": ex.M, "k_1": ex.K, "c_1": ex.C}
    if example == "linear":
        return one
    if example == "bouc-wen":
        bw = ex.BOUC_WEN
        return {**one, "storey_model": "bouc_wen", "yield_drift_1": bw["yield_drift"], "bouc_wen_alpha": bw["alpha"],
                "bouc_wen_beta": bw["beta"], "bouc_wen_gamma": bw["gamma"], "bouc_wen_n": bw["n"]}
    if example == "two-storey":
        tw, d = ex.TWO_STOREY, {"storeys": 2, "storey_model": "linear"}
        for i in (1, 2):
            d.update({f"m_{i}": tw["masses"][i - 1], f"k_{i}": tw["stiffnesses"][i - 1], f"c_{i}": tw["dampings"][i - 1]})
        return d
    return None


def replay_python(spec, out):
    """The specimen alone on the recorded table motion: seconds per step."""
    d, v, a, t = out["table_displacement"], out["table_velocity"], out["table_acceleration"], out["t"]
    spec.initialize(0.0, float(t[-1]) + cosim.H)
    try:
        t0 = time.perf_counter()
        for n in range(len(t)):
            spec.set_motion(float(d[n]), float(v[n]))
            spec.outputs()
            spec.set_acceleration(float(a[n]))
            spec.step(float(t[n]), cosim.H)
        return (time.perf_counter() - t0) / len(t)
    finally:
        spec.free()


def replay_fmu(path, start, out):
    """Specimen.fmu alone on the recorded table motion (the master's calls): seconds per step."""
    s = cosim.Slave(path, "specimen")
    try:
        s.initialize(start, 0.0, float(out["t"][-1]) + cosim.H)
        import numpy as np

        motion = np.ascontiguousarray(np.stack([out["table_displacement"], out["table_velocity"],
                                                out["table_acceleration"]], axis=1))
        force = np.zeros(1)
        vpos, vacc, vout = s.vr_array(["table_displacement", "table_velocity"]), s.vr_array(
            ["table_acceleration"]), s.vr_array(["base_force"])
        get, set_, step = s.raw("fmi2GetReal", cosim._GETSET), s.raw("fmi2SetReal", cosim._GETSET), s.raw(
            "fmi2DoStep", cosim._DOSTEP)
        sc = cosim._addr(s.fmu.component)
        pa, aa, oa, fa = ctypes.addressof(vpos), ctypes.addressof(vacc), ctypes.addressof(vout), force.ctypes.data
        base, t = motion.ctypes.data, out["t"]
        t0 = time.perf_counter()
        for n in range(len(t)):
            row = base + 24 * n
            st = set_(sc, pa, 2, row) | get(sc, oa, 1, fa) | set_(sc, aa, 1, row + 16) | step(sc, float(t[n]), cosim.H, 1)
            if st > 1:
                raise RuntimeError(f"Specimen.fmu failed at step {n}: {s.log.text(2)}")
        return (time.perf_counter() - t0) / len(t)
    finally:
        s.free()


# The OpenSees calls a step makes (remove / timeSeries / pattern only with excitation="recreate";
# nodeVel, setNodeDisp, setNodeVel, domainChange: the re-anchoring).
PROFILED = ["analyze", "domainChange", "updateParameter", "reactions", "nodeReaction", "nodeDisp", "nodeVel",
            "setNodeDisp", "setNodeVel", "remove", "timeSeries", "pattern"]


def profile(example, out, specimen_us):
    """Where the specimen's time goes: cProfile of the specimen alone on the recorded
    motion. The time inside each OpenSees call (a C function: cProfile's tottime is
    its own) per step; the rest of the unprofiled time per step is Python (the
    specimen's methods and the replay loop)."""
    prof = cProfile.Profile()
    prof.enable()
    replay_python(ex.EXAMPLES[example](), out)
    prof.disable()
    n = len(out["t"])
    us = {}
    for (file, _, name), v in pstats.Stats(prof).stats.items():
        m = re.search(r"[ .]([A-Za-z_]+)>$", name) if file == "~" else None  # C functions: <built-in ...>
        if m and m.group(1) in PROFILED:
            us[m.group(1)] = us.get(m.group(1), 0.0) + 1e6 * v[2] / n
    us = dict(sorted(((k, v) for k, v in us.items() if v >= 0.05), key=lambda kv: -kv[1]))
    us["Python (the rest)"] = max(0.0, specimen_us - sum(us.values()))
    return us


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=4.0)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    fmu = ROOT / "target" / "fmu"
    plant, ctrl, spec_fmu = fmu / "ShakingTable.fmu", fmu / "DobController.fmu", fmu / "Specimen.fmu"
    ctrl_start = {**PRESETS["tuned"], "dob_enabled": True, "reference_source": "builtin",
                  "reference_duration": a.duration, "reference_ramp": min(1.0, a.duration / 4)}
    n = int(round(a.duration / cosim.H))
    result = {"duration_s": a.duration, "steps": n, "repeat": a.repeat, "examples": {}}
    for example in ex.EXAMPLES:
        start = fmu_start(example) or fmu_start("linear")
        loop_os, loop_fmu, alone_os, alone_fmu, alone_free = [], [], [], [], []
        for _ in range(a.repeat):
            out = cosim.run_closed_loop(plant, ctrl, EXTERNAL, ctrl_start, n, specimen=ex.EXAMPLES[example]())
            loop_os.append(out["wall_s"] / n)
            alone_os.append(replay_python(ex.EXAMPLES[example](), out))
            free = ex.EXAMPLES[example]()
            free.anchor = False
            alone_free.append(replay_python(free, out))
            f = cosim.run_closed_loop(plant, ctrl, EXTERNAL, ctrl_start, n, specimen_path=spec_fmu,
                                      specimen_start=start)
            loop_fmu.append(f["wall_s"] / n)
            alone_fmu.append(replay_fmu(spec_fmu, start, out))
        us = lambda xs: 1e6 * statistics.median(xs)
        r = {"fmu_twin": fmu_start(example) is not None, "opensees_loop_us": us(loop_os),
             "fmu_loop_us": us(loop_fmu), "opensees_specimen_us": us(alone_os), "fmu_specimen_us": us(alone_fmu),
             "opensees_specimen_no_anchor_us": us(alone_free),
             }
        r["specimen_us_by_call"] = profile(example, out, r["opensees_specimen_us"])
        r["specimen_ratio"] = r["opensees_specimen_us"] / r["fmu_specimen_us"]
        result["examples"][example] = r
        print(f"{example:13s} loop {r['opensees_loop_us']:7.1f} us (Specimen.fmu {r['fmu_loop_us']:5.2f} us); "
              f"specimen alone {r['opensees_specimen_us']:7.1f} us (Specimen.fmu {r['fmu_specimen_us']:5.3f} us; "
              f"without anchoring {r['opensees_specimen_no_anchor_us']:.1f} us)")
        print("   specimen: " + ", ".join(f"{k} {v:.1f} us" for k, v in r["specimen_us_by_call"].items()))
    out = ROOT / "target" / "bench" / "opensees_cost.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {out}")


if __name__ == "__main__":
    main()
