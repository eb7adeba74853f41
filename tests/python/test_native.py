"""The native master (shaketable.native: the Rust runner's master through the
shaketable_native extension) against the Python loop (shaketable.cosim).

Both make the same FMI calls, in the same order, on the same FMU binaries,
with the same parameter values and t_n = n*h: every recorded column must be
equal bit for bit (np.array_equal, no tolerance). Then the fallback: with the
extension not importable, a sweep task runs the Python loop and says so.

The extension is built and installed by tests/setup-python.sh; where it could
not be built (the setup printed a warning) the comparisons skip, saying why,
and the fallback tests still run. The module takes a few seconds (2 s runs).
"""

import importlib
import sys

import numpy as np
import pytest

from shaketable import cosim, native, runs, sweep
from shaketable.fmus import FmuBlob
from shaketable.runs import Run

# The runs' signal is 7 s (a Run's shortest: one Welch segment); 2 s of it are compared.
DURATION = 7.0
N = int(round(2.0 / cosim.H))
# Bare table without compensation; Table 1's 3.86 Hz specimen with the DOB;
# the 13.2 Hz one with the load cell compensator (the load cell's column in use).
POINTS = [
    Run(duration_s=DURATION, compensator="none"),
    Run(f_hz=3.86, mass_ratio=590.0 / 2700.0, zeta=0.001, duration_s=DURATION, compensator="dob"),
    Run(f_hz=13.2, mass_ratio=590.0 / 2700.0, zeta=0.001, duration_s=DURATION, compensator="load_cell"),
]
COLUMNS = cosim.PLANT_OUT + cosim.CTRL_OUT

needs_native = pytest.mark.skipif(not native.available(), reason=f"{native.UNAVAILABLE} (tests/setup-python.sh "
                                                                 f"builds it with maturin; see its warning)")


def _pair(plant_fmu, controller_fmu, run, master="gauss-seidel"):
    args = (plant_fmu, controller_fmu, run.plant_start(), run.ctrl_start(), N)
    return cosim.run_closed_loop(*args, master=master), native.run_closed_loop(*args, master=master)


@needs_native
@pytest.mark.parametrize("run", POINTS, ids=lambda r: r.key)
def test_bit_identical_to_python_loop(plant_fmu, controller_fmu, run):
    py, nat = _pair(plant_fmu, controller_fmu, run)
    for name in COLUMNS + ["t"]:
        assert nat[name].shape == (N,), name
        assert np.array_equal(py[name], nat[name]), (
            f"{name}: max |native - python| = {np.max(np.abs(nat[name] - py[name]))}")
    # The points are not trivial: the table moves, and the load cell reads a force.
    assert np.max(np.abs(nat["table_acceleration"])) > 0.1
    if not run.bare:
        assert np.max(np.abs(nat["specimen_force_sensor"])) > 1.0


@needs_native
def test_jacobi_bit_identical(plant_fmu, controller_fmu):
    py, nat = _pair(plant_fmu, controller_fmu, POINTS[1], master="jacobi")
    assert all(np.array_equal(py[c], nat[c]) for c in COLUMNS)
    # Jacobi is a different loop: one sample of delay (so the comparison above is not GS twice).
    gs = native.run_closed_loop(plant_fmu, controller_fmu, POINTS[1].plant_start(), POINTS[1].ctrl_start(), N)
    assert not np.array_equal(gs["valve_command"], nat["valve_command"])


@needs_native
def test_record_keeps_the_columns_asked_for_bit_for_bit(plant_fmu, controller_fmu):
    """`record` changes what is kept, not what is stepped: its columns are the full run's."""
    args = (plant_fmu, controller_fmu, POINTS[1].plant_start(), POINTS[1].ctrl_start(), N)
    full = native.run_closed_loop(*args)
    kept = native.run_closed_loop(*args, record=runs.USED)
    assert set(kept) - {"t", "wall_s", "warnings"} == set(runs.USED)
    for name in runs.USED:
        assert np.array_equal(kept[name], full[name]), name
    with pytest.raises(ValueError, match=r'record: "table_jerk" is not a recorded variable \(recorded: .*valve_command'):
        native.run_closed_loop(*args, record=["valve_command", "table_jerk"])
    with pytest.raises(ValueError, match=r'record: "valve_command" is named twice'):
        native.run_closed_loop(*args, record=["valve_command", "valve_command"])


@needs_native
def test_fmi3_archives_by_path_give_the_fmi2_run_bit_for_bit(plant_fmu, controller_fmu):
    """The native master takes the FMI 3.0 archives (target/fmu/fmi3/) by their paths: it reads the version from
    each modelDescription.xml. Same models, same calls: the same bits."""
    fmi3 = plant_fmu.parent / "fmi3"
    start = {"specimen_model": "linear", "K_b": 1.0e6}
    a = native.run_closed_loop(plant_fmu, controller_fmu, start, {"dob_enabled": True}, N)
    b = native.run_closed_loop(fmi3 / plant_fmu.name, fmi3 / controller_fmu.name, start, {"dob_enabled": True}, N)
    for name in COLUMNS:
        assert np.array_equal(a[name], b[name]), name


def test_the_python_loop_refuses_an_fmi3_archive_by_name(plant_fmu):
    path = plant_fmu.parent / "fmi3" / plant_fmu.name
    with pytest.raises(ValueError, match=r"is an FMI 3\.0 archive; the Python loop drives FMI 2\.0 archives only"):
        cosim.Slave(path)


@needs_native
def test_errors_are_exceptions_with_the_masters_message(plant_fmu, controller_fmu):
    with pytest.raises(RuntimeError, match=r'run_closed_loop: .*ShakingTable has no variable named "K_bx"'):
        native.run_closed_loop(plant_fmu, controller_fmu, {"K_bx": 1.0}, {}, 10)
    with pytest.raises(RuntimeError, match=r"compensator.*not an item"):
        native.run_closed_loop(plant_fmu, controller_fmu, {}, {"compensator": "magic"}, 10)
    with pytest.raises(ValueError, match=r'master = "leapfrog"'):
        native.run_closed_loop(plant_fmu, controller_fmu, {}, {}, 10, master="leapfrog")
    with pytest.raises(ValueError, match=r"n_steps = 0"):
        native.run_closed_loop(plant_fmu, controller_fmu, {}, {}, 0)
    with pytest.raises(ValueError, match=r"h = -0.0002"):
        native.run_closed_loop(plant_fmu, controller_fmu, {}, {}, 10, h=-2e-4)
    with pytest.raises(TypeError, match=r"parameter K_b = \[1\] is a list"):
        native.run_closed_loop(plant_fmu, controller_fmu, {"K_b": [1]}, {}, 10)
    with pytest.raises(RuntimeError, match=r"plant = .*nowhere.fmu.* is not a file"):
        native.run_closed_loop("/nowhere.fmu", controller_fmu, {}, {}, 10)


@pytest.fixture
def without_extension(monkeypatch):
    """shaketable.native as on a machine where the wheel could not be built."""
    monkeypatch.setitem(sys.modules, "shaketable_native", None)  # import raises ImportError
    importlib.reload(native)
    assert not native.available()
    yield
    monkeypatch.undo()
    importlib.reload(native)


def test_fallback_runs_the_python_loop(plant_fmu, controller_fmu, without_extension, tmp_path):
    blobs = FmuBlob.from_path(plant_fmu), FmuBlob.from_path(controller_fmu)
    bare = runs.run_bare(*blobs, Run(duration_s=DURATION))
    assert bare["row"]["error"] == "" and bare["row"]["master"] == "python"
    refused = runs.run_bare(*blobs, Run(duration_s=DURATION), master="native")
    assert "shaketable_native is not importable" in refused["row"]["error"]
    res = sweep.run_sweep([Run(f_hz=5.0, mass_ratio=0.1, zeta=0.001, duration_s=DURATION)], tmp_path, *blobs,
                          serial=True, progress=False, plots=False, log=lambda m: None)
    assert list(res.table["master"]) == ["python", "python"]
    assert (res.table["error"] == "").all()
