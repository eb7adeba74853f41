"""The FMI 3.0 variants in target/fmu/fmi3/: the checkers, the closed loop
against the FMI 2.0 one, and misuse of the FMI 3.0 API.

- fmpy's validate_fmu and the official FMI 3.0 XSD (fmpy ships it in
  fmpy/schema/fmi3/) find no problem in any of the three archives.
- Plant and controller, coupled through FMI 3.0 (fmpy's FMU3Slave), give
  results bit-identical to the FMI 2.0 closed loop: both variants run one
  model code on one variable table, with the same calls in the same order,
  so any difference at all is a bug (no tolerance).
- Calls out of the standard's state machine, NULL pointers and wrong types
  are fmi3Error with a message naming the function.
"""

import ctypes
import pathlib
import zipfile

import numpy as np
import pytest

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, _fmu
from contract import assert_valid_against_xsd
from cosim import CTRL_OUT, CTRL_SENSORS, H, PLANT_OUT, run_closed_loop

NAMES = ["ShakingTable", "DobController", "Specimen"]
FMI3_DIR = FMU_DIR / "fmi3"
# Two seconds of the closed loop at the paper's Ts = 0.2 ms.
N_STEPS = 10_000


def _fmu3(name):
    path = FMI3_DIR / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo run --release -p packaging`", pytrace=False)
    return path


@pytest.fixture(params=NAMES)
def fmu3(request):
    return _fmu3(request.param)


def test_fmpy_validate_fmu_finds_no_problem(fmu3):
    assert validate_fmu(str(fmu3)) == []


def test_model_description_validates_against_the_official_fmi3_xsd(fmu3):
    assert_valid_against_xsd(fmu3, 3)


def test_archive_layout_and_the_same_table_as_fmi2(fmu3):
    """Same name, FMI 3.0 platform folder, FMI 3.0 exports only, and the
    FMI 2.0 variables (plus FMI 3.0's independent `time`) with the same value
    references and the GUID as instantiationToken."""
    name = fmu3.stem
    with zipfile.ZipFile(fmu3) as z:
        names = z.namelist()
    assert f"binaries/x86_64-linux/{name}.so" in names
    assert not any(n.startswith("binaries/linux64/") for n in names)
    md3 = read_model_description(str(fmu3))
    md2 = read_model_description(str(_fmu(name)))
    assert md3.fmiVersion == "3.0" and md2.fmiVersion == "2.0"
    assert md3.instantiationToken == md2.guid
    v2 = {v.name: v.valueReference for v in md2.modelVariables}
    v3 = {v.name: v.valueReference for v in md3.modelVariables}
    assert v3.pop("time") == max(v2.values()) + 1
    assert v3 == v2
    # What tools show a user is the same: units with their display units, each variable's unit, displayUnit,
    # min and max.
    units = lambda md: {u.name: [(d.name, d.factor) for d in u.displayUnits] for u in md.unitDefinitions}
    assert units(md3) == units(md2) and any(units(md3).values())
    shown = lambda md: {v.name: (v.unit, v.displayUnit, v.min, v.max) for v in md.modelVariables if v.name != "time"}
    assert shown(md3) == shown(md2)
    assert any(d for _, d, _, _ in shown(md3).values())
    lib = ctypes.CDLL(str(pathlib.Path(extract(str(fmu3))) / "binaries" / "x86_64-linux" / f"{name}.so"))
    assert hasattr(lib, "fmi3DoStep") and not hasattr(lib, "fmi2DoStep")


class Log:
    """The FMI 3.0 logger: collects (status, message)."""

    def __init__(self):
        self.messages = []

        def log(env, status, category, message):
            self.messages.append((status, message.decode(errors="replace")))

        self.callback = log

    def errors(self):
        return "\n".join(m for s, m in self.messages if s >= 3)


def _slave3(name, instance="fmi3"):
    path = _fmu3(name)
    md = read_model_description(str(path))
    fmu = FMU3Slave(
        guid=md.instantiationToken,
        unzipDirectory=extract(str(path)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=instance,
    )
    log = Log()
    fmu.instantiate(logMessage=log.callback)
    return fmu, md, log


def _vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def test_closed_loop_through_fmi3_is_bit_identical_to_fmi2():
    ref = run_closed_loop(_fmu("ShakingTable"), _fmu("DobController"), {}, {}, N_STEPS, master="gauss-seidel")
    plant, pmd, plog = _slave3("ShakingTable", "plant")
    ctrl, cmd, clog = _slave3("DobController", "controller")
    stop = N_STEPS * H
    for f in (plant, ctrl):
        f.enterInitializationMode(startTime=0.0, stopTime=stop)
        f.exitInitializationMode()
    pvr = [_vr(pmd, n) for n in PLANT_OUT]
    cin = [_vr(cmd, n) for n in CTRL_SENSORS]
    cvr = [_vr(cmd, n) for n in CTRL_OUT]
    valve = [_vr(pmd, "valve_command")]
    P = np.zeros((N_STEPS, len(pvr)))
    C = np.zeros((N_STEPS, len(cvr)))
    # The FMI 2.0 master's order: plant outputs -> controller sensors,
    # controller outputs -> valve command, step the plant, then the controller.
    for n in range(N_STEPS):
        t = n * H
        P[n] = plant.getFloat64(pvr)
        ctrl.setFloat64(cin, list(P[n, : len(cin)]))
        C[n] = ctrl.getFloat64(cvr)
        plant.setFloat64(valve, [C[n, 0]])
        assert plant.doStep(t, H) == (False, False, False, t + H)
        ctrl.doStep(t, H)
    for f in (plant, ctrl):
        f.terminate()
        f.freeInstance()
    assert plog.errors() == "" and clog.errors() == ""
    for i, name in enumerate(PLANT_OUT):
        assert np.array_equal(P[:, i], ref[name]), f"plant output {name} differs between FMI 3.0 and FMI 2.0"
    for i, name in enumerate(CTRL_OUT):
        assert np.array_equal(C[:, i], ref[name]), f"controller output {name} differs between FMI 3.0 and FMI 2.0"
    # Not a vacuous comparison: the loop moved the table.
    assert np.max(np.abs(P[:, PLANT_OUT.index("table_displacement")])) > 0.0


def test_serialized_state_resumes_bit_identically():
    """Serialize after 100 steps, run 100 more, deserialize into a fresh
    instance and run the same 100: the same bits (one code path, no tolerance)."""
    fmu, md, log = _slave3("ShakingTable")
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    vr = [_vr(md, n) for n in PLANT_OUT]
    valve = [_vr(md, "valve_command")]
    for n in range(100):
        fmu.setFloat64(valve, [0.1])
        fmu.doStep(n * H, H)
    data = fmu.serializeFMUState(fmu.getFMUState())

    def run(f):
        out = []
        for n in range(100, 200):
            f.setFloat64(valve, [0.1])
            f.doStep(n * H, H)
            out.append(f.getFloat64(vr))
        return np.array(out)

    first = run(fmu)
    other, _, log2 = _slave3("ShakingTable", "restored")
    other.setFMUState(other.deserializeFMUState(data))
    assert np.array_equal(run(other), first)
    assert log.errors() == "" and log2.errors() == ""


def test_enumerations_are_int64_and_integers_int32():
    fmu, md, log = _slave3("DobController")
    enum = next(v for v in md.modelVariables if v.type == "Enumeration")
    integer = next(v for v in md.modelVariables if v.type == "Int32")
    fmu.enterInitializationMode()
    assert fmu.getInt64([enum.valueReference]) == [int(enum.start)]
    assert fmu.getInt32([integer.valueReference]) == [int(integer.start)]
    with pytest.raises(FMICallException):
        fmu.getInt32([enum.valueReference])
    assert f"{enum.name} (value reference {enum.valueReference}) is an enumeration, accessed with fmi3GetInt64" in log.errors()


def test_do_step_before_initialization_is_refused_and_reset_recovers():
    fmu, md, log = _slave3("ShakingTable")
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, H)
    assert "fmi3DoStep is not allowed in state Instantiated (allowed in: StepMode)" in log.errors()
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, H)


def test_null_pointers_and_bad_calls_are_refused_with_messages():
    fmu, md, log = _slave3("ShakingTable")
    lib, c = fmu.dll, fmu.component
    vr = (ctypes.c_uint32 * 1)(_vr(md, "valve_command"))
    get = lib.fmi3GetFloat64
    get.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
    get.restype = ctypes.c_int
    fmu.enterInitializationMode()
    assert get(c, vr, 1, None, 1) == 3  # fmi3Error
    assert "fmi3GetFloat64: values is NULL but nValueReferences = 1" in log.errors()
    fmu.reset()
    out = (ctypes.c_double * 2)()
    fmu.enterInitializationMode()
    assert get(c, vr, 1, out, 2) == 3
    assert "fmi3GetFloat64: nValues = 2, but nValueReferences = 1" in log.errors()
    fmu.reset()
    step = lib.fmi3DoStep
    step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool] + [ctypes.c_void_p] * 4
    step.restype = ctypes.c_int
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    flag = ctypes.c_bool()
    assert step(c, 0.0, H, True, ctypes.byref(flag), ctypes.byref(flag), None, None) == 3
    assert "fmi3DoStep: earlyReturn is NULL" in log.errors()
    fmu.reset()
    with pytest.raises(FMICallException):
        fmu.setFloat64([_vr(md, "time")], [1.0])
    assert "is the independent variable and cannot be set" in log.errors()
    fmu.reset()
    with pytest.raises(FMICallException):
        fmu.enterEventMode()
    assert "fmi3EnterEventMode is not supported" in log.errors()
    # A misuse message speaks FMI 3.0: no FMI 2.0 name leaks through.
    assert "fmi2" not in log.errors()
    assert get(None, vr, 1, out, 1) == 3


def test_wrong_instantiation_token_is_refused():
    path = _fmu3("Specimen")
    md = read_model_description(str(path))
    fmu = FMU3Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="wrong")
    log = Log()
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(logMessage=log.callback)
    assert "fmi3InstantiateCoSimulation: instantiationToken = {00000000" in log.errors()


def test_the_docs_example_runs():
    """docs/interface.md's FMI 3.0 block, as written (from the repository
    root), then one step: the instance it leaves is in Step Mode."""
    import os
    import re

    root = pathlib.Path(__file__).resolve().parents[2]
    text = (root / "docs" / "interface.md").read_text()
    code = re.search(r"## FMI 3.0 variants\n.*?```python\n(.*?)```", text, re.S).group(1)
    env = {}
    cwd = pathlib.Path.cwd()
    try:
        os.chdir(root)
        exec(code, env)
    finally:
        os.chdir(cwd)
    fmu = env["fmu"]
    assert fmu.doStep(0.0, H) == (False, False, False, H)
    fmu.terminate()
    fmu.freeInstance()


def test_each_page_example_runs_through_fmi3(fmu3, tmp_path):
    """documentation/index.html's fmpy example, rewritten for FMI 3.0 by the
    packaging, runs as written next to a copy of the archive."""
    import html
    import os
    import re
    import shutil

    with zipfile.ZipFile(fmu3) as z:
        page = z.read("documentation/index.html").decode()
    code = html.unescape(re.search(r"<pre[^>]*><code>(.*?FMU3Slave.*?)</code></pre>", page, re.S).group(1))
    assert "FMU2Slave" not in code and "setupExperiment" not in code
    shutil.copy(fmu3, tmp_path / fmu3.name)
    cwd = os.getcwd()
    env = {}
    try:
        os.chdir(tmp_path)
        exec(code, env)
    finally:
        os.chdir(cwd)
    assert env["result"]["time"][-1] > 0.0
