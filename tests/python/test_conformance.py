"""FMI 2.0 conformance of the packaged FMUs, checked by independent tools.

- fmpy's ``validate_fmu``: no problem.
- fmu-manipulation-toolbox's ``fmutool -input X.fmu -check`` (headless CLI; its
  XSD and semantic checkers log ``ERROR`` lines and make it exit non-zero): no
  error, and both checkers report success.
- An XSD validation of modelDescription.xml with lxml against the official FMI
  2.0 schema files, which fmpy ships in ``fmpy/schema/fmi2/``.
- A few misuse cases through fmpy (the Rust suite in conformance/ has them all):
  the status, the message and the state afterwards.
- The FMI cross-check artefacts in crosscheck/<id>/: fmpy re-simulates each FMU
  from ``<id>_ref.opt`` with the inputs of ``<id>_in.csv`` and must reproduce
  ``<id>_ref.csv`` (written by the Rust harness as master, see
  conformance/tests/crosscheck.rs) within RelTol of each signal's peak.
"""

import ctypes
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import fmpy
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from contract import assert_valid_against_xsd

ROOT = pathlib.Path(__file__).resolve().parents[2]
CROSSCHECK = ROOT / "crosscheck"
FMUS = ["ShakingTable", "DobController", "Specimen"]


@pytest.fixture(scope="session")
def specimen_fmu():
    """Path of Specimen.fmu."""
    from conftest import _fmu

    return _fmu("Specimen")


@pytest.fixture(params=FMUS)
def fmu(request, plant_fmu, controller_fmu, specimen_fmu):
    return {"ShakingTable": plant_fmu, "DobController": controller_fmu, "Specimen": specimen_fmu}[request.param]


# ---------------------------------------------------------------------------
# Checkers
# ---------------------------------------------------------------------------


def test_fmpy_validate_fmu_finds_no_problem(fmu):
    problems = validate_fmu(str(fmu))
    assert problems == [], f"{fmu.name}: {problems}"


def _fmutool():
    exe = pathlib.Path(sys.executable).parent / "fmutool"
    if not exe.exists():
        pytest.fail("fmutool is not installed: tests/setup-python.sh installs fmu-manipulation-toolbox", pytrace=False)
    return exe


def test_fmu_manipulation_toolbox_check_finds_no_error(fmu):
    run = subprocess.run([str(_fmutool()), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=300)
    out = run.stdout + run.stderr
    errors = [line for line in out.splitlines() if line.startswith("ERROR")]
    assert run.returncode == 0 and not errors, f"fmutool -check {fmu.name} (exit {run.returncode}):\n{out}"
    # Both checkers ran and passed: the XSD check and the semantic check.
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out


def test_model_description_validates_against_the_official_fmi2_xsd(fmu):
    assert_valid_against_xsd(fmu, 2)


# ---------------------------------------------------------------------------
# Misuse through fmpy
# ---------------------------------------------------------------------------


class Captured:
    """fmi2CallbackFunctions whose logger keeps the (formatted) messages."""

    def __init__(self):
        self.messages = []

        def log(env, name, status, category, message):
            self.messages.append((status, message.decode("utf-8", "replace") if message else ""))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        # The FMU calls the logger as printf(format="%s", text): fmpy's C proxy
        # formats the variadic arguments before calling the Python function.
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(self.callbacks))

    def last(self):
        return self.messages[-1][1] if self.messages else ""


def _slave(path, tmp_path, name="misuse"):
    md = read_model_description(str(path))
    d = fmpy.extract(str(path), unzipdir=str(tmp_path / name))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    cap = Captured()
    s.instantiate(callbacks=cap.callbacks)
    return md, s, cap


def _vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def test_do_step_before_initialization_is_refused_and_reset_recovers(fmu, tmp_path):
    md, s, cap = _slave(fmu, tmp_path)
    with pytest.raises(FMICallException):
        s.doStep(0.0, 2e-4)
    assert "fmi2DoStep" in cap.last() and "not allowed" in cap.last() and "Instantiated" in cap.last(), cap.messages
    # Error state: reset brings the instance back; then it simulates.
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    for n in range(5):
        s.doStep(n * 2e-4, 2e-4)
    out = next(v for v in md.modelVariables if v.causality == "output")
    assert math.isfinite(s.getReal([out.valueReference])[0])
    s.terminate()
    s.freeInstance()


def test_non_finite_input_is_refused_with_a_message(fmu, tmp_path):
    md, s, cap = _slave(fmu, tmp_path)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    inp = next(v for v in md.modelVariables if v.causality == "input")
    for x in [float("nan"), float("inf"), -float("inf")]:
        with pytest.raises(FMICallException):
            s.setReal([inp.valueReference], [x])
        assert "fmi2SetReal" in cap.last() and inp.name in cap.last() and "finite" in cap.last(), cap.messages
        # Still readable in the error state, unchanged.
        assert s.getReal([inp.valueReference]) == [0.0]
        s.reset()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
    s.freeInstance()


def test_setting_an_output_and_a_missing_value_reference_are_refused(fmu, tmp_path):
    md, s, cap = _slave(fmu, tmp_path)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    out = next(v for v in md.modelVariables if v.causality == "output")
    with pytest.raises(FMICallException):
        s.setReal([out.valueReference], [1.0])
    assert out.name in cap.last() and "output" in cap.last(), cap.messages
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.getReal([99999])
    assert "99999" in cap.last() and "does not exist" in cap.last(), cap.messages
    s.freeInstance()


def test_wrong_guid_is_refused(fmu, tmp_path):
    md = read_model_description(str(fmu))
    d = fmpy.extract(str(fmu), unzipdir=str(tmp_path / "guid"))
    s = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="guid")
    cap = Captured()
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(callbacks=cap.callbacks)
    assert "fmuGUID" in cap.last() and md.guid in cap.last(), cap.messages
    s.freeLibrary()


def test_step_past_the_stop_time_and_a_wrong_communication_point(fmu, tmp_path):
    md, s, cap = _slave(fmu, tmp_path)
    s.setupExperiment(startTime=0.0, stopTime=1e-3)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.doStep(0.0, 2e-3)
    assert "stop time" in cap.last(), cap.messages
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.doStep(0.5, 2e-4)
    assert "currentCommunicationPoint" in cap.last() and "0.5" in cap.last(), cap.messages
    s.freeInstance()


# ---------------------------------------------------------------------------
# Cross-check artefacts
# ---------------------------------------------------------------------------


def _read_opt(path):
    opt = {}
    for line in path.read_text().splitlines():
        if line.strip():
            key, value = (x.strip() for x in line.split(",", 1))
            opt[key] = float(value)
    return opt


@pytest.mark.parametrize("model", FMUS)
def test_crosscheck_reference_is_reproduced_by_fmpy(model, plant_fmu, controller_fmu, specimen_fmu):
    """fmpy re-simulates from the .opt settings with the _in.csv inputs.

    Tolerance: |y - y_ref| <= RelTol * max|y_ref| for every signal and every
    reference time (RelTol = 1e-6 from the .opt). Both masters run the same
    fixed-step algorithm, so the only differences are in how the inputs are
    interpolated at the grid points (rounding), far below this bound.
    """
    fmu = {"ShakingTable": plant_fmu, "DobController": controller_fmu, "Specimen": specimen_fmu}[model]
    d = CROSSCHECK / model
    opt = _read_opt(d / f"{model}_ref.opt")
    for key in ["StartTime", "StopTime", "StepSize", "RelTol"]:
        assert key in opt, f"{model}_ref.opt has no {key}"
    ref = read_csv(str(d / f"{model}_ref.csv"))
    inputs = read_csv(str(d / f"{model}_in.csv"))
    md = read_model_description(str(fmu))
    declared_inputs = sorted(v.name for v in md.modelVariables if v.causality == "input")
    assert sorted(inputs.dtype.names[1:]) == declared_inputs, "the input file must hold exactly the FMU's inputs"
    assert ref["time"][0] == opt["StartTime"] and math.isclose(ref["time"][-1], opt["StopTime"])
    names = list(ref.dtype.names[1:])
    res = simulate_fmu(
        str(fmu),
        start_time=opt["StartTime"],
        stop_time=opt["StopTime"],
        output_interval=opt["StepSize"],
        relative_tolerance=opt["RelTol"],
        input=inputs,
        output=names,
    )
    assert math.isclose(res["time"][-1], opt["StopTime"])
    for name in names:
        y = np.interp(ref["time"], res["time"], res[name])
        peak = max(np.max(np.abs(ref[name])), 1e-300)
        worst = float(np.max(np.abs(y - ref[name])))
        assert worst <= opt["RelTol"] * peak, f"{model}: {name} differs from the reference by {worst:.3e} (peak {peak:.3e}, RelTol {opt['RelTol']})"
