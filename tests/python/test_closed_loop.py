"""The paper's experiment in miniature: ShakingTable.fmu + DobController.fmu
in closed loop under two hand-written masters (Gauss-Seidel, Jacobi).

Every scenario uses the full docs/test-signal.md signal (built-in reference,
40 s at 5 kHz, ramps included): at 3.7 us per communication step (measured on
this 2-core machine with the ctypes fast path of cosim.py; the plain fmpy
methods cost ~12 us) a 42 s run (40 s record + 2 s decay tail) takes
0.8-1.8 s of loop time depending on the machine's load, so the whole matrix
(2 masters x 2 presets x 10 scenarios = 40 runs) takes 25-45 s on 2 worker
processes. A shorter record would not do for the PSD
claims anyway: a 32768-point Welch segment is 6.55 s, and docs/metrics.md
fixes the segment length; 40 s gives 11 segments at 50 % overlap.

Scenarios: bare table; 3.9, 6.6, 13.2 Hz linear specimens (Table 1); the
docs/scenarios.md#the-degrading-specimen degrading specimen (6.55 -> 3.86 Hz between 8 and 32 s) —
each without and with the DOB; presets `tuned` and `paper` (docs/presets.md).

Every number measured is written to target/test-reports/closed_loop_metrics.json.
"""

import json
import math
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
import scipy.signal

import spectra
from closed_loop_runs import PRESETS, run_scenario, scenario_key
from cosim import H, unzip

DURATION = 40.0  # s, docs/test-signal.md
TAIL = 2.0  # s run on after the reference has ended (it is 0 there): decay check
MASTERS = ("gauss-seidel", "jacobi")
SPECIMEN_NAMES = ("bare", "3.9Hz", "6.6Hz", "13.2Hz", "degrading")
# Stability bound on |table_acceleration|: 10 x the reference's peak (20 dB
# of headroom). The stable runs measured peak at 0.95-1.01 x the reference's
# peak (the largest PSD deviation is narrow-band); an unstable loop grows
# exponentially and would pass any bound (or turn inf/NaN) within the 42 s.
# The servo amplifier saturates at 10 V (valve_command_max) and the stroke
# ends at 0.25 m (stroke_max): a valid linear run stays inside both
# (measured: at most 3.4 V and 17.5 mm).
# After the reference ends (t > 40 s) a stable loop's response decays: the
# RMS of the table acceleration over 41-42 s must be below that over 40-41 s
# (the slowest decay is the ringing of the 3.9 Hz specimen, zeta = 0.001,
# measured ~0.93 per second), and the tail must be small against the record
# (measured at most 0.1; bound 0.25).
ACC_BOUND_FACTOR = 10.0
TAIL_FRACTION = 0.25
VALVE_MAX = 10.0
STROKE_MAX = 0.25


def _tasks(plant_fmu, controller_fmu):
    tasks = []
    for master in MASTERS:
        for preset in PRESETS:
            for spec in SPECIMEN_NAMES:
                for dob in (False, True):
                    keep = set()
                    if spec == "bare" and not dob:
                        keep.add("ref")
                    if master == "gauss-seidel" and spec != "bare":
                        keep.add("dob")
                    tasks.append((str(plant_fmu), str(controller_fmu), master, preset, spec, dob, DURATION, TAIL, keep))
    return tasks


def _g_b_sos(omega_a=2 * math.pi * 0.5, omega_b=2 * math.pi * 500.0, fs=1 / H):
    """G_B of eq (19) built independently: six identical sections
    omega_b s / ((s + omega_a)(s + omega_b)), each discretised with Tustin
    (scipy.signal.bilinear, no pre-warping, as docs/model.md#timing-and-discretisation asks)."""
    b, a = scipy.signal.bilinear([omega_b, 0.0], [1.0, omega_a + omega_b, omega_a * omega_b], fs=fs)
    b = np.pad(b, (0, 3 - len(b)))
    return np.tile(np.r_[b / a[0], a / a[0]], (6, 1))


def _gl_n_over_aa_ba(fs=1 / H):
    """G_L N(s)/A_a of eqs (18)-(19) as docs/paper-reading.md reads them, from
    Tables 1-2 (not from the FMU): N(s) = (s^2 + 2 zeta w_sv s + w_sv^2)
    (K_a s + C_al)/(K_sv w_sv^2) + K_pr F_pr, G_L = (w_l/(s + w_l))^3,
    w_l = 2 pi 250; one third-order section, Tustin."""
    k_sv, w, z, k_a, c_al, a_a = 4.01e-4, 3.43e2, 1.42, 1.42e-13, 9.37e-12, 6.18e-3
    g_pr = 4.08e-7 * 0.09
    wl = 2 * math.pi * 250.0
    n = np.polyadd(np.polymul([1.0, 2 * z * w, w * w], [k_a, c_al]) / (k_sv * w * w), [g_pr])
    den = np.polymul([1.0, wl], np.polymul([1.0, wl], [1.0, wl]))
    return scipy.signal.bilinear(n * wl ** 3 / a_a, den, fs=fs)


@pytest.fixture(scope="module")
def closed_loop(plant_fmu, controller_fmu, report_dir):
    # Extract both FMUs in this process; forked workers reuse the directories.
    unzip(plant_fmu)
    unzip(controller_fmu)
    tasks = _tasks(plant_fmu, controller_fmu)
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        results = list(pool.map(run_scenario, tasks))
    wall_total = time.perf_counter() - t0
    runs = {r["key"]: r for r in results}

    ref = runs[scenario_key("gauss-seidel", "tuned", "bare", False)]["ref"]
    f, p_ref = spectra.psd(ref)
    metrics = {}
    for key, r in runs.items():
        bare_off = runs[scenario_key(r["master"], r["preset"], "bare", False)]
        bare_same = runs[scenario_key(r["master"], r["preset"], "bare", r["dob"])]
        m = {
            "master": r["master"], "preset": r["preset"], "specimen": r["specimen"], "dob": r["dob"],
            "duration_s": r["duration_s"], "tail_s": r["tail_s"], "n_steps": r["n_steps"],
            "rms_acc_record": r["rms_acc_record"], "rms_acc_tail_first_half": r["rms_acc_tail_first_half"],
            "rms_acc_tail_second_half": r["rms_acc_tail_second_half"], "max_abs_ref_tail": r["max_abs_ref_tail"],
            "wall_s": r["wall_s"], "us_per_step": 1e6 * r["wall_s"] / r["n_steps"],
            "finite": r["finite"], "max_abs_table_acceleration": r["max_abs_acc"],
            "max_abs_reference": r["max_abs_ref"], "max_abs_valve_command": r["max_abs_valve"],
            "max_abs_piston_displacement": r["max_abs_piston"],
            "reference_sha256": r["ref_sha256"],
        }
        if r["finite"]:
            m["vs_reference"] = spectra.deviation_metrics_psd(f, r["psd"], p_ref)
            m["vs_bare_nodob"] = spectra.deviation_metrics_psd(f, r["psd"], bare_off["psd"])
            m["vs_bare_same_dob"] = spectra.deviation_metrics_psd(f, r["psd"], bare_same["psd"])
            m["nrmse_vs_reference"] = spectra.nrmse(r["a"], ref)
            m["nrmse_vs_bare_nodob"] = spectra.nrmse(r["a"], bare_off["a"])
            m["nrmse_vs_bare_same_dob"] = spectra.nrmse(r["a"], bare_same["a"])
            if r["master"] == "jacobi":
                gs = runs[scenario_key("gauss-seidel", r["preset"], r["specimen"], r["dob"])]
                m["vs_gauss_seidel"] = spectra.deviation_metrics_psd(f, r["psd"], gs["psd"])
                m["nrmse_vs_gauss_seidel"] = spectra.nrmse(r["a"], gs["a"])
        metrics[key] = m

    # The DOB estimate against G_B applied to the true reaction force
    # (Gauss-Seidel, where the controller's sample k uses the plant outputs at
    # t_k, the same instant as specimen_force[k]: same index, no shift).
    sos = _g_b_sos()
    estimate = {}
    for key, r in runs.items():
        if "disturbance_estimate" not in r:
            continue
        gbd = scipy.signal.sosfilt(sos, r["specimen_force"])
        err = r["disturbance_estimate"] - gbd
        rms_gbd = float(np.sqrt(np.mean(gbd ** 2)))
        e = {"rms_GB_D_N": rms_gbd, "rms_error_N": float(np.sqrt(np.mean(err ** 2)))}
        e["relative_rms_error"] = e["rms_error_N"] / rms_gbd
        # Diagnostics: the same with a one-sample shift either way (a timing
        # slip would show as a much smaller error at a shift of +-1).
        for shift in (-1, 1):
            if shift > 0:
                d = r["disturbance_estimate"][shift:] - gbd[:-shift]
            else:
                d = r["disturbance_estimate"][:shift] - gbd[-shift:]
            e[f"relative_rms_error_shift_{shift:+d}"] = float(np.sqrt(np.mean(d ** 2))) / rms_gbd
        if r["dob"]:
            b, a = _gl_n_over_aa_ba()
            y = scipy.signal.lfilter(b, a, r["disturbance_estimate"])
            e["dob_command_vs_GL_N_over_Aa_of_estimate_rel"] = float(
                np.max(np.abs(y - r["dob_command"])) / np.max(np.abs(r["dob_command"])))
        estimate[key] = e
        metrics[key]["dob_estimate"] = e

    report = {
        "description": "Closed-loop runs of ShakingTable.fmu + DobController.fmu (tests/python/test_closed_loop.py)",
        "signal": "built-in reference, docs/test-signal.md defaults (seed 1, 1.0 m/s2 RMS, 40 s, 2 s ramps)",
        "welch": {"fs": spectra.FS, "window": "hann", "nperseg": spectra.NPERSEG,
                  "noverlap": spectra.NOVERLAP, "detrend": "constant", "band_hz": list(spectra.BAND)},
        "deviation": "10 log10(P_table / P_ref) over 0.5-20 Hz; vs_reference: P_ref = PSD(acceleration_reference_used); "
                     "vs_bare_nodob: bare table, same master and preset, DOB off; vs_bare_same_dob: bare table with the same dob_enabled",
        "acceleration": "table_acceleration (true; the sensor equals it by default)",
        "step_h_s": H,
        "total_wall_s_two_workers": wall_total,
        "scenarios": metrics,
    }
    path = report_dir / "closed_loop_metrics.json"
    path.write_text(json.dumps(report, indent=2))
    _print_table(metrics)
    return {"runs": runs, "metrics": metrics, "estimate": estimate, "wall_total": wall_total, "path": path}


def _print_table(metrics):
    print("\nscenario                                  maxdev vs bare [dB @ Hz]  RMSdev  vs ref max [dB @ Hz]  NRMSE ref  NRMSE bare  wall [s]")
    for key, m in metrics.items():
        if "vs_reference" not in m:
            print(f"{key:42s} NOT FINITE")
            continue
        vb, vr = m["vs_bare_nodob"], m["vs_reference"]
        print(f"{key:42s} {vb['max_dev_db_signed']:+7.2f} @ {vb['max_dev_freq_hz']:6.2f}  {vb['rms_dev_db']:6.2f}   "
              f"{vr['max_dev_db_signed']:+7.2f} @ {vr['max_dev_freq_hz']:6.2f}   {m['nrmse_vs_reference']:8.4f}  "
              f"{m['nrmse_vs_bare_nodob']:9.4f}  {m['wall_s']:7.2f}")


def test_all_scenarios_ran(closed_loop):
    assert len(closed_loop["runs"]) == len(MASTERS) * len(PRESETS) * len(SPECIMEN_NAMES) * 2
    assert closed_loop["path"].is_file()
    # Every run saw the same reference (same seed and parameters).
    shas = {m["reference_sha256"] for m in closed_loop["metrics"].values()}
    assert len(shas) == 1
    print(f"total closed-loop wall time on 2 workers: {closed_loop['wall_total']:.1f} s")


def test_every_run_stable(closed_loop):
    bad = []
    for key, m in closed_loop["metrics"].items():
        bound = ACC_BOUND_FACTOR * m["max_abs_reference"]
        t1, t2 = m["rms_acc_tail_first_half"], m["rms_acc_tail_second_half"]
        if not (m["finite"] and m["max_abs_table_acceleration"] < bound
                and m["max_abs_valve_command"] < VALVE_MAX and m["max_abs_piston_displacement"] < STROKE_MAX
                and m["max_abs_ref_tail"] == 0.0 and t2 < t1 < TAIL_FRACTION * m["rms_acc_record"]):
            bad.append(f"{key}: finite={m['finite']} max|a|={m['max_abs_table_acceleration']:.3g} (bound {bound:.3g}) "
                       f"max|V_e|={m['max_abs_valve_command']:.3g} V max|Y_p|={m['max_abs_piston_displacement']:.3g} m "
                       f"tail RMS {t1:.3g} -> {t2:.3g} m/s2 (record {m['rms_acc_record']:.3g})")
    assert not bad, "unstable or out-of-range runs:\n" + "\n".join(bad)


def test_jacobi_close_to_gauss_seidel(closed_loop):
    # docs/model.md#timing-and-discretisation: the Jacobi master's one-sample delay (0.2 ms, 1.4 deg
    # of phase at 20 Hz) "hardly matters". Asserted as: the Jacobi PSD is
    # within the brief's 1 dB tracking tolerance of the Gauss-Seidel one over
    # 0.5-20 Hz, in every scenario.
    worst = []
    for key, m in closed_loop["metrics"].items():
        if m["master"] == "jacobi":
            worst.append((m["vs_gauss_seidel"]["max_abs_dev_db"], key, m["nrmse_vs_gauss_seidel"]))
    worst.sort(reverse=True)
    print("largest Jacobi vs Gauss-Seidel PSD deviations:",
          ", ".join(f"{k}: {d:.3f} dB (NRMSE {e:.4f})" for d, k, e in worst[:3]))
    assert worst[0][0] <= 1.0, worst[0]


@pytest.mark.parametrize("master", MASTERS)
def test_bare_table_tuned_tracks_reference(closed_loop, master):
    # docs/presets.md: the `tuned` preset reproduces the reference PSD out to
    # 20 Hz; brief: within +-1 dB over 0.5-20 Hz.
    m = closed_loop["metrics"][scenario_key(master, "tuned", "bare", False)]["vs_reference"]
    print(f"{master} tuned bare vs reference: max |dev| {m['max_abs_dev_db']:.3f} dB at {m['max_dev_freq_hz']:.2f} Hz, "
          f"RMS {m['rms_dev_db']:.3f} dB")
    assert m["max_abs_dev_db"] <= 1.0


@pytest.mark.parametrize("master", MASTERS)
def test_bare_table_paper_preset_as_spec_says(closed_loop, master):
    # docs/presets.md: with the paper's gains the bare table is "about -5 dB
    # at 20 Hz" (read as -5 +- 1 dB), and the compensator's high-pass (1.13 Hz,
    # damping ratio 0.17, resonant peak 1/(2 zeta sqrt(1 - zeta^2)) = +9.5 dB)
    # distorts everything below 2 Hz (asserted: a deviation above +6 dB there).
    r = closed_loop["runs"][scenario_key(master, "paper", "bare", False)]
    ref = closed_loop["runs"][scenario_key("gauss-seidel", "tuned", "bare", False)]["ref"]
    f, p_ref = spectra.psd(ref)
    dev = 10 * np.log10(r["psd"] / p_ref)
    i20 = int(np.argmin(np.abs(f - 20.0)))
    low = (f >= 0.5) & (f < 2.0)
    print(f"{master} paper bare: {dev[i20]:+.2f} dB at {f[i20]:.2f} Hz; max below 2 Hz {dev[low].max():+.2f} dB "
          f"at {f[low][np.argmax(dev[low])]:.2f} Hz")
    assert -6.0 <= dev[i20] <= -4.0
    assert dev[low].max() > 6.0


@pytest.mark.parametrize("preset", list(PRESETS))
@pytest.mark.parametrize("master", MASTERS)
@pytest.mark.parametrize("specimen", ["3.9Hz", "6.6Hz"])
def test_dob_reduces_specimen_deviation(closed_loop, master, preset, specimen):
    # The paper's claim (Figs 7-8): with the DOB the table's PSD comes back to
    # the bare table's. Measured as max |deviation from the bare table's PSD|
    # over 0.5-20 Hz, same signal, same master and preset. The bare table is
    # taken without the DOB (the paper's conventional baseline) and, as a
    # second check, with the same dob_enabled as the specimen run.
    met = closed_loop["metrics"]
    off = met[scenario_key(master, preset, specimen, False)]
    on = met[scenario_key(master, preset, specimen, True)]
    for ref in ("vs_bare_nodob", "vs_bare_same_dob"):
        d_off, d_on = off[ref]["max_abs_dev_db"], on[ref]["max_abs_dev_db"]
        print(f"{master}/{preset}/{specimen} {ref}: without DOB {d_off:.2f} dB @ {off[ref]['max_dev_freq_hz']:.2f} Hz, "
              f"with DOB {d_on:.2f} dB @ {on[ref]['max_dev_freq_hz']:.2f} Hz")
        assert d_on < d_off, f"{ref}: the DOB does not reduce the deviation ({d_on:.2f} vs {d_off:.2f} dB)"


def test_13_2hz_and_degrading_reported_only(closed_loop):
    # Reported, not asserted (beyond stability, test_every_run_stable).
    met = closed_loop["metrics"]
    for master in MASTERS:
        for preset in PRESETS:
            for spec in ("13.2Hz", "degrading"):
                d = [met[scenario_key(master, preset, spec, dob)]["vs_bare_nodob"]["max_abs_dev_db"] for dob in (False, True)]
                print(f"{master}/{preset}/{spec}: max |dev vs bare| without DOB {d[0]:.2f} dB, with DOB {d[1]:.2f} dB")


def test_dob_command_is_gl_n_over_aa_of_estimate(closed_loop):
    # The compensation path, eqs (18)-(19) with the + sign of docs/paper-reading.md#dob-sign: dob_command =
    # G_L N(s)/A_a applied to disturbance_estimate. Built independently in
    # Python (Tustin of the third-order section): same discretisation, so only
    # rounding separates them (measured ~2e-12 of the peak); bound 1e-9.
    worst = {k: e["dob_command_vs_GL_N_over_Aa_of_estimate_rel"]
             for k, e in closed_loop["estimate"].items() if "dob_command_vs_GL_N_over_Aa_of_estimate_rel" in e}
    assert worst
    print("max |dob_command - G_L N/A_a (estimate)| / peak:", {k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst.values()) < 1e-9


def test_dob_estimate_matches_gb_of_true_force(closed_loop):
    # disturbance_estimate = G_B D_hat (eq 17, 19). With the 6.6 Hz specimen in
    # closed loop (Gauss-Seidel, tuned, DOB on) it must equal G_B applied to
    # the plant's true specimen_force D within 1 % RMS of G_B D. D_hat - D =
    # M_a (Y_p'' - Y_t'') + C_af (Y_p' - Y_t'): the coupling deflection that
    # eq (17) neglects; the brief's 1 % is the target, not loosened here.
    est = closed_loop["estimate"]
    for key, e in est.items():
        print(f"{key}: rms(G_B D) = {e['rms_GB_D_N']:.1f} N, relative RMS error {100 * e['relative_rms_error']:.3f} % "
              f"(shift -1: {100 * e['relative_rms_error_shift_-1']:.2f} %, +1: {100 * e['relative_rms_error_shift_+1']:.2f} %)")
    e = est[scenario_key("gauss-seidel", "tuned", "6.6Hz", True)]
    assert e["relative_rms_error"] < 0.01, (
        f"G_B D_hat differs from G_B D by {100 * e['relative_rms_error']:.2f} % RMS (limit 1 %)"
    )
    # Timing: the alignment sample k <-> sample k must be the best one; a
    # one-sample slip in the controller's feedthrough would make a shifted
    # comparison win. (Measured: ~0.15 % aligned vs ~0.8 % shifted.)
    assert e["relative_rms_error"] < 0.5 * min(e["relative_rms_error_shift_-1"], e["relative_rms_error_shift_+1"])
