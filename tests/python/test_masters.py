"""Agreement across FMI masters: one closed loop, five masters, the same FMUs.

Scenario (docs/presets.md, docs/test-signal.md, docs/metrics.md): the 6.6 Hz specimen of Table 1 (M_b = 590 kg,
K_b = 1.00e6 N/m, C_b = 48.71 N s/m), DOB on, `tuned` preset, the built-in test
signal shortened to 4 s with 1 s ramps (seed 1), h = Ts = 0.2 ms, 20 000 steps.

Masters:
- the project's Rust runner (`shaketable run`), Gauss-Seidel and Jacobi, from its CSV;
- fmpy's FMU2Slave under the hand-written master of cosim.py (Gauss-Seidel and
  Jacobi): the same FMI calls with the same arguments as the runner, so the
  results must be bit-identical;
- fmpy.ssp.simulate_ssp on target/ssp/ShakingTableDob.ssp (built here by
  ssp/build.py). Its loop (fmpy 0.3.32, fmpy/ssp/simulation.py) is Jacobi:
  every component sets its inputs from the connector values, steps and reads
  its outputs, and only then are the connections applied. Its clock is
  accumulated (`time += step_size`), so its communication points differ from
  the runner's n*h in the last bits;
- libcosim (libcosimpy) and Ecos (ecospy) on the same SSP. Both fixed-step
  algorithms are Jacobi (set inputs, step, get outputs for every instance,
  then transfer). libcosim's clock is integer nanoseconds (t_n = n*200000 ns,
  h_n = t_(n+1) - t_n in double); Ecos accumulates t += h.

Why 1e-12 and not bit-identity for the last three: the plant integrates each
step over (t + h) - t, which differs from h by an ulp or so when t differs in
its last bits; its cached discretisation then applies a first-order
correction, a relative change of ~1e-16 per step. Through the stable loop this
adds up to 1e-14..5e-13 of the signal's peak in 4 s. That this is the only
difference is tested, not assumed: cosim.py replaying each tool's own
communication points with the Jacobi sequence reproduces the tool's result
bit for bit. "Relative" is max_n |x_n - y_n| / max_n |y_n| (peak-normalised).
1e-12 holds for the table acceleration and every plant output, the valve
command and the references; the DOB's own signals (disturbance_estimate,
dob_command) get 1e-10, see TOL_DOB.

libcosim 0.0.6 and Ecos 0.7.2 ignore FMI 2.0 Enumeration variables (libcosim
logs "FMI 2.0 Enumeration variable type not supported, variable ... will be
ignored"; Ecos registers no property for them), so the SSP's
plant.specimen_model = 2 (linear) does not reach the plant there: the plant
keeps its start value `none`, and those two run the bare table with the DOB
on. Their runs are compared with the runner's bare-table Jacobi run; should a
later version expose the enumeration, the test switches to the 6.6 Hz run.

Also, each FMU alone (issue 5) in libcosim and in Ecos for 2 s: the plant
with valve_command held at 0.05 V, the controller with its sensor inputs at 0,
against fmpy (cosim.run_open_loop / run_controller_alone).

Every number measured is written to target/test-reports/masters.json.
"""

import json
import time

import numpy as np
import pytest
from fmpy import read_model_description

import masters
from closed_loop_runs import ctrl_start, plant_start
from cosim import CTRL_OUT, H, PLANT_OUT, run_closed_loop, run_controller_alone, run_open_loop

DURATION = 4.0  # s
N = int(round(DURATION / H))  # steps; every master records t_0..t_N
# Tolerances (peak-normalised) live in masters.py: TOL for the plant's outputs and
# every other controller output; TOL_DOB for the DOB's own signals, because D-hat
# is a difference of nearly equal terms (A_a P_m - (M_a + M_t) Y_ta - ...) and
# dob_command is D-hat through G_L G_B N(s)/A_a, whose gain rises like s^3.
# Measured: up to 3.1e-11 (libcosim, bare table, dob_command).
TOL, TOL_DOB, DOB_COLS = masters.TOL, masters.TOL_DOB, masters.DOB_COLS
SSP_NAME = "ShakingTableDob"
PLANT = plant_start("6.6Hz")
CTRL = {**ctrl_start("tuned", True, DURATION), "reference_ramp": 1.0, "reference_seed": 1}
RUNNER_ARGS = ["--dob", "on", "--preset", "tuned", "--duration", "4", "--seed", "1",
               "--set", "controller.reference_ramp=1.0"]
CONNECTIONS = {
    ("plant", "piston_displacement", "controller", "piston_displacement"),
    ("plant", "table_acceleration_sensor", "controller", "table_acceleration"),
    ("plant", "cylinder_pressure", "controller", "cylinder_pressure"),
    ("plant", "specimen_force_sensor", "controller", "specimen_force_measured"),
    ("controller", "valve_command", "plant", "valve_command"),
}
PLANT_COLS = [f"plant.{n}" for n in PLANT_OUT]
CTRL_COLS = [f"controller.{n}" for n in CTRL_OUT]
A = "plant.table_acceleration"
REF = "controller.acceleration_reference_used"
ACC_BOUND_FACTOR = 10.0  # |a_table| <= 10 x peak |a_ref|, as test_closed_loop.py
PSD_TOL_DB = 0.01
SINGLE_STEPS = 10_000  # 2 s
VALVE_HELD = 0.05  # V: piston travels 6.5 mm in 2 s, far inside the 0.25 m stroke
CTRL_ALONE = {"reference_duration": 2.0, "reference_ramp": 0.5}

REPORT = {"scenario": {"plant": PLANT, "controller": CTRL, "h_s": H, "steps": N},
          "tolerance_rel": {"default": TOL, **{c: TOL_DOB for c in DOB_COLS}}}


@pytest.fixture(scope="module", autouse=True)
def _write_report(report_dir):
    yield
    (report_dir / "masters.json").write_text(json.dumps(REPORT, indent=2, default=str) + "\n")


def _cosim_cols(out):
    """cosim.run_closed_loop's dict under the runner's column names."""
    d = {f"plant.{n}": out[n] for n in PLANT_OUT}
    d.update({f"controller.{n}": out[n] for n in CTRL_OUT})
    return d


def _worst(cmp):
    return max(v["max_rel_diff"] for v in cmp.values())





@pytest.fixture(scope="module")
def runner(plant_fmu):
    """runner(master, specimen) -> columns of `shaketable run` (cached per module)."""
    run = masters.cached_runner(plant_fmu.parent, N + 1, REPORT, "masters-runner-")
    return lambda master, specimen: run(f"{master}/{specimen}",
                                        ["--specimen", specimen, "--master", master, *RUNNER_ARGS])


@pytest.fixture(scope="module")
def ssp(plant_fmu, controller_fmu):
    try:
        return masters.build_ssp(SSP_NAME, plant_fmu.parent)
    except Exception as e:
        pytest.fail(str(e), pytrace=False)


def _enum_values(fmu, values):
    """Start values with enumeration item names replaced by their FMI values."""
    md = read_model_description(str(fmu))
    types = {t.name: t for t in md.typeDefinitions}
    out = {}
    for v in md.modelVariables:
        if v.name in values:
            x = values[v.name]
            if v.type == "Enumeration" and isinstance(x, str):
                x = next(int(i.value) for i in types[v.declaredType.name].items if i.name == x)
            out[v.name] = x
    assert set(out) == set(values), f"{fmu.name} lacks {set(values) - set(out)}"
    return out


# ------------------------------------------------------------------- SSP --
def test_ssp_sources_build_validate_and_match_the_scenario(tmp_path, plant_fmu, controller_fmu):
    """ssp/build.py packs every ssp/<Name>/; each archive validates against the
    SSP 1.0 schema (fmpy's read_ssd); ShakingTableDob carries the two FMUs of
    target/fmu byte for byte, the five connections, and the scenario above as
    its ParameterBindings; a rebuild gives the same bytes."""
    from fmpy.ssp.ssd import read_ssd

    names = [p.name for p in masters.SSP_SRC.iterdir() if (p / "SystemStructure.ssd").is_file()]
    assert SSP_NAME in names
    for name in names:
        path = masters.build_ssp(name, plant_fmu.parent, tmp_path / "a")
        read_ssd(str(path))
        again = masters.build_ssp(name, plant_fmu.parent, tmp_path / "b")
        assert path.read_bytes() == again.read_bytes(), f"{name}.ssp is not reproducible"

    import zipfile

    path = tmp_path / "a" / f"{SSP_NAME}.ssp"
    with zipfile.ZipFile(path) as z:
        assert z.namelist()[0] == "SystemStructure.ssd"
        assert z.read("resources/ShakingTable.fmu") == plant_fmu.read_bytes()
        assert z.read("resources/DobController.fmu") == controller_fmu.read_bytes()
    ssd = read_ssd(str(path))
    got = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert got == CONNECTIONS
    b = masters.ssp_bindings(path)
    assert b["plant"] == _enum_values(plant_fmu, PLANT)
    want_ctrl = _enum_values(controller_fmu, CTRL)
    assert b["controller"] == want_ctrl
    REPORT["ssp"] = {"file": str(masters.SSP_OUT / f"{SSP_NAME}.ssp"), "entries": zipfile.ZipFile(path).namelist(),
                     "bindings": b, "sources": names}


# ------------------------------------------------- fmpy hand-written master --
@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_fmpy_master_is_bit_identical_to_the_runner(master, runner, plant_fmu, controller_fmu):
    """fmpy FMU2Slave under cosim.py vs `shaketable run --master MASTER`: every
    recorded plant and controller output at every point t_0..t_N."""
    r = runner(master, "6.6")
    out = run_closed_loop(plant_fmu, controller_fmu, PLANT, CTRL, N + 1, master)
    assert out["warnings"] == ""
    mine = _cosim_cols(out)
    cmp = masters.compare(mine, r, PLANT_COLS + CTRL_COLS)
    REPORT.setdefault("fmpy_master", {})[master] = {
        "max_rel_diff_table_acceleration": cmp[A]["max_rel_diff"],
        "max_rel_diff_any_column": _worst(cmp),
        "max_rel_diff_per_column": {c: v["max_rel_diff"] for c, v in cmp.items()},
        "bit_identical_all_columns": all(v["bit_identical"] for v in cmp.values()),
        "loop_wall_s": out["wall_s"],
    }
    assert not masters.outside(cmp), "fmpy (cosim.py) and the runner disagree:\n" + masters.outside(cmp)
    differ = [n for n, v in cmp.items() if not v["bit_identical"]]
    assert not differ, (
        f"within {TOL:g} but not bit-identical in {differ}: both masters should make the same "
        f"FMI calls with the same arguments ({master}); the call sequences now differ"
    )


# ------------------------------------------------------------ fmpy.ssp --
def test_fmpy_ssp_agrees_with_the_runners_jacobi(ssp, runner, plant_fmu, controller_fmu):
    """fmpy.ssp.simulate_ssp(ShakingTableDob.ssp) vs `shaketable run --master jacobi`.

    fmpy.ssp records the connector values after each step, so its row k is
    t_(k+1). fmpy 0.3.32's simulate_ssp ignores the SSD's ParameterBindings
    (it applies only its parameter_set argument) and its DefaultExperiment
    (stop_time and step_size are arguments): the test passes the bindings,
    read from the archive, as the parameter set.
    """
    from fmpy.ssp.simulation import simulate_ssp

    ps = masters.fmpy_parameter_set(masters.ssp_bindings(ssp))
    t0 = time.perf_counter()
    res = simulate_ssp(str(ssp), stop_time=DURATION, step_size=H, parameter_set=ps)
    wall = time.perf_counter() - t0
    n = min(len(res), N)
    assert n == N, f"fmpy.ssp made {len(res)} steps"
    mine = {c: res[c][:n] for c in PLANT_COLS + CTRL_COLS}
    j = runner("jacobi", "6.6")
    cmp = masters.compare(mine, {c: j[c][1:n + 1] for c in mine}, list(mine))

    # The explanation: the Jacobi sequence on fmpy.ssp's own (accumulated) clock.
    replay = _cosim_cols(run_closed_loop(plant_fmu, controller_fmu, PLANT, CTRL, n + 1, "jacobi",
                                         points=masters.accumulated_points(H, n + 1)))
    same = masters.compare(mine, {c: replay[c][1:n + 1] for c in mine}, list(mine))
    REPORT["fmpy_ssp"] = masters.ssp_verdict(res, wall, cmp, same, A)


# ------------------------------------------------------ libcosim and Ecos --
def _tool_or_skip(tool):
    why = masters.tool_unavailable(tool)
    if why:
        REPORT.setdefault(tool, {})["skipped"] = why
        pytest.skip(why)


def _enum_support(tool, meta):
    if tool == "libcosim":
        return "specimen_model" in meta["exposed"]["plant"]
    return meta["probe"]["plant.specimen_model"]


@pytest.mark.parametrize("tool", ["libcosim", "ecos"])
def test_tool_runs_the_ssp_and_agrees_with_the_runners_jacobi(tool, ssp, runner, plant_fmu, controller_fmu):
    _tool_or_skip(tool)
    # Ecos reads every output again after it has set the new inputs, so the
    # controller outputs it shows at t_n already reflect the inputs of t_n
    # (direct feedthrough) while the plant was given the value before them:
    # its controller columns are not the Jacobi record. The plant's are.
    cols = PLANT_COLS + (CTRL_COLS if tool == "libcosim" else [REF])
    job = {"ssp": str(ssp), "parameter_set": "default", "h": H, "steps": N, "record": cols,
           "probe": ["plant.specimen_model"]}
    t0 = time.perf_counter()
    arr, meta, log = masters.run_tool(tool, job)
    wall = time.perf_counter() - t0
    enums = _enum_support(tool, meta)
    specimen = "6.6" if enums else "none"
    j = runner("jacobi", specimen)
    a = arr[A]
    assert np.all(np.isfinite(np.stack([arr[c] for c in cols]))), f"{tool}: non-finite values"
    peak_ref = float(np.max(np.abs(arr[REF])))
    assert peak_ref > 0.5, f"{tool}: the built-in reference did not run (peak {peak_ref})"
    assert np.max(np.abs(a)) <= ACC_BOUND_FACTOR * peak_ref
    compared = PLANT_COLS + (CTRL_COLS if tool == "libcosim" else [])
    cmp = masters.compare(arr, j, compared)
    psd_db = masters.psd_close_db(a, j[A], 1 / H)

    if tool == "libcosim":
        pts, hs = masters.nanosecond_points(H, N + 1)
    else:
        pts, hs = masters.accumulated_points(H, N + 1), None
    plant = PLANT if enums else plant_start("bare")
    replay = _cosim_cols(run_closed_loop(plant_fmu, controller_fmu, plant, CTRL, N + 1, "jacobi",
                                         points=pts, step_sizes=hs))
    same = masters.compare(arr, replay, compared)
    REPORT[tool] = {
        "package": meta["package"], "wall_s_process": wall, "wall_s_stepping": meta["wall_s"],
        "enumerations_supported": enums, "compared_with_runner_specimen": specimen,
        "max_rel_diff_table_acceleration": cmp[A]["max_rel_diff"],
        "max_rel_diff_any_column": _worst(cmp),
        "max_rel_diff_per_column": {c: v["max_rel_diff"] for c, v in cmp.items()},
        "bit_identical_to_runner": all(v["bit_identical"] for v in cmp.values()),
        "bit_identical_to_jacobi_replay_on_its_clock": all(v["bit_identical"] for v in same.values()),
        "psd_max_abs_diff_db": psd_db,
        "max_abs_table_acceleration": float(np.max(np.abs(a))),
        "log_warnings": [ln for ln in log.splitlines() if "warn" in ln.lower()][:20],
    }
    assert not masters.outside(cmp), f"{tool} and the runner's Jacobi disagree:\n" + masters.outside(cmp)
    assert psd_db <= PSD_TOL_DB
    differ = [c for c, v in same.items() if not v["bit_identical"]]
    assert not differ, f"{tool} is not the Jacobi sequence on its own clock in {differ}"


@pytest.mark.parametrize("fmu", ["plant", "controller"])
@pytest.mark.parametrize("tool", ["libcosim", "ecos"])
def test_tool_runs_each_fmu_alone(tool, fmu, plant_fmu, controller_fmu):
    """One FMU, no connections, 2 s, against fmpy stepping the same FMU."""
    _tool_or_skip(tool)
    if fmu == "plant":
        spec = {"path": str(plant_fmu), "start": {"valve_command": VALVE_HELD}}
        names = PLANT_OUT
        ref = run_open_loop(plant_fmu, {}, VALVE_HELD, H, SINGLE_STEPS, names)
    else:
        spec = {"path": str(controller_fmu), "start": dict(CTRL_ALONE)}
        names = CTRL_OUT
        ref = run_controller_alone(controller_fmu, dict(CTRL_ALONE), SINGLE_STEPS + 1, names)
    cols = [f"{fmu}.{n}" for n in names]
    job = {"fmus": {fmu: spec}, "h": H, "steps": SINGLE_STEPS, "record": cols}
    t0 = time.perf_counter()
    arr, meta, _ = masters.run_tool(tool, job)
    wall = time.perf_counter() - t0
    assert np.all(np.isfinite(np.stack([arr[c] for c in cols])))
    cmp = masters.compare(arr, {c: ref[:, i] for i, c in enumerate(cols)}, cols)
    key = "plant.piston_displacement" if fmu == "plant" else "controller.valve_command"
    assert np.max(np.abs(arr[key])) > (1e-3 if fmu == "plant" else 0.1), f"{key} barely moved"
    REPORT.setdefault(f"{tool}_alone", {})[fmu] = {
        "package": meta["package"], "wall_s_process": wall, "max_rel_diff_any_column": _worst(cmp),
        "max_rel_diff_per_column": {c: v["max_rel_diff"] for c, v in cmp.items()},
        "bit_identical": all(v["bit_identical"] for v in cmp.values()),
    }
    assert not masters.outside(cmp), f"{tool}, {fmu} alone, vs fmpy:\n" + masters.outside(cmp)
