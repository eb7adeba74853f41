"""A small hand-written FMI 2.0 co-simulation master on top of fmpy.

This is the one implementation: the tests (tests/python/cosim.py) and the
sweep (shaketable.sweep) both import it from here.

- Variables are looked up by name from `fmpy.read_model_description`
  (value references are never hard-coded).
- Communication points are t_n = n*h (never an accumulated sum of h).
- Two masters for the plant/controller loop (SPEC.md section 3):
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
- The step loop calls the FMUs' C functions through ctypes prototypes taking
  plain integer addresses, writing outputs straight into rows of preallocated
  numpy arrays (no per-step Python object churn). The plain fmpy methods cost
  about 5x more per step (measured, see test_closed_loop.py).
"""

import atexit
import ctypes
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

H = 2e-4  # Ts of Table 2 = communication step of the closed loop (SPEC section 3)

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


# Columns recorded in closed loop. The first four plant columns are, in this
# order, the controller's sensor inputs, so one buffer row feeds both calls.
# The load cell (specimen_force_sensor) is always connected; only
# compensator = load_cell uses it.
PLANT_OUT = [
    "piston_displacement",
    "table_acceleration_sensor",
    "cylinder_pressure",
    "specimen_force_sensor",
    "table_acceleration",
    "specimen_force",
    "table_displacement",
]
CTRL_SENSORS = ["piston_displacement", "table_acceleration", "cylinder_pressure", "specimen_force_measured"]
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


# With a specimen FMU: the plant's extra output (after PLANT_OUT) and the specimen's outputs.
PLANT_VELOCITY = "table_velocity"
SPECIMEN_OUT = ["base_force"]


def run_closed_loop(plant_path, ctrl_path, plant_start, ctrl_start, n_steps, master="gauss-seidel", h=H,
                    points=None, step_sizes=None, specimen_path=None, specimen_start=None):
    """Plant + controller (+ specimen) for n_steps communication steps of h.

    `specimen_path`, if given, is a third FMU (Specimen.fmu) started with
    `specimen_start`; `plant_start` should then set specimen_model = external.
    The result then also has 'table_velocity' (plant) and 'base_force'
    (specimen).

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
    plant = Slave(plant_path, "plant")
    ctrl = Slave(ctrl_path, "controller")
    spec = Slave(specimen_path, "specimen") if specimen_path is not None else None
    plant_out = PLANT_OUT + ([PLANT_VELOCITY] if spec else [])
    try:
        stop = n_steps * h
        plant.initialize(plant_start, 0.0, stop)
        ctrl.initialize(ctrl_start, 0.0, stop)
        if spec:
            spec.initialize(specimen_start, 0.0, stop)

        P = np.zeros((n_steps, len(plant_out)))
        C = np.zeros((n_steps, len(CTRL_OUT)))
        np_, nc = len(plant_out), len(CTRL_OUT)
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
        if spec:
            return _run_with_specimen(plant, ctrl, spec, plant_out, P, C, points, sizes, master)
        t0 = _time.perf_counter()
        if master == "gauss-seidel":
            for n in range(n_steps):
                t, hn = points[n], sizes[n]
                pa = pbase + n * prow
                ca = cbase + n * crow
                s = p_get(pc, pvr_a, np_, pa)          # plant outputs at t_n
                s |= c_set(cc, cin_a, 4, pa)           # -> controller sensors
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
                s |= c_set(cc, cin_a, 4, pa)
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


def _run_with_specimen(plant, ctrl, spec, plant_out, P, C, points, sizes, master):
    """The loop of run_closed_loop with the specimen FMU (initialized instances)."""
    n_steps = len(points)
    assert plant_out[1] == "table_acceleration_sensor" and plant_out[3:8] == [
        "specimen_force_sensor", "table_acceleration", "specimen_force", "table_displacement", PLANT_VELOCITY]
    S = np.zeros((n_steps, len(SPECIMEN_OUT)))
    np_, nc, ns = P.shape[1], C.shape[1], S.shape[1]
    bufs = {  # keep the arrays alive while their addresses are used
        "pvr": plant.vr_array(plant_out), "pin": plant.vr_array(["valve_command"]),
        "pforce": plant.vr_array(["specimen_force_external"]),
        "psens": plant.vr_array(["table_acceleration_sensor"]),
        "paccf": plant.vr_array(["specimen_force_sensor", "table_acceleration", "specimen_force"]),
        "cin": ctrl.vr_array(CTRL_SENSORS), "cvr": ctrl.vr_array(CTRL_OUT),
        "spos": spec.vr_array(["table_displacement", "table_velocity"]),
        "sacc": spec.vr_array(["table_acceleration"]), "sout": spec.vr_array(SPECIMEN_OUT),
    }
    a = {k: ctypes.addressof(v) for k, v in bufs.items()}
    pvr_a, pin_a, pforce_a, psens_a, paccf_a = a["pvr"], a["pin"], a["pforce"], a["psens"], a["paccf"]
    cin_a, cvr_a, spos_a, sacc_a, sout_a = a["cin"], a["cvr"], a["spos"], a["sacc"], a["sout"]
    pc, cc, sc = _addr(plant.fmu.component), _addr(ctrl.fmu.component), _addr(spec.fmu.component)
    p_get, p_set, p_step = (plant.raw(f, p) for f, p in
                            (("fmi2GetReal", _GETSET), ("fmi2SetReal", _GETSET), ("fmi2DoStep", _DOSTEP)))
    c_get, c_set, c_step = (ctrl.raw(f, p) for f, p in
                            (("fmi2GetReal", _GETSET), ("fmi2SetReal", _GETSET), ("fmi2DoStep", _DOSTEP)))
    s_get, s_set, s_step = (spec.raw(f, p) for f, p in
                            (("fmi2GetReal", _GETSET), ("fmi2SetReal", _GETSET), ("fmi2DoStep", _DOSTEP)))
    pbase, cbase, sbase = P.ctypes.data, C.ctypes.data, S.ctypes.data
    prow, crow, srow = 8 * np_, 8 * nc, 8 * ns
    slaves = (plant, ctrl, spec)
    t0 = _time.perf_counter()
    if master == "gauss-seidel":
        for n in range(n_steps):
            t, hn = points[n], sizes[n]
            pa, ca, sa = pbase + n * prow, cbase + n * crow, sbase + n * srow
            s = p_get(pc, pvr_a, np_, pa)          # plant outputs at t_n
            s |= s_set(sc, spos_a, 2, pa + 48)     # table displacement, velocity -> specimen
            s |= s_get(sc, sout_a, ns, sa)         # base force at t_n
            s |= p_set(pc, pforce_a, 1, sa)        # -> plant specimen_force_external
            s |= p_get(pc, psens_a, 1, pa + 8)     # sensors, acceleration, force again:
            s |= p_get(pc, paccf_a, 3, pa + 24)    # they depend directly on that force
            s |= s_set(sc, sacc_a, 1, pa + 32)     # table acceleration -> specimen
            s |= c_set(cc, cin_a, 4, pa)           # -> controller sensors
            s |= c_get(cc, cvr_a, nc, ca)          # controller outputs at t_n
            s |= p_set(pc, pin_a, 1, ca)           # valve_command -> plant
            s |= p_step(pc, t, hn, 1)
            s |= c_step(cc, t, hn, 1)
            s |= s_step(sc, t, hn, 1)
            if s > 1:
                _check(s, "Gauss-Seidel step", slaves, n)
    else:
        for n in range(n_steps):
            t, hn = points[n], sizes[n]
            pa, ca, sa = pbase + n * prow, cbase + n * crow, sbase + n * srow
            s = p_get(pc, pvr_a, np_, pa)          # every output at t_n, as it stands
            s |= c_get(cc, cvr_a, nc, ca)
            s |= s_get(sc, sout_a, ns, sa)
            s |= s_set(sc, spos_a, 2, pa + 48)     # then every input
            s |= s_set(sc, sacc_a, 1, pa + 32)
            s |= p_set(pc, pforce_a, 1, sa)
            s |= c_set(cc, cin_a, 4, pa)
            s |= p_set(pc, pin_a, 1, ca)
            s |= p_step(pc, t, hn, 1)
            s |= c_step(cc, t, hn, 1)
            s |= s_step(sc, t, hn, 1)
            if s > 1:
                _check(s, "Jacobi step", slaves, n)
    wall = _time.perf_counter() - t0
    out = {name: P[:, i].copy() for i, name in enumerate(plant_out)}
    out.update({name: C[:, i].copy() for i, name in enumerate(CTRL_OUT)})
    out.update({name: S[:, i].copy() for i, name in enumerate(SPECIMEN_OUT)})
    out["t"] = np.array(points)
    out["wall_s"] = wall
    out["warnings"] = plant.log.text(1) + ctrl.log.text(1) + spec.log.text(1)
    return out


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
