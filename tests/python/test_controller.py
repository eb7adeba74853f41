"""DobController.fmu through fmpy: validation, the built-in reference of
docs/test-signal.md, refusal of bad parameters, the tunable dob_enabled."""

import math

import numpy as np
import pytest
import scipy.signal
import scipy.stats
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from fmpy.validation import validate_fmu

import spectra
from contract import check_interface, enum_items
from cosim import H, Slave, run_controller_alone

TS = 2e-4
N_FULL = 200_000  # 40 s at 5 kHz (docs/test-signal.md)


def test_validate_fmu(controller_fmu):
    problems = validate_fmu(str(controller_fmu))
    assert problems == [], "fmpy.validation.validate_fmu found:\n" + "\n".join(problems)


def test_start_values_are_tuned_preset(controller_fmu):
    # docs/presets.md: the default is the `tuned` preset; Table 2 otherwise
    # (K_ad read as 1.60e2, section 1). Exact up to the XML's decimals.
    md = read_model_description(str(controller_fmu))
    start = {v.name: v.start for v in md.modelVariables}
    expect = {"A_I": 0.0369, "V_I": 0.177, "B": 0.025, "C": 0.12, "K1": 20.0, "K2": 10.0,
              "K_ad": 160.0, "K_ta": 0.816, "K_pr": 4.08e-7, "F_p": 4.0, "F_tv": -0.1,
              "F_ta": 0.035, "F_pr": 0.09, "tau_int": 3.18e-2, "Ts": 2e-4,
              "omega_l": 2 * math.pi * 250, "omega_a": 2 * math.pi * 0.5, "omega_b": 2 * math.pi * 500,
              "reference_duration": 40.0, "reference_rms": 1.0, "reference_ramp": 2.0,
              "reference_f_low": 0.5, "reference_f1": 2.0, "reference_f2": 15.0, "reference_f_high": 20.0}
    for name, x in expect.items():
        assert float(start[name]) == pytest.approx(x, rel=1e-15), name
    assert start["dob_enabled"] in (True, "true")


# ---------------------------------------------------------------- reference
@pytest.fixture(scope="module")
def builtin_reference(controller_fmu):
    """The default built-in reference, 40 s, read three times: two instances,
    and the second again after fmi2Reset."""
    out = ["acceleration_reference_used"]
    a = run_controller_alone(controller_fmu, {}, N_FULL, out)[:, 0]
    c = Slave(controller_fmu, "controller")
    try:
        b = run_controller_alone(controller_fmu, {}, N_FULL, out, slave=c)[:, 0]
        c.fmu.reset()
        b2 = run_controller_alone(controller_fmu, {}, N_FULL, out, slave=c)[:, 0]
    finally:
        c.free()
    return a, b, b2


def test_reference_bit_identical(builtin_reference):
    a, b, b2 = builtin_reference
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), "two instances differ"
    assert np.array_equal(a.view(np.uint64), b2.view(np.uint64)), "differs after fmi2Reset"
    assert np.all(np.isfinite(a)) and np.any(a != 0)


def test_reference_seed_changes_signal(controller_fmu):
    # The seed parameter changes the phases (short record, 8 s).
    out = ["acceleration_reference_used"]
    a = run_controller_alone(controller_fmu, {"reference_duration": 8.0}, 40_000, out)[:, 0]
    b = run_controller_alone(controller_fmu, {"reference_duration": 8.0, "reference_seed": 2}, 40_000, out)[:, 0]
    assert not np.array_equal(a, b)
    assert a[0] == b[0] == 0.0  # same ramps
    # Same ramps, different phases: the ratio of the samples is not constant.
    assert np.std(a[10_000:30_000] / np.where(b[10_000:30_000] == 0, 1, b[10_000:30_000])) > 0.1


def _ramp_weight(n, ramp=2.0, ts=TS):
    """docs/test-signal.md raised-cosine ramps, as dob-control/src/signal.rs writes them:
    w(k) = h(k Ts) h((N - k) Ts), h(tau) = (1 - cos(pi tau/ramp))/2 for tau < ramp, else 1."""
    k = np.arange(n)
    tau0, tau1 = k * ts, (n - k) * ts
    w0 = np.where(tau0 < ramp, 0.5 * (1 - np.cos(np.pi * tau0 / ramp)), 1.0)
    w1 = np.where(tau1 < ramp, 0.5 * (1 - np.cos(np.pi * tau1 / ramp)), 1.0)
    return w0 * w1


def _shape(f):
    """docs/test-signal.md trapezoid: (f/2)^2, 1, (15/f)^8 on 0.5-2, 2-15, 15-20 Hz; 0 outside."""
    f = np.asarray(f, dtype=float)
    s = np.where(f < 2.0, (f / 2.0) ** 2, np.where(f <= 15.0, 1.0, (15.0 / np.maximum(f, 1e-300)) ** 8))
    return np.where((f >= 0.5 - 1e-9) & (f <= 20.0 + 1e-9), s, 0.0)


@pytest.fixture(scope="module")
def unramped(builtin_reference):
    """The record before the ramps: divided by the ramp weights. Sample 0 has
    weight 0; since the unramped record is one period of a multisine with no
    DC line, every DFT bin outside the band must be 0, so with x[0] := 0
    each of them equals -x[0]: that recovers x[0]."""
    a = builtin_reference[0]
    n = a.size
    w = _ramp_weight(n)
    assert w[0] == 0.0 and np.all(w[1:] > 0)
    x = np.zeros(n)
    x[1:] = a[1:] / w[1:]
    X = np.fft.rfft(x)
    f = np.fft.rfftfreq(n, TS)
    band = (f >= 0.5 - 1e-9) & (f <= 20.0 + 1e-9)
    x0 = -np.mean(X[~band]).real
    x[0] = x0
    return a, x, f, X, band


def test_reference_is_the_spec_multisine(unramped):
    a, x, f, X_partial, band = unramped
    n = x.size
    X = np.fft.rfft(x)
    peak = np.max(np.abs(X))
    # Lines exactly at k/40 Hz for every k with 0.5 <= k/40 <= 20 (781 lines).
    assert band.sum() == 781 and f[band][0] == pytest.approx(0.5) and f[band][-1] == pytest.approx(20.0)
    # (a) Nothing outside 0.5-20 Hz. Before x[0] was recovered, all
    # out-of-band bins must be the same value -x[0]: their spread is the
    # rounding of the de-ramping division (1 ulp, up to ~2e-9 relative on the
    # few samples where 1 - cos cancels) and of the FFT (~1e-16 N): bound 1e-12 of the peak.
    spread = np.max(np.abs(X_partial[~band] - np.mean(X_partial[~band])))
    out = np.max(np.abs(X[~band]))
    print(f"out-of-band DFT: spread {spread / peak:.1e}, after recovering x[0] {out / peak:.1e} of the peak line")
    assert spread < 1e-12 * peak
    assert out < 1e-12 * peak
    # (b) Line amplitudes follow sqrt(trapezoid) exactly (same rounding bound).
    amp = np.abs(X[band]) / np.sqrt(_shape(f[band]))
    print(f"line amplitude / sqrt(shape): spread {amp.max() / amp.min() - 1:.1e}")
    assert amp.max() / amp.min() - 1 < 1e-9
    # (c) RMS of the unramped record: exactly 1.0 m/s2 (docs/test-signal.md),
    # to the rounding of the de-ramping: 1e-9.
    rms = math.sqrt(float(np.mean(x ** 2)))
    print(f"RMS of the unramped record: {rms:.15f} m/s2")
    assert abs(rms - 1.0) < 1e-9


def test_reference_rms_middle(builtin_reference):
    a = builtin_reference[0]
    # Middle, un-ramped part (2 s .. 38 s). The whole record's mean square
    # is exactly 1 before the ramps, so the middle's is 1 + (4/36)(1 - ms_4s),
    # where ms_4s is the mean square over the 4 s covered by the ramps
    # (contiguous, the record being periodic). For a random-phase multisine
    # with effective bandwidth B_e = (int S)^2 / int S^2 = 16.7 Hz for this
    # trapezoid, ms over T has relative spread 1/sqrt(B_e T) = 0.12 for
    # T = 4 s (Bendat & Piersol), so the middle RMS has spread
    # 0.5 * (4/36) * 0.12 = 0.7 %. Tolerance 5 sigma: 3.5 %.
    mid = a[10_000:190_000]
    rms_mid = float(np.sqrt(np.mean(mid ** 2)))
    print(f"RMS over 2-38 s: {rms_mid:.5f} m/s2")
    assert abs(rms_mid - 1.0) < 0.035, rms_mid
    assert a[0] == 0.0  # the ramp starts at exactly 0


def test_reference_psd_shape(builtin_reference):
    a = builtin_reference[0]
    n = a.size
    f, p = spectra.psd(a)
    # Expected Welch level: the one-sided PSD of the lines, S0 * shape(f) with
    # S0 = rms^2 / (df_line * sum shape(f_k)), times the average over the 11
    # Hann-weighted segments of the ramps' power weight w^2 (g = 0.998: most
    # of the ramp-out is past the last segment).
    df_line = 1.0 / (n * TS)
    lines = np.arange(1, n // 2) * df_line
    s0 = 1.0 / (df_line * np.sum(_shape(lines)))
    hann = scipy.signal.get_window("hann", spectra.NPERSEG)
    w2 = _ramp_weight(n) ** 2
    offs = range(0, n - spectra.NPERSEG + 1, spectra.NPERSEG - spectra.NOVERLAP)
    g = np.mean([np.sum(hann ** 2 * w2[o:o + spectra.NPERSEG]) / np.sum(hann ** 2) for o in offs])
    k_seg = len(offs)
    # Compare over 0.5-20 Hz less the Hann main lobe (+-2 bins = 0.305 Hz) at the band edges.
    half_lobe = 2 * spectra.FS / spectra.NPERSEG
    m = (f >= 0.5 + half_lobe) & (f <= 20.0 - half_lobe)
    dev = 10 * np.log10(p[m] / (s0 * g * _shape(f[m])))
    # Per bin: a Welch estimate with K = 11 Hann segments at 50 % overlap has
    # nu = 2K/(1 + 2 * 0.167^2) = 20.8 degrees of freedom (Welch 1967); the
    # chi2(nu)/nu quantiles at a family-wise 1e-3 (Bonferroni over the bins)
    # bound every bin. (Gaussian noise; a multisine scatters less.)
    nu = 2 * k_seg / (1 + 2 * 0.167 ** 2)
    alpha = 1e-3 / dev.size
    lo = 10 * math.log10(scipy.stats.chi2.ppf(alpha / 2, nu) / nu)
    hi = 10 * math.log10(scipy.stats.chi2.ppf(1 - alpha / 2, nu) / nu)
    print(f"per-bin deviation from the trapezoid {dev.min():+.2f} .. {dev.max():+.2f} dB "
          f"(bound {lo:+.2f} .. {hi:+.2f}); std {dev.std():.2f} dB")
    assert lo < dev.min() and dev.max() < hi
    # 1-Hz band means ("flat within a few dB", and the slopes where docs/test-signal.md puts
    # them): ~6.5 bins each, ~4.4 independent, nu ~ 90, spread 0.65 dB, so
    # 3.9 sigma (family-wise 1e-3 over 20 bands) = 2.5 dB; docs/metrics.md
    # +-3 dB is the tolerance.
    bands = []
    for lo_f in np.arange(1.0, 20.0, 1.0):
        mm = m & (f >= lo_f) & (f < lo_f + 1.0)
        bands.append(10 * math.log10(np.mean(p[mm]) / np.mean(s0 * g * _shape(f[mm]))))
    print("1-Hz band means [dB]:", " ".join(f"{b:+.2f}" for b in bands))
    assert max(abs(b) for b in bands) < 3.0
    # Above the band: no lines, only Hann side-lobe leakage of the lines at
    # 20 Hz (themselves -10 dB); beyond the main lobe (2 bins) the side lobes
    # are < -31 dB and fall 18 dB/octave: >= 40 dB below the plateau.
    above = f > 20.0 + half_lobe
    worst_above = 10 * math.log10(np.max(p[above]) / (s0 * g))
    print(f"f > {20 + half_lobe:.3f} Hz: at most {worst_above:.1f} dB re plateau")
    assert worst_above <= -40.0
    # Below the band the estimator itself fills the lowest bins: detrend =
    # 'constant' removes each segment's mean *before* the Hann window, so the
    # mean of a 0.5 Hz line over a 6.55 s segment (~0.1 of its amplitude)
    # re-enters as a Hann-shaped DC component, ~8 dB under that line, which
    # is itself -12 dB: about -20 dB at 0-0.3 Hz. (The exact DFT test above
    # shows that the signal has no content there.) Bound: -20 dB.
    below = f < 0.5 - half_lobe
    worst_below = 10 * math.log10(np.max(p[below]) / (s0 * g))
    print(f"f < {0.5 - half_lobe:.3f} Hz: at most {worst_below:.1f} dB re plateau (estimator artefact)")
    assert worst_below <= -20.0


# ---------------------------------------------------------------- bad parameters
def _expect_refused(path, start_values, name):
    """Setting start_values then initializing must fail (fmi2Error) with a
    message naming `name`, either at the set call or at exitInitializationMode."""
    c = Slave(path, "controller")
    try:
        with pytest.raises(FMICallException) as e:
            c.initialize(start_values, 0.0, 1.0)
        assert e.value.status == fmi2Error
        log = c.log.text(min_status=fmi2Error)
        assert name in log, f"error message does not name {name}: {log!r}"
        return e.value.function, log
    finally:
        c.free()


def test_defaults_initialize(controller_fmu):
    c = Slave(controller_fmu)
    try:
        c.initialize({}, 0.0, 1.0)
        assert c.log.text(min_status=fmi2Error) == ""
    finally:
        c.free()


@pytest.mark.parametrize(
    "start,name",
    [
        ({"Ts": 0.0}, "Ts"),
        ({"omega_a": 2 * math.pi * 600.0}, "omega_a"),        # > omega_b = 2 pi 500
        ({"omega_b": 2 * math.pi * 3000.0}, "omega_b"),       # > Nyquist pi/Ts = 2 pi 2500
        ({"K_ad": math.nan}, "K_ad"),
        ({"omega_l": math.nan}, "omega_l"),
        ({"reference_rms": math.inf}, "reference_rms"),
    ],
    ids=["Ts=0", "omega_a>omega_b", "omega_b>Nyquist", "K_ad=NaN", "omega_l=NaN", "reference_rms=inf"],
)
def test_bad_parameter_refused(controller_fmu, start, name):
    fn, log = _expect_refused(controller_fmu, start, name)
    print(f"{name}: refused by {fn}: {log}")


def test_fixed_parameter_after_initialization_refused(controller_fmu):
    c = Slave(controller_fmu)
    try:
        c.initialize({}, 0.0, 1.0)
        c.fmu.doStep(0.0, TS)
        with pytest.raises(FMICallException):
            c.fmu.setReal([c.vr("A_I")], [0.008])
        assert "A_I" in c.log.text(min_status=fmi2Error)
    finally:
        c.free()


# ---------------------------------------------------------------- dob_enabled
def _drive(c, n_steps, toggles):
    """External reference 0; P_m = 1e5 sin(2 pi 5 t) Pa so that the observer
    sees a 5 Hz force A_a P_m ~ 618 N (in G_B's pass band). Returns the
    outputs per step."""
    names = ["disturbance_estimate", "dob_command", "valve_command", "feedback_command"]
    vr_out = c.vrs(names)
    vr_p = [c.vr("cylinder_pressure")]
    vr_dob = [c.vr("dob_enabled")]
    rec = np.zeros((n_steps, len(names)))
    for n in range(n_steps):
        t = n * TS
        if n in toggles:
            c.fmu.setBoolean(vr_dob, [toggles[n]])
        c.fmu.setReal(vr_p, [1e5 * math.sin(2 * math.pi * 5 * t)])
        rec[n] = c.fmu.getReal(vr_out)
        c.fmu.doStep(t, TS)
    return rec


def test_dob_enabled_tunable_mid_run(controller_fmu):
    n = 5000  # 1 s
    toggles = {2000: False, 3500: True}
    runs = []
    for tg in (toggles, {}):
        c = Slave(controller_fmu)
        try:
            c.initialize({"reference_source": "external"}, 0.0, n * TS)
            runs.append(_drive(c, n, tg))
            assert c.log.text(min_status=fmi2Error) == ""
        finally:
            c.free()
    rec, ref = runs
    est, dob, ve, fb = rec.T
    off = slice(2000, 3500)
    on = np.r_[0:2000, 3500:n]
    # Off: the DOB's term is exactly 0 and V_e is the state feedback alone.
    assert np.all(dob[off] == 0.0)
    assert np.array_equal(ve[off], fb[off])
    # On: V_e = feedback + DOB term (one addition: rounding of V_e, 1e-12 relative).
    assert np.allclose(ve[on], fb[on] + dob[on], rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(dob[3500:])) > 0
    # The observer's filters run regardless of the switch: its estimate is
    # bit-identical to the run that never switched, and so is the DOB term
    # once switched back on (no jump, no re-start transient).
    assert np.array_equal(est, ref[:, 0])
    assert np.array_equal(dob[3500:], ref[3500:, 1])
    assert np.max(np.abs(est[1000:])) > 100.0  # the 618 N force is seen


def test_interface_contract(controller_fmu):
    # docs/interface.md (names, units, causalities, enumeration items) and
    # section 3 (direct feedthrough declared in the ModelStructure).
    md = read_model_description(str(controller_fmu))
    expect = {
        "acceleration_reference": ("input", "m/s2"), "piston_displacement": ("input", "m"),
        "table_acceleration": ("input", "m/s2"), "cylinder_pressure": ("input", "Pa"),
        "valve_command": ("output", "V"), "displacement_reference": ("output", "m"),
        "disturbance_estimate": ("output", "N"), "dob_command": ("output", "V"),
        "acceleration_reference_used": ("output", "m/s2"),
    }
    parameters = ["K_ad", "K_ta", "K_pr", "F_p", "F_tv", "F_ta", "F_pr", "tau_int", "K1", "K2", "C", "B",
                  "A_I", "V_I", "Ts", "omega_l", "omega_a", "omega_b", "reference_seed", "reference_rms",
                  "reference_duration", "reference_f_low", "reference_f1", "reference_f2", "reference_f_high",
                  "reference_ramp"]
    v = check_interface(md, "DobController", expect, parameters)
    assert v["dob_enabled"].type == "Boolean" and v["dob_enabled"].variability == "tunable"
    assert enum_items(md, v["reference_source"]) == {"external": 1, "builtin": 2}
    deps = {o.variable.name: {d.name for d in (o.dependencies or [])} for o in md.outputs}
    for out in ("valve_command", "disturbance_estimate", "dob_command"):
        assert {"piston_displacement", "table_acceleration", "cylinder_pressure"} <= deps[out], out


def test_external_reference_equals_builtin(controller_fmu):
    # The built-in signal fed through the external input must give the same
    # controller outputs, bit for bit (same arithmetic on the same a_ref).
    # Sensors carry a 5 Hz pressure so that every path is exercised; 2 s.
    n = 10_000
    names = ["valve_command", "displacement_reference", "disturbance_estimate", "dob_command", "acceleration_reference_used"]
    recs = []
    for source in ("builtin", "external"):
        c = Slave(controller_fmu)
        try:
            c.initialize({"reference_source": source, "reference_duration": 8.0}, 0.0, n * TS)
            vr_out, vr_p, vr_a = c.vrs(names), [c.vr("cylinder_pressure")], [c.vr("acceleration_reference")]
            rec = np.zeros((n, len(names)))
            for k in range(n):
                if source == "external":
                    c.fmu.setReal(vr_a, [recs[0][k, 4]])
                c.fmu.setReal(vr_p, [1e5 * math.sin(2 * math.pi * 5 * k * TS)])
                rec[k] = c.fmu.getReal(vr_out)
                c.fmu.doStep(k * TS, TS)
            recs.append(rec)
        finally:
            c.free()
    assert np.any(recs[0][:, 4] != 0)
    assert np.array_equal(recs[0], recs[1])


def test_fmu_state_round_trip(controller_fmu):
    # canGetAndSetFMUstate: a state saved mid-run and restored replays the
    # same outputs bit for bit (the built-in reference included).
    md = read_model_description(str(controller_fmu))
    if not md.coSimulation.canGetAndSetFMUstate:
        pytest.fail("DobController declares canGetAndSetFMUstate = false")
    c = Slave(controller_fmu)
    try:
        c.initialize({"reference_duration": 8.0}, 0.0, 1.0)
        vr_out, vr_p = c.vrs(["valve_command", "acceleration_reference_used"]), [c.vr("cylinder_pressure")]

        def run(k0, k1):
            out = []
            for k in range(k0, k1):
                c.fmu.setReal(vr_p, [1e5 * math.sin(2 * math.pi * 5 * k * TS)])
                out.append(c.fmu.getReal(vr_out))
                c.fmu.doStep(k * TS, TS)
            return np.array(out)

        run(0, 2000)
        state = c.fmu.getFMUstate()
        first = run(2000, 3000)
        c.fmu.setFMUstate(state)
        again = run(2000, 3000)
        c.fmu.freeFMUstate(state)
        assert np.any(first[:, 1] != 0)
        assert np.array_equal(first, again)
    finally:
        c.free()
