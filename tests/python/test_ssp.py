"""Each SSP archive, run in fmpy, runs the scenario its name says, through the parameter set that
ssp/build.py packs and fmpy applies; and ssp/README.md's example runs as written.

fmpy 0.3.32's simulate_ssp applies only its `parameter_set` argument (not the SSD's ParameterBindings),
so build.py writes the bindings as parameters.ssv with names "component.variable". The bindings
themselves are checked against the scenario in test_masters.py (ShakingTableDob) and
test_three_fmu.py (ThreeFmu); here: parameters.ssv holds exactly those bindings, fmpy applies every
one of them, and without it fmpy would run something else.
"""

import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

import cosim
import masters

ROOT = Path(__file__).resolve().parents[2]
NAMES = ["ShakingTableDob", "ThreeFmu"]
H = 2e-4
STOP = 0.6  # s: 3000 steps of fmpy's Python loop, into the reference's 1 s ramp


@pytest.fixture(scope="module")
def built(plant_fmu, controller_fmu, specimen_fmu):
    return {n: masters.build_ssp(n, plant_fmu.parent) for n in NAMES}


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_applies_the_packed_parameter_set(built, name):
    from fmpy.ssp.ssd import read_ssd, read_ssv
    from fmpy.ssp.simulation import simulate_ssp

    path = str(built[name])
    ps = read_ssv(path, resource="parameters.ssv")  # validated against the SSV 1.0 schema
    bindings = masters.ssp_bindings(path)
    want = {f"{c}.{k}": v for c, vals in bindings.items() for k, v in vals.items()}
    assert {p.name: masters._typed(p) for p in ps.parameters} == want
    # The reference lasts as long as the SSD's default experiment: the 40 s signal is not cut.
    stop = float(re.search(r'stopTime="([^"]+)"', zipfile.ZipFile(path).read("SystemStructure.ssd").decode())[1])
    assert want["controller.reference_duration"] == stop == 4.0
    assert read_ssd(path).system.name == name

    run = lambda p: simulate_ssp(path, stop_time=STOP, step_size=H, parameter_set=p)
    res, by_hand, bare = run(ps), run(masters.fmpy_parameter_set(bindings)), run(None)
    cols = [c for c in res.dtype.names if c != "time"]
    # Every binding applied: the same FMI calls as the typed parameter set, so bit for bit.
    assert all(np.array_equal(res[c], by_hand[c]) for c in cols)
    # Without it fmpy runs the start values (40 s signal, no specimen): another trajectory.
    ref = "controller.acceleration_reference_used"
    assert np.max(np.abs(res[ref] - bare[ref])) > 1e-3 * np.max(np.abs(res[ref]))


def _readme_blocks():
    return re.findall(r"```python\n(.*?)```", (ROOT / "ssp" / "README.md").read_text(), re.S)


def test_the_ssp_readme_fmpy_example_runs_as_written(built, monkeypatch):
    code = _readme_blocks()[0]
    assert 'resource="parameters.ssv"' in code and "parameter_set=ps" in code
    monkeypatch.chdir(ROOT)
    env = {}
    exec(code.replace("stop_time=4.0", f"stop_time={STOP}"), env)
    res = env["res"]
    # fmpy adds h to its clock: 3000 sums of 2e-4 may fall short of 0.6 and make one step more.
    assert round(STOP / H) <= len(res) <= round(STOP / H) + 1
    # The 6.6 Hz specimen pushes back on the table (the bare table's force is exactly 0).
    assert np.max(np.abs(res["plant.specimen_force"])) > 0.0


@pytest.mark.parametrize("tool, block, shorten", [
    ("libcosim", 1, ("simulate_until(4 * 10**9)", "simulate_until(6 * 10**8)")),
    ("ecos", 2, ("sim.step(20000)", "sim.step(3000)")),
])
def test_the_ssp_readme_tool_examples_run_as_written(built, tool, block, shorten):
    """In a subprocess, as the tool's own tests do (a native library that aborts takes only that with it),
    with LD_LIBRARY_PATH as the README says for the tbb wheel."""
    why = masters.tool_unavailable(tool)
    if why:
        pytest.skip(why)
    code = _readme_blocks()[block]
    assert shorten[0] in code
    env = dict(os.environ, LD_LIBRARY_PATH=os.path.join(sys.prefix, "lib"))
    r = subprocess.run([sys.executable, "-c", code.replace(*shorten)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]


def _connections(name):
    """(startElement, startConnector, endElement, endConnector) of ssp/<name>'s SSD, in file order."""
    root = ET.parse(ROOT / "ssp" / name / "SystemStructure.ssd").getroot()
    ns = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
    return [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
            for c in root.iter(f"{ns}Connection")]


def test_the_python_master_makes_the_connections_of_the_ssds(plant_fmu):
    from fmpy import read_model_description

    three, two = _connections("ThreeFmu"), _connections("ShakingTableDob")
    # ThreeFmu's SSD is the Rust runner's table (runner/src/coupling.rs); the two-FMU system is it
    # without the specimen, in the same order.
    assert len(three) == 9
    assert two == [c for c in three if "specimen" not in (c[0], c[2])]
    py = [("plant", p, "controller", c) for p, c, _ in cosim.SENSORS]
    py.append(("controller", cosim.CTRL_OUT[0], "plant", "valve_command"))
    assert sorted(py) == sorted(two)
    # The force-fed flags are what the plant's ModelStructure declares.
    md = read_model_description(str(plant_fmu))
    deps = {o.variable.name: {d.name for d in o.dependencies} for o in md.outputs}
    assert {p: fed for p, _, fed in cosim.SENSORS} == {p: "specimen_force_external" in deps[p] for p, _, _ in
                                                          cosim.SENSORS}
