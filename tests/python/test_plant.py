"""ShakingTable.fmu through fmpy: validation, open loop against closed forms,
step-size independence, refusal of bad inputs and of late parameter changes."""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from fmpy.validation import validate_fmu

from contract import check_interface, enum_items
from cosim import Slave, run_open_loop

# Table 1 (docs/paper-reading.md#k_b for the K_b readings).
TABLE1 = {
    "K_sv": 4.01e-4, "omega_sv": 3.43e2, "zeta_sv": 1.42, "C_al": 9.37e-12,
    "A_a": 6.18e-3, "K_a": 1.42e-13, "M_t": 2.70e3, "M_a": 1.90e2,
    "C_af": 3.91e3, "C_j": 5.83e4, "K_j": 4.13e8,
}
# The three linear specimens (M_b, K_b, C_b) and their fixed-base natural
# frequency rounded to 1e-3 Hz (docs/paper-reading.md).
SPECIMENS = {
    "3.9Hz": ((590.0, 3.47e5, 28.61), 3.860),
    "6.6Hz": ((590.0, 1.00e6, 48.71), 6.552),
    "13.2Hz": ((590.0, 4.06e6, 97.86), 13.203),
}


def start_of(md, name):
    for v in md.modelVariables:
        if v.name == name:
            return float(v.start)
    raise KeyError(name)


def steady_velocity(p, v_e):
    """physics::steady_piston_velocity: v = K_sv V / (A_a + C_al C_af / A_a).

    Eqs (1)-(3) in steady state: Q_m = K_sv V - C_al P_m = A_a v and
    A_a P_m = C_af v (nothing accelerates, so N_t = 0 and the table moves with
    the piston)."""
    return p["K_sv"] * v_e / (p["A_a"] + p["C_al"] * p["C_af"] / p["A_a"])


def test_validate_fmu(plant_fmu):
    problems = validate_fmu(str(plant_fmu))
    assert problems == [], "fmpy.validation.validate_fmu found:\n" + "\n".join(problems)


def test_start_values_are_table1(plant_fmu):
    # The parameters carry Table 1 as start values; exact up to the decimal
    # representation in the XML (relative 1e-15).
    md = read_model_description(str(plant_fmu))
    for name, x in TABLE1.items():
        assert start_of(md, name) == pytest.approx(x, rel=1e-15), name


def test_simulate_fmu_open_loop_steady_velocity(plant_fmu):
    # fmpy's own master: valve_command = 0.1 V held from t = 0 for 2 s.
    # Tolerance: as in the Rust test (table-physics/tests/physics.rs,
    # steady_piston_velocity_matches_closed_form): the slowest transients are
    # the valve pole at 141 rad/s and the oil-column mode (decay rate
    # zeta*omega ~ 22 1/s), after 2 s below e^-44 ~ 1e-19, so only rounding
    # separates the plant from the closed form: 1e-9 relative.
    md = read_model_description(str(plant_fmu))
    p = {n: start_of(md, n) for n in TABLE1}
    outputs = ["piston_velocity", "table_velocity", "cylinder_pressure", "table_acceleration",
               "piston_displacement", "table_displacement", "valve_flow"]
    res = simulate_fmu(
        str(plant_fmu),
        start_values={"valve_command": 0.1},
        stop_time=2.0,
        output_interval=2e-3,
        output=outputs,
    )
    assert len(res) == 1001
    for name in outputs:
        assert np.all(np.isfinite(res[name])), name
    v = steady_velocity(p, 0.1)
    last = res[-1]
    rel = lambda a, b: abs(a - b) / abs(b)
    assert rel(last["piston_velocity"], v) < 1e-9, (last["piston_velocity"], v)
    assert rel(last["table_velocity"], v) < 1e-9, (last["table_velocity"], v)
    # Eq (3), steady: A_a P_m = C_af v.
    assert rel(last["cylinder_pressure"], p["C_af"] * v / p["A_a"]) < 1e-9
    # Eq (1)/(2), steady: Q_m = A_a v.
    assert rel(last["valve_flow"], p["A_a"] * v) < 1e-9
    assert abs(last["table_acceleration"]) < 1e-9


def test_hand_master_step_response_matches_rust_unit_test(plant_fmu):
    # Same experiment as the Rust unit test: bare table, 1 V held, 10 000 steps
    # of 0.2 ms; same tolerances and reasoning (1e-9 relative, see above;
    # |table_acceleration| < 1e-9 m/s2).
    md = read_model_description(str(plant_fmu))
    p = {n: start_of(md, n) for n in TABLE1}
    names = ["piston_velocity", "table_velocity", "cylinder_pressure", "table_acceleration"]
    rec = run_open_loop(plant_fmu, {"specimen_model": "none"}, 1.0, 2e-4, 10_000, names)
    assert np.all(np.isfinite(rec))
    v = steady_velocity(p, 1.0)
    pv, tv, pm, ta = rec[-1]
    assert abs(pv / v - 1) < 1e-9, (pv, v)
    assert abs(tv / v - 1) < 1e-9, (tv, v)
    assert abs(pm / (p["C_af"] * v / p["A_a"]) - 1) < 1e-9
    assert abs(ta) < 1e-9


@pytest.mark.parametrize("name", list(SPECIMENS))
def test_specimen_frequency_parameter_and_ringing(plant_fmu, name):
    (m_b, k_b, c_b), f_spec = SPECIMENS[name]
    plant = Slave(plant_fmu)
    try:
        plant.initialize({"specimen_model": "linear", "M_b": m_b, "K_b": k_b, "C_b": c_b}, 0.0, 3.0)
        f = plant.get("specimen_frequency")
        # Calculated parameter = sqrt(K_b/M_b)/2pi: same formula in double
        # precision, 1e-12 relative; and docs/paper-reading.md#k_b's rounded value to 1e-3 Hz.
        assert f == pytest.approx(math.sqrt(k_b / m_b) / (2 * math.pi), rel=1e-12)
        assert abs(f - f_spec) < 1e-3, f
        # The specimen on the real table rings at its mode, which the Rust test
        # (physics.rs, specimen_frequencies) finds 0.1-1.3 % below the
        # fixed-base value. Ring it with a 1 V valve step (h = 1 ms) and time
        # the zero crossings of D(t) after the 0.5 s the valve/oil-column
        # transients need to die out (e^-11). Zero-crossing timing over >= 9
        # periods with linear interpolation is good to ~1e-4, so [0.98 f, f].
        h = 1e-3
        plant.set({"valve_command": 1.0})
        d = []
        for n in range(3000):
            plant.fmu.doStep(n * h, h)
            d.append(plant.get("specimen_force"))
        d = np.array(d)
        t = (np.arange(3000) + 1) * h
        m = t > 0.5
        tt, dd = t[m], d[m]
        i = np.nonzero((dd[:-1] < 0) & (dd[1:] >= 0))[0]
        tz = tt[i] - dd[i] * (tt[i + 1] - tt[i]) / (dd[i + 1] - dd[i])
        assert len(tz) >= 9
        f_ring = (len(tz) - 1) / (tz[-1] - tz[0])
        print(f"{name}: specimen_frequency = {f:.4f} Hz, rings on the table at {f_ring:.4f} Hz")
        assert 0.98 * f < f_ring < f, (f_ring, f)
    finally:
        plant.free()


def test_oil_column_frequency_parameter(plant_fmu):
    # The actuator's oil-column mode (bare table): with the valve flow held,
    # piston M_a on the oil spring K_h = A_a^2/K_a and table M_t on the
    # coupling K_j; undamped closed form = lower root of
    # M_a M_t w^4 - (M_a K_j + M_t (K_h + K_j)) w^2 + K_h K_j = 0 (38.6 Hz).
    # With Table 1 damping the eigenvalue moves by O(zeta^2) with zeta ~ 0.09:
    # within 0.5 % (the Rust test damped_modes_near_closed_form, physics.rs).
    plant = Slave(plant_fmu)
    try:
        plant.initialize({}, 0.0, 1.0)
        p = TABLE1
        k_h = p["A_a"] ** 2 / p["K_a"]
        a = p["M_a"] * p["M_t"]
        b = p["M_a"] * p["K_j"] + p["M_t"] * (k_h + p["K_j"])
        c = k_h * p["K_j"]
        w2 = (b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
        f = math.sqrt(w2) / (2 * math.pi)
        got = plant.get("oil_column_frequency")
        print(f"oil_column_frequency = {got:.4f} Hz, two-mass closed form {f:.4f} Hz")
        assert abs(got / f - 1) < 5e-3, (got, f)
        assert plant.get("specimen_frequency") == 0.0
    finally:
        plant.free()


def test_trajectory_independent_of_communication_step(plant_fmu):
    # The plant integrates exactly for a held input (matrix exponential,
    # docs/model.md#timing-and-discretisation), so five steps of 0.2 ms and one of 1 ms give the same
    # state up to rounding, which accumulates over the 1000 steps (measured
    # at most ~3e-12 of the peak, on specimen_force, the small difference of
    # large spring and damper forces). Tolerance 1e-9 of each signal's peak.
    # 6.6 Hz specimen, 1 V step, 1 s.
    names = ["table_displacement", "table_velocity", "table_acceleration", "piston_displacement",
             "piston_velocity", "cylinder_pressure", "specimen_force", "specimen_displacement",
             "valve_flow"]
    start = {"specimen_model": "linear", "M_b": 590.0, "K_b": 1.00e6, "C_b": 48.71}
    fine = run_open_loop(plant_fmu, start, 1.0, 2e-4, 5000, names)
    coarse = run_open_loop(plant_fmu, start, 1.0, 1e-3, 1000, names)
    fine_at = fine[::5]
    assert fine_at.shape == coarse.shape
    worst = {}
    for j, name in enumerate(names):
        peak = np.max(np.abs(fine_at[:, j]))
        assert peak > 0, name
        worst[name] = np.max(np.abs(fine_at[:, j] - coarse[:, j])) / peak
    print("max |h=0.2ms - h=1ms| / peak:", {k: f"{v:.1e}" for k, v in worst.items()})
    bad = {k: v for k, v in worst.items() if not v < 1e-9}
    assert not bad, f"trajectory depends on the step size: {bad}"


def _initialized_plant(plant_fmu):
    plant = Slave(plant_fmu)
    plant.initialize({}, 0.0, 1.0)
    plant.fmu.doStep(0.0, 2e-4)
    return plant


def _assert_set_refused(plant_fmu, name, set_value):
    # On an initialized plant, `set_value(plant, vr)` must be refused
    # (fmi2Error -> fmpy raises FMICallException), and the message sent to the
    # logger callback must name the variable.
    plant = _initialized_plant(plant_fmu)
    try:
        with pytest.raises(FMICallException) as e:
            set_value(plant, plant.vr(name))
        assert e.value.status == fmi2Error
        log = plant.log.text(min_status=fmi2Error)
        assert name in log, f"error message does not name {name}: {log!r}"
    finally:
        plant.free()


@pytest.mark.parametrize("name,bad", [("valve_command", math.nan), ("valve_command", math.inf),
                                      ("valve_command", -math.inf), ("specimen_force_external", math.nan)])
def test_non_finite_input_refused(plant_fmu, name, bad):
    _assert_set_refused(plant_fmu, name, lambda plant, vr: plant.fmu.setReal([vr], [bad]))


@pytest.mark.parametrize("name,value", [("K_b", 2.0e6), ("M_t", 3000.0), ("C_af", 1.0)])
def test_fixed_parameter_after_initialization_refused(plant_fmu, name, value):
    _assert_set_refused(plant_fmu, name, lambda plant, vr: plant.fmu.setReal([vr], [value]))


def test_fixed_enumeration_after_initialization_refused(plant_fmu):
    def set_linear(plant, vr):
        plant.fmu.setInteger([vr], [plant.enum_value("specimen_model", "linear")])

    _assert_set_refused(plant_fmu, "specimen_model", set_linear)


def test_interface_contract(plant_fmu):
    # docs/interface.md: names, units, causalities and enumeration items are fixed.
    md = read_model_description(str(plant_fmu))
    expect = {
        "valve_command": ("input", "V"), "specimen_force_external": ("input", "N"),
        "table_displacement": ("output", "m"), "table_velocity": ("output", "m/s"),
        "table_acceleration": ("output", "m/s2"), "table_acceleration_sensor": ("output", "m/s2"),
        "piston_displacement": ("output", "m"), "piston_velocity": ("output", "m/s"),
        "cylinder_pressure": ("output", "Pa"), "specimen_force": ("output", "N"),
        "specimen_displacement": ("output", "m"), "valve_flow": ("output", "m3/s"),
    }
    parameters = list(TABLE1) + ["M_b", "K_b", "C_b", "degrading_t_start", "degrading_t_end", "K_b_end"]
    v = check_interface(md, "ShakingTable", expect, parameters)
    sm = v["specimen_model"]
    assert sm.type == "Enumeration" and sm.causality == "parameter"
    items = enum_items(md, sm)
    for name, value in {"none": 1, "linear": 2, "degrading": 3, "external": 5}.items():
        assert items.get(name) == value, (name, items)
    # The Gauss-Seidel master is delay- and loop-free only because the sensor
    # outputs do not depend on valve_command (no direct feedthrough).
    deps = {o.variable.name: [d.name for d in (o.dependencies or [])] for o in md.outputs}
    for name in ("piston_displacement", "table_acceleration_sensor", "cylinder_pressure"):
        assert "valve_command" not in deps[name], name
