"""A small hand-written FMI 2.0 co-simulation master on top of fmpy.

This is the one implementation: the tests (tests/python/cosim.py) and the
sweep (shaketable.sweep) both import it from here.

- Variables are looked up by name from `fmpy.read_model_description`
  (value references are never hard-coded).
- Communication points are t_n = n*h (never an accumulated sum of h).
- Two masters for the plant/controller loop (docs/model.md#timing-and-discretisation):
  * Gauss-Seidel: plant outputs(t_n) -> controller inputs -> controller
    outputs(t_n) (direct feedthrough) -> plant input -> doStep both. Zero delay.
  * Jacobi: both FMUs' outputs at t_n are read first (the controller's with
    its inputs still those set at t_(n-1)), then all inputs are set, then both
    step. One sample of delay in the controller's feedthrough.
- Optionally a third FMU, the specimen (Specimen.fmu; the plant then has
  specimen_model = external): plant table_displacement, table_velocity,
  table_acceleration -> specimen; specimen base_force -> plant
  specimen_force_external. The call sequence is the Rust runner's
  (runner/src/master.rs), so the two give bit-identical results:
  * Gauss-Seidel: plant outputs -> specimen displacement, velocity -> specimen
    base_force -> plant force -> plant sensor, acceleration and specimen_force
    again (they depend directly on that force) -> specimen acceleration ->
    the controller as above -> doStep plant, controller, specimen.
  * Jacobi: every FMU's outputs as they stand, then every input, then step all.
  Those loops are in specimen_loop.py.
- Or a Python specimen in the specimen's place (shaketable.specimens, e.g. an
  OpenSees model): the same connections, in the same order, through its
  methods set_motion / base_force / set_acceleration / step.
- The plant -> controller connections are the table SENSORS below.
- The step loop calls the FMUs' C functions through ctypes prototypes taking
  plain integer addresses, writing outputs straight into rows of preallocated
  numpy arrays (no per-step Python object churn). The plain fmpy methods cost
  about 5x more per step (measured, see test_closed_loop.py).
"""

import atexit
import ctypes
import os
import shutil
import time as _time
from ctypes import CFUNCTYPE, c_double, c_int, c_size_t, c_uint, c_void_p

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy import calloc, free

try:  # formats the FMU's printf-style messages before they reach Python
    from fmpy.logging import addLoggerProxy
except Exception:  # pragma: no cover - fmpy always ships it on linux64
    addLoggerProxy = None

H = 2e-4  # Ts of Table 2 = communication step of the closed loop (docs/model.md#timing-and-discretisation)

_extracted = {}


def _cleanup():
    for d in _extracted.values():
        shutil.rmtree(d, ignore_errors=True)


atexit.register(_cleanup)


def unzip(path):
    """Extract an FMU once per process."""
    path = str(path)
    if path not in _extracted:
        _extracted[path] = extract(path)
    return _extracted[path]


class LogCapture:
    """fmi2CallbackFunctions whose logger appends (status, category, message)."""

    def __init__(self):
        self.messages = []

        def _log(env, instance_name, status, category, message):
            self.messages.append(
                (
                    int(status),
                    (category or b"").decode("utf-8", "replace"),
                    (message or b"").decode("utf-8", "replace"),
                )
            )

        self._log = _log
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        if addLoggerProxy is not None:
            addLoggerProxy(ctypes.byref(cb))
        self.callbacks = cb

    def text(self, min_status=0):
        return "\n".join(m for s, _, m in self.messages if s >= min_status)

    def clear(self):
        self.messages.clear()


_GETSET = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)
_DOSTEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)


class Slave:
    """One instance of a co-simulation FMU, addressed by variable name."""

    def __init__(self, path, instance_name=None, logging_on=False):
        self.path = str(path)
        self.md = read_model_description(self.path)
        if self.md.fmiVersion != "2.0":
            # This loop calls the FMI 2.0 C API; the native master (shaketable.native) reads either version.
            raise ValueError(f"cosim.Slave: {self.path} is an FMI {self.md.fmiVersion} archive; the Python loop "
                             f"drives FMI 2.0 archives only (master 'native' runs FMI 3.0 ones too)")
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.enums = {t.name: t for t in self.md.typeDefinitions}
        self.log = LogCapture()
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=unzip(self.path),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name or self.md.coSimulation.modelIdentifier,
        )
        self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging_on)
        self._raw = {}

    # ---- variables -------------------------------------------------------
    def vr(self, name):
        try:
            return self.vars[name].valueReference
        except KeyError:
            raise KeyError(f"{self.md.modelName} has no variable named {name!r}") from None

    def vrs(self, names):
        return [self.vr(n) for n in names]

    def enum_value(self, name, item):
        v = self.vars[name]
        t = self.enums[v.declaredType.name]
        for it in t.items:
            if it.name == item:
                return int(it.value)
        raise KeyError(f"{item!r} is not an item of {t.name}")

    def set(self, values):
        """Set values by name; Enumeration values may be given as item names."""
        for name, x in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(x)])
            elif v.type in ("Integer", "Enumeration"):
                if isinstance(x, str):
                    x = self.enum_value(name, x)
                self.fmu.setInteger([v.valueReference], [int(x)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(x)])
            else:
                self.fmu.setString([v.valueReference], [str(x)])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type in ("Integer", "Enumeration"):
            return self.fmu.getInteger([v.valueReference])[0]
        if v.type == "Boolean":
            return self.fmu.getBoolean([v.valueReference])[0]
        return self.fmu.getString([v.valueReference])[0]

    def get_reals(self, names):
        return np.array(self.fmu.getReal(self.vrs(names)))

    # ---- life cycle ------------------------------------------------------
    def initialize(self, start_values=None, start_time=0.0, stop_time=None):
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.set(start_values or {})
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def free(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass
        try:
            self.fmu.freeLibrary()
        except Exception:
            pass

    # ---- fast path -------------------------------------------------------
    def raw(self, fname, proto):
        """The C function `fname` with an integer-address prototype."""
        if fname not in self._raw:
            addr = ctypes.cast(getattr(self.fmu.dll, fname), c_void_p).value
            self._raw[fname] = proto(addr)
        return self._raw[fname]

    def vr_array(self, names):
        arr = (c_uint * len(names))(*self.vrs(names))
        return arr


# The plant -> controller connections: (plant output, controller input, whether
# the output depends directly on the plant's specimen_force_external). They are
# the connections of ssp/ThreeFmu/SystemStructure.ssd, which the Rust runner
# compiles in; an installed package cannot read ssp/, so this is a copy, and
# tests/python/test_ssp.py checks it against both SSDs (and the flags against
# the plant's ModelStructure). Those that depend on the force must be adjacent
# here (with a specimen, the Gauss-Seidel loop reads them again, in one call,
# after setting the force).
SENSORS = [
    ("piston_displacement", "piston_displacement", False),
    ("table_acceleration_sensor", "table_acceleration", True),
    # The load cell: always connected; only compensator = load_cell reads it.
    ("specimen_force_sensor", "specimen_force_measured", True),
    ("cylinder_pressure", "cylinder_pressure", False),
]
# Columns recorded in closed loop. The first plant columns are, in this order,
# the controller's sensor inputs, so one buffer row feeds both calls.
PLANT_OUT = [p for p, _, _ in SENSORS] + ["table_acceleration", "specimen_force", "table_displacement"]
CTRL_SENSORS = [c for _, c, _ in SENSORS]
FORCE_FED_SENSORS = [p for p, _, fed in SENSORS if fed]
# valve_command first: its cell feeds the plant's input.
CTRL_OUT = [
    "valve_command",
    "disturbance_estimate",
    "acceleration_reference_used",
    "dob_command",
    "displacement_reference",
]


def _addr(p):
    """fmpy keeps the instance pointer as int (c_void_p restype) or c_void_p."""
    return p.value if isinstance(p, c_void_p) else int(p)


def _check(status, where, slaves, n):
    if status > 1:
        msgs = "\n".join(s.log.text(min_status=2) for s in slaves)
        raise RuntimeError(f"{where} failed at step n = {n} (t = {n * H:.4f} s): {msgs}")


# With a specimen: the table's motion into it (plant output, specimen input) and its base force into the
# plant (specimen output, plant input): the ThreeFmu SSD's specimen connections (tests/python/test_ssp.py).
SPECIMEN_MOTION = [("table_displacement", "table_displacement"), ("table_velocity", "table_velocity"),
                   ("table_acceleration", "table_acceleration")]
SPECIMEN_FORCE = ("base_force", "specimen_force_external")
# The plant's extra output (after PLANT_OUT) and the specimen's outputs.
PLANT_VELOCITY = SPECIMEN_MOTION[1][0]
SPECIMEN_OUT = [SPECIMEN_FORCE[0]]


def run_closed_loop(plant_path, ctrl_path, plant_start, ctrl_start, n_steps, master="gauss-seidel", h=H,
                    points=None, step_sizes=None, specimen_path=None, specimen_start=None, specimen=None):
    """Plant + controller (+ specimen) for n_steps communication steps of h.

    `specimen_path`, if given, is a third FMU (Specimen.fmu) started with
    `specimen_start`; `plant_start` should then set specimen_model = external.
    The result then also has 'table_velocity' (plant) and 'base_force'
    (specimen).

    `specimen` may be given instead: a Specimen.fmu path (as `specimen_path`)
    or a Python specimen object with Specimen.fmu's interface
    (shaketable.specimens, e.g. an OpenSees model), called in the same order
    as the FMU. The result then has 'base_force' and the specimen's other
    `output_names`. The object is initialized here and freed at the end.

    `points` and `step_sizes`, if given, are the communication points t_n and
    step sizes h_n (n = 0..n_steps-1) passed to fmi2DoStep instead of n*h and
    h. Other masters round them differently (an accumulated t += h; integer
    nanoseconds with h_n = t_(n+1) - t_n), and test_masters.py replays their
    exact sequence.

    Returns a dict: one array per recorded variable (values at t_n, n = 0..n_steps-1),
    't', and 'wall_s' (seconds spent in the step loop).
    """
    if master not in ("gauss-seidel", "jacobi"):
        raise ValueError(master)
    points = [n * h for n in range(n_steps)] if points is None else [float(t) for t in points]
    sizes = [h] * n_steps if step_sizes is None else [float(x) for x in step_sizes]
    if len(points) != n_steps or len(sizes) != n_steps:
        raise ValueError(f"{len(points)} communication points and {len(sizes)} step sizes for {n_steps} steps")
    if specimen is not None and specimen_path is not None:
        raise ValueError("run_closed_loop: give specimen or specimen_path, not both")
    if isinstance(specimen, (str, os.PathLike)):
        specimen_path, specimen = specimen, None
    if specimen is not None and specimen_start is not None:
        raise ValueError("run_closed_loop: specimen_start is for a specimen FMU; build the Python specimen "
                         f"{specimen!r} with its parameters instead")
    plant = Slave(plant_path, "plant")
    ctrl = Slave(ctrl_path, "controller")
    spec = Slave(specimen_path, "specimen") if specimen_path is not None else None
    plant_out = PLANT_OUT + ([PLANT_VELOCITY] if spec or specimen is not None else [])
    try:
        stop = n_steps * h
        plant.initialize(plant_start, 0.0, stop)
        ctrl.initialize(ctrl_start, 0.0, stop)
        if spec:
            spec.initialize(specimen_start, 0.0, stop)
        if specimen is not None:
            specimen.initialize(0.0, stop)

        P = np.zeros((n_steps, len(plant_out)))
        C = np.zeros((n_steps, len(CTRL_OUT)))
        np_, nc, ns_ = len(plant_out), len(CTRL_OUT), len(CTRL_SENSORS)
        pvr = plant.vr_array(plant_out)
        pin = plant.vr_array(["valve_command"])
        cin = ctrl.vr_array(CTRL_SENSORS)
        cvr = ctrl.vr_array(CTRL_OUT)
        pvr_a, pin_a = ctypes.addressof(pvr), ctypes.addressof(pin)
        cin_a, cvr_a = ctypes.addressof(cin), ctypes.addressof(cvr)
        pc, cc = _addr(plant.fmu.component), _addr(ctrl.fmu.component)

        p_get = plant.raw("fmi2GetReal", _GETSET)
        p_set = plant.raw("fmi2SetReal", _GETSET)
        p_step = plant.raw("fmi2DoStep", _DOSTEP)
        c_get = ctrl.raw("fmi2GetReal", _GETSET)
        c_set = ctrl.raw("fmi2SetReal", _GETSET)
        c_step = ctrl.raw("fmi2DoStep", _DOSTEP)

        pbase, cbase = P.ctypes.data, C.ctypes.data
        prow, crow = 8 * np_, 8 * nc
        slaves = (plant, ctrl)
        if spec or specimen is not None:
            from . import specimen_loop

            if spec:
                return specimen_loop.run_fmu(plant, ctrl, spec, plant_out, P, C, points, sizes, master)
            return specimen_loop.run_python(plant, ctrl, specimen, plant_out, P, C, points, sizes, master)
        t0 = _time.perf_counter()
        if master == "gauss-seidel":
            for n in range(n_steps):
                t, hn = points[n], sizes[n]
                pa = pbase + n * prow
                ca = cbase + n * crow
                s = p_get(pc, pvr_a, np_, pa)          # plant outputs at t_n
                s |= c_set(cc, cin_a, ns_, pa)         # -> controller sensors
                s |= c_get(cc, cvr_a, nc, ca)          # controller outputs at t_n
                s |= p_set(pc, pin_a, 1, ca)           # valve_command -> plant
                s |= p_step(pc, t, hn, 1)
                s |= c_step(cc, t, hn, 1)
                if s > 1:
                    _check(s, "Gauss-Seidel step", slaves, n)
        else:
            for n in range(n_steps):
                t, hn = points[n], sizes[n]
                pa = pbase + n * prow
                ca = cbase + n * crow
                s = p_get(pc, pvr_a, np_, pa)          # plant outputs at t_n
                s |= c_get(cc, cvr_a, nc, ca)          # controller outputs at t_n (inputs of t_(n-1))
                s |= c_set(cc, cin_a, ns_, pa)
                s |= p_set(pc, pin_a, 1, ca)
                s |= p_step(pc, t, hn, 1)
                s |= c_step(cc, t, hn, 1)
                if s > 1:
                    _check(s, "Jacobi step", slaves, n)
        wall = _time.perf_counter() - t0
        out = {name: P[:, i].copy() for i, name in enumerate(PLANT_OUT)}
        out.update({name: C[:, i].copy() for i, name in enumerate(CTRL_OUT)})
        out["t"] = np.array(points)
        out["wall_s"] = wall
        out["warnings"] = plant.log.text(1) + ctrl.log.text(1)
        return out
    finally:
        plant.free()
        ctrl.free()
        if spec:
            spec.free()
        if specimen is not None:
            specimen.free()


def run_open_loop(plant_path, start_values, valve_command, h, n_steps, outputs):
    """Plant alone, valve_command held (set once before the first step).

    Returns an array (n_steps+1, len(outputs)) of the outputs at t_n = n*h, n = 0..n_steps.
    """
    plant = Slave(plant_path, "plant")
    try:
        plant.initialize(start_values, 0.0, n_steps * h)
        plant.set({"valve_command": valve_command})
        vrs = plant.vrs(outputs)
        rec = np.zeros((n_steps + 1, len(outputs)))
        rec[0] = plant.fmu.getReal(vrs)
        for n in range(n_steps):
            plant.fmu.doStep(currentCommunicationPoint=n * h, communicationStepSize=h)
            rec[n + 1] = plant.fmu.getReal(vrs)
        return rec
    finally:
        plant.free()


def run_controller_alone(ctrl_path, start_values, n_steps, outputs, slave=None, h=H):
    """The controller with its sensor inputs left at 0: outputs at t_n, n = 0..n_steps-1.

    With `slave` (an instantiated Slave) that instance is initialized and used
    (and not freed), so a test can reset it and run it again.
    """
    own = slave is None
    c = Slave(ctrl_path, "controller") if own else slave
    try:
        c.initialize(start_values, 0.0, n_steps * h)
        rec = np.zeros((n_steps, len(outputs)))
        vr = c.vr_array(outputs)
        vr_a, k = ctypes.addressof(vr), len(outputs)
        cc = _addr(c.fmu.component)
        get = c.raw("fmi2GetReal", _GETSET)
        step = c.raw("fmi2DoStep", _DOSTEP)
        base, row = rec.ctypes.data, 8 * k
        for n in range(n_steps):
            s = get(cc, vr_a, k, base + n * row)
            s |= step(cc, n * h, h, 1)
            if s > 1:
                _check(s, "controller step", (c,), n)
        return rec
    finally:
        if own:
            c.free()
