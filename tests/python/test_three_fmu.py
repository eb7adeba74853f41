"""Three FMUs: Specimen.fmu on ShakingTable.fmu (specimen_model = external) in
closed loop with DobController.fmu, through three masters.

Scenario: the one of test_masters.py with its specimen moved into its own FMU:
one linear storey m_1 = 590 kg, k_1 = 1.00e6 N/m, c_1 = 48.71 N s/m (the 6.6 Hz
specimen of Table 1, docs/paper-reading.md), DOB on, `tuned` preset, the built-in
test signal shortened to 4 s with 1 s ramps (seed 1), h = Ts = 0.2 ms.

(a) fmpy FMU2Slave under cosim.py's Gauss-Seidel with the specimen FMU vs
    `shaketable run --specimen-fmu`: the same FMI calls with the same
    arguments in the same order (runner/src/master.rs), so bit-identical.
(b) fmpy.ssp.simulate_ssp on target/ssp/ThreeFmu.ssp (built here by
    ssp/build.py) vs the runner's Jacobi three-FMU run: within 1e-12
    (peak-normalised) -- fmpy.ssp's clock is accumulated (t += h), which moves
    the results by ~1e-13 (test_masters.py explains why); cosim.py's Jacobi
    replayed on that clock reproduces fmpy.ssp bit for bit.
(c) the three-FMU Gauss-Seidel run vs the two-FMU run with the plant's
    built-in linear specimen (same parameters): the coupling holds the base
    force over each step (explicit: a splitting error of order h), so they
    differ, by a table-acceleration NRMSE below 2e-2 (as
    fmu-specimen/tests/three_fmu.rs checks without a controller FMU).
"""

import json
import time

import numpy as np
import pytest

import masters
from cosim import CTRL_OUT, H, PLANT_OUT, PLANT_VELOCITY, SPECIMEN_OUT, run_closed_loop
from test_masters import CTRL, DOB_COLS, PLANT, RUNNER_ARGS, TOL, TOL_DOB, _enum_values

DURATION = 4.0
N = int(round(DURATION / H))
SSP_NAME = "ThreeFmu"
PLANT3 = {"specimen_model": "external"}
SPECIMEN = {"storeys": 1, "storey_model": "linear", "m_1": 590.0, "k_1": 1.00e6, "c_1": 48.71}
# The 6.6 Hz specimen of the two-FMU runs is the same storey.
assert (PLANT["M_b"], PLANT["K_b"], PLANT["C_b"]) == (SPECIMEN["m_1"], SPECIMEN["k_1"], SPECIMEN["c_1"])
SPECIMEN_ARGS = [f"--set=specimen.{k}={v}" for k, v in SPECIMEN.items()]
NRMSE_TOL = 2e-2

PLANT_COLS = [f"plant.{n}" for n in PLANT_OUT + [PLANT_VELOCITY]]
CTRL_COLS = [f"controller.{n}" for n in CTRL_OUT]
SPEC_COLS = [f"specimen.{n}" for n in SPECIMEN_OUT]
ALL_COLS = PLANT_COLS + CTRL_COLS + SPEC_COLS
A = "plant.table_acceleration"
# The connector values fmpy.ssp records (the SSD's connectors), under the runner's names.
SSP_COLS = ["plant.piston_displacement", "plant.table_acceleration_sensor", "plant.cylinder_pressure",
            "plant.table_acceleration", "plant.table_displacement", "plant.table_velocity",
            "controller.valve_command", "controller.acceleration_reference_used", "specimen.base_force"]

REPORT = {"scenario": {"plant": PLANT3, "specimen": SPECIMEN, "controller": CTRL, "h_s": H, "steps": N}}


@pytest.fixture(scope="module", autouse=True)
def _write_report(report_dir):
    yield
    (report_dir / "three_fmu.json").write_text(json.dumps(REPORT, indent=2, default=str) + "\n")





def _cols(out):
    """cosim.run_closed_loop's dict (with the specimen) under the runner's column names."""
    d = {f"plant.{n}": out[n] for n in PLANT_OUT + [PLANT_VELOCITY]}
    d.update({f"controller.{n}": out[n] for n in CTRL_OUT})
    d.update({f"specimen.{n}": out[n] for n in SPECIMEN_OUT})
    return d


@pytest.fixture(scope="module")
def runner(plant_fmu, controller_fmu, specimen_fmu):
    """runner(master, three) -> columns of `shaketable run` with the specimen FMU
    (three=True) or the built-in 6.6 Hz specimen (three=False)."""
    run = masters.cached_runner(plant_fmu.parent, N + 1, REPORT, "three-fmu-runner-")

    def go(master, three):
        spec = ["--specimen-fmu", *SPECIMEN_ARGS] if three else ["--specimen", "6.6"]
        return run(f"{master}/{'three' if three else 'two'}", [*spec, "--master", master, *RUNNER_ARGS])

    return go


def test_runner_records_the_specimen_and_sets_the_plant_external(runner):
    r = runner("gauss-seidel", True)
    assert set(ALL_COLS) <= set(r), f"missing columns {set(ALL_COLS) - set(r)}"
    assert np.all(np.isfinite(np.stack([r[c] for c in ALL_COLS])))
    # The plant's specimen force is the specimen's base force (set at each point, GS).
    assert np.array_equal(r["plant.specimen_force"], r["specimen.base_force"])
    assert np.max(np.abs(r["specimen.base_force"])) > 100.0, "the specimen barely loads the table"


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_fmpy_three_fmu_master_is_bit_identical_to_the_runner(master, runner, plant_fmu, controller_fmu,
                                                              specimen_fmu):
    r = runner(master, True)
    out = run_closed_loop(plant_fmu, controller_fmu, PLANT3, CTRL, N + 1, master,
                          specimen_path=specimen_fmu, specimen_start=SPECIMEN)
    assert out["warnings"] == ""
    mine = _cols(out)
    cmp = masters.compare(mine, r, ALL_COLS)
    REPORT.setdefault("fmpy_master", {})[master] = {
        "max_rel_diff_table_acceleration": cmp[A]["max_rel_diff"],
        "max_rel_diff_any_column": max(v["max_rel_diff"] for v in cmp.values()),
        "bit_identical_all_columns": all(v["bit_identical"] for v in cmp.values()),
        "loop_wall_s": out["wall_s"],
    }
    assert not masters.outside(cmp), "fmpy (cosim.py) and the runner disagree:\n" + masters.outside(cmp)
    differ = [n for n, v in cmp.items() if not v["bit_identical"]]
    assert not differ, f"within {TOL:g} but not bit-identical in {differ}: the call sequences differ ({master})"


@pytest.fixture(scope="module")
def ssp(plant_fmu, controller_fmu, specimen_fmu):
    try:
        return masters.build_ssp(SSP_NAME, plant_fmu.parent)
    except Exception as e:
        pytest.fail(str(e), pytrace=False)


def test_ssp_carries_the_fmus_and_the_scenario(ssp, plant_fmu, controller_fmu, specimen_fmu):
    import zipfile

    with zipfile.ZipFile(ssp) as z:
        for f in (plant_fmu, controller_fmu, specimen_fmu):
            assert z.read(f"resources/{f.name}") == f.read_bytes(), f"{f.name} in the SSP is not target/fmu's"
    b = masters.ssp_bindings(ssp)
    assert b["plant"] == _enum_values(plant_fmu, PLANT3)
    assert b["specimen"] == _enum_values(specimen_fmu, SPECIMEN)
    assert b["controller"] == _enum_values(controller_fmu, CTRL)


def test_fmpy_ssp_agrees_with_the_runners_jacobi(ssp, runner, plant_fmu, controller_fmu, specimen_fmu):
    """fmpy.ssp row k is t_(k+1) (it records after each step); its parameters
    are the archive's bindings passed as parameter_set (test_masters.py)."""
    from fmpy.ssp.simulation import simulate_ssp

    ps = masters.fmpy_parameter_set(masters.ssp_bindings(ssp))
    t0 = time.perf_counter()
    res = simulate_ssp(str(ssp), stop_time=DURATION, step_size=H, parameter_set=ps)
    wall = time.perf_counter() - t0
    n = min(len(res), N)
    assert n == N, f"fmpy.ssp made {len(res)} steps"
    mine = {c: res[c][:n] for c in SSP_COLS}
    j = runner("jacobi", True)
    cmp = masters.compare(mine, {c: j[c][1:n + 1] for c in SSP_COLS}, SSP_COLS)

    replay = _cols(run_closed_loop(plant_fmu, controller_fmu, PLANT3, CTRL, n + 1, "jacobi",
                                   points=masters.accumulated_points(H, n + 1),
                                   specimen_path=specimen_fmu, specimen_start=SPECIMEN))
    same = masters.compare(mine, {c: replay[c][1:n + 1] for c in SSP_COLS}, SSP_COLS)
    REPORT["fmpy_ssp"] = masters.ssp_verdict(res, wall, cmp, same, A)


def test_three_fmus_reproduce_the_built_in_linear_specimen(runner):
    three, two = runner("gauss-seidel", True), runner("gauss-seidel", False)
    a3, a2 = three[A][:N], two[A][:N]
    nrmse = float(np.linalg.norm(a3 - a2) / np.linalg.norm(a2))
    d3, d2 = three["specimen.base_force"][:N], two["plant.specimen_force"][:N]
    dd = float(np.max(np.abs(d3 - d2)) / np.max(np.abs(d2)))
    REPORT["three_vs_two"] = {"nrmse_table_acceleration": nrmse, "max_abs_dD_over_peak_D": dd}
    assert nrmse < NRMSE_TOL, f"table acceleration NRMSE {nrmse:.3e} (3 FMUs vs built-in linear specimen)"


class _FmuAsPythonSpecimen:
    """Specimen.fmu behind the Python specimen interface (shaketable.specimens):
    each method is the fmi2 call the FMU loop makes in its place."""

    output_names = ("base_force",)

    def __init__(self, path, start):
        self.path, self.start = path, start

    def initialize(self, start_time, stop_time):
        from cosim import Slave

        self.s = Slave(self.path, "specimen")
        self.s.initialize(self.start, start_time, stop_time)

    def set_motion(self, displacement, velocity):
        self.s.fmu.setReal(self.s.vrs(["table_displacement", "table_velocity"]), [displacement, velocity])

    def set_acceleration(self, acceleration):
        self.s.fmu.setReal(self.s.vrs(["table_acceleration"]), [acceleration])

    def base_force(self):
        return self.s.fmu.getReal(self.s.vrs(["base_force"]))[0]

    def outputs(self):
        return (self.base_force(),)

    def step(self, t, h):
        self.s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self):
        self.s.free()


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_python_specimen_loop_makes_the_fmu_loops_calls(master, plant_fmu, controller_fmu, specimen_fmu):
    """A Python specimen (e.g. an OpenSees model) runs in the loop that drives
    Specimen.fmu, its methods in place of the FMU's calls: with Specimen.fmu itself
    behind those methods, every recorded column is bit-identical (1 s)."""
    n = int(round(1.0 / H))
    ref = run_closed_loop(plant_fmu, controller_fmu, PLANT3, CTRL, n, master, specimen_path=specimen_fmu,
                          specimen_start=SPECIMEN)
    py = run_closed_loop(plant_fmu, controller_fmu, PLANT3, CTRL, n, master,
                         specimen=_FmuAsPythonSpecimen(specimen_fmu, SPECIMEN))
    cols = PLANT_OUT + [PLANT_VELOCITY] + CTRL_OUT + SPECIMEN_OUT
    differ = [c for c in cols if not np.array_equal(py[c], ref[c])]
    assert not differ, f"{master}: the Python specimen's loop differs from the FMU's in {differ}"
