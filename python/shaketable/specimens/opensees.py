"""An OpenSees model (OpenSeesPy) as a specimen on the shaking table.

You write a function that builds your model with OpenSeesPy, as for any
uniform-excitation analysis: nodes, masses, materials, elements, damping, and
the base node(s) fixed in the direction the table drives. `OpenSees(build,
base_nodes, dof)` then stands where Specimen.fmu stands in the closed loop.

Coupling (held base motion, force back): at each communication point t_n the
table's acceleration a_n is applied to the model as a uniform excitation held
over the step (OpenSees `pattern UniformExcitation` with a `Constant` series of
factor a_n), OpenSees advances by h with your integrator, in `substeps` equal
analysis steps, and the base force is read from the base nodes' reactions
(`reactions -dynamic`: element, damping and inertia forces). The model's
displacements are relative to the table. The table holds that force over
the next step: an explicit coupling, first order in h (docs/opensees.md).

OpenSees has one model per process: only one OpenSees specimen may be live
(initialized and not freed) at a time in a process.
"""

import ctypes
import importlib.util
import math
import os
import sys
import tempfile

_ops = None
_live = None  # the OpenSees specimen that holds this process's OpenSees model


class OpenSeesError(RuntimeError):
    """OpenSees refused a command or a step did not converge."""

    reports_step = True  # its message names the communication step and the time


def import_opensees():
    """The `openseespy.opensees` module, imported once per process.

    On Linux, openseespy's bundled liblapack.so.3 needs the libblas.so.3
    shipped beside it, which the dynamic loader does not look for there
    ("Failed to import openseespy on Linux"): that libblas is loaded first,
    with RTLD_GLOBAL, so that liblapack finds its symbols.
    """
    global _ops
    if _ops is not None:
        return _ops
    hint = "pip install openseespy (or pip install 'shaketable[opensees]')"
    if sys.platform.startswith("linux"):
        spec = importlib.util.find_spec("openseespylinux")
        if spec is None or spec.origin is None:
            raise ImportError(f"OpenSees specimens need openseespy, which is not installed: {hint}")
        blas = os.path.join(os.path.dirname(spec.origin), "lib", "libblas.so.3")
        if os.path.isfile(blas):
            ctypes.CDLL(blas, mode=ctypes.RTLD_GLOBAL)
    try:
        import openseespy.opensees as ops
    except ImportError as e:
        raise ImportError(f"OpenSees specimens need openseespy ({e}): {hint}") from e
    except RuntimeError as e:  # openseespy wraps every load failure in a RuntimeError
        raise ImportError(f"openseespy is installed but its library does not load: {e}") from e
    _ops = ops
    return ops


def _tuple(name, value):
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise TypeError(f"OpenSees: {name} must be a tuple of OpenSees arguments, got {value!r}")
    value = tuple(value)
    if not value or not isinstance(value[0], str):
        raise TypeError(f"OpenSees: {name} must start with the OpenSees type name, got {value!r}")
    return value


class OpenSees:
    """A specimen whose model is built by `build(ops, **build_args)` in OpenSeesPy.

    build        function(ops, **build_args): builds the model with the OpenSeesPy
                 module `ops` (already wiped): masses, elements, damping, and
                 the base nodes fixed in `dof`. It may run a static analysis
                 (gravity) first; end it with ops.loadConst('-time', 0.0).
    base_nodes   tag or tags of the node(s) on the table.
    dof          the degree of freedom the table drives (1 = x).
    integrator, algorithm, test, system, constraints, numberer:
                 the transient analysis, as tuples of OpenSees arguments.
    substeps     OpenSees analysis steps per communication step (>= 1).
    record       {name: (node, dof)}: relative displacements [m] reported
                 after base_force by outputs() (the master records them).
    pattern_tag, series_tag, parameter_tag: tags of the excitation this class
                 owns; keep them out of your model's.
    excitation   how a_n reaches the pattern: "parameter" (one UniformExcitation
                 whose factor is an OpenSees parameter, updated each step) or
                 "recreate" (a new Constant series and pattern each step; slower,
                 the same numbers).
    """

    def __init__(self, build, base_nodes, dof=1, *, build_args=None, integrator=("Newmark", 0.5, 0.25),
                 algorithm=("Newton",), test=("NormDispIncr", 1e-12, 50), system=("BandGeneral",),
                 constraints=("Plain",), numberer=("RCM",), substeps=1, record=None, pattern_tag=987_001,
                 series_tag=987_001, parameter_tag=987_001, excitation="parameter", name=None):
        if not callable(build):
            raise TypeError(f"OpenSees: build must be a function(ops, ...), got {build!r}")
        nodes = (base_nodes,) if isinstance(base_nodes, int) else tuple(base_nodes)
        if not nodes or not all(isinstance(b, int) and not isinstance(b, bool) for b in nodes):
            raise ValueError(f"OpenSees: base_nodes must be a node tag or a non-empty list of tags, got {base_nodes!r}")
        if not isinstance(dof, int) or isinstance(dof, bool) or dof < 1:
            raise ValueError(f"OpenSees: dof must be a degree of freedom >= 1, got {dof!r}")
        if not isinstance(substeps, int) or isinstance(substeps, bool) or substeps < 1:
            raise ValueError(f"OpenSees: substeps must be an integer >= 1, got {substeps!r}")
        self.build, self.build_args = build, dict(build_args or {})
        self.base_nodes, self.dof, self.substeps = nodes, dof, substeps
        self.analysis = [("constraints", _tuple("constraints", constraints)),
                         ("numberer", _tuple("numberer", numberer)), ("system", _tuple("system", system)),
                         ("test", _tuple("test", test)), ("algorithm", _tuple("algorithm", algorithm)),
                         ("integrator", _tuple("integrator", integrator))]
        self.record = dict(record or {})
        for k, nd in self.record.items():
            if not (isinstance(nd, tuple) and len(nd) == 2 and all(isinstance(x, int) for x in nd)):
                raise ValueError(f"OpenSees: record[{k!r}] must be (node, dof), got {nd!r}")
        self.output_names = ("base_force",) + tuple(self.record)
        if excitation not in ("parameter", "recreate"):
            raise ValueError(f"OpenSees: excitation must be 'parameter' or 'recreate', got {excitation!r}")
        self.excitation = excitation
        self.pattern_tag, self.series_tag, self.parameter_tag = int(pattern_tag), int(series_tag), int(parameter_tag)
        self.name = name or getattr(build, "__name__", "opensees")
        self._ops = None
        self._log = None

    def __repr__(self):
        return f"OpenSees({self.name}, base_nodes={self.base_nodes}, dof={self.dof}, substeps={self.substeps})"

    # ---- life cycle ------------------------------------------------------
    def initialize(self, start_time=0.0, stop_time=None):
        """Build the model (OpenSees wiped first) and set up the transient analysis."""
        global _live
        if _live is not None and _live is not self:
            raise OpenSeesError(f"OpenSees.initialize: {_live!r} still holds this process's OpenSees model "
                                f"(one per process): free() it first")
        ops = import_opensees()
        self.free()
        _live = self
        self._ops = ops
        ops.wipe()
        fd, self._log = tempfile.mkstemp(prefix="shaketable-opensees-", suffix=".log")
        os.close(fd)
        ops.logFile(self._log, "-noEcho")  # a failed step quotes OpenSees's messages from here
        self._log_seen = 0
        try:
            self.build(ops, **self.build_args)
        except Exception as e:
            raise OpenSeesError(f"OpenSees.initialize: the build function {self.name} failed: {e}"
                                f"{self._new_messages()}") from e
        tags = set(ops.getNodeTags())
        fixed = set(ops.getFixedNodes())
        for b in self.base_nodes:
            if b not in tags:
                raise OpenSeesError(f"OpenSees.initialize: base node {b} is not in the model (nodes {sorted(tags)})")
            if b not in fixed or self.dof not in ops.getFixedDOFs(b):
                raise OpenSeesError(f"OpenSees.initialize: base node {b} is not fixed in dof {self.dof}: "
                                    f"the table drives it (ops.fix({b}, ...) in the build function)")
        for node, d in self.record.values():
            if node not in tags:
                raise OpenSeesError(f"OpenSees.initialize: record node {node} is not in the model")
        for command, args in self.analysis:
            try:
                getattr(ops, command)(*args)
            except Exception as e:
                raise OpenSeesError(f"OpenSees.initialize: ops.{command}{args} failed: {e}"
                                    f"{self._new_messages()}") from e
        ops.analysis("Transient")
        ops.setTime(float(start_time))
        self._t0 = float(start_time)
        self._acc = None  # the acceleration the excitation pattern carries now
        self._acc_next = 0.0
        if self.excitation == "parameter":
            try:
                ops.timeSeries("Constant", self.series_tag, "-factor", 1.0)
                ops.pattern("UniformExcitation", self.pattern_tag, self.dof, "-accel", self.series_tag)
                ops.parameter(self.parameter_tag, "loadPattern", self.pattern_tag, "factor")
                ops.updateParameter(self.parameter_tag, 0.0)  # the pattern's scale factor: the table at rest
            except Exception as e:
                raise OpenSeesError(f"OpenSees.initialize: the excitation (series, pattern {self.pattern_tag}, "
                                    f"parameter {self.parameter_tag}) failed: {e}{self._new_messages()}") from e
            self._acc = 0.0
        self._n = 0
        self._force = self._base_reaction()

    def free(self):
        """Wipe the OpenSees model (if this specimen holds it) and remove the log."""
        global _live
        if _live is self and self._ops is not None:
            self._ops.wipe()
            _live = None
        if self._log is not None:
            try:
                os.remove(self._log)
            except OSError:
                pass
            self._log = None

    # ---- the specimen protocol ---------------------------------------------
    def set_motion(self, displacement, velocity):
        """The table's displacement and velocity at t_n. The model moves relative
        to the table, so they do not enter it; they are checked."""
        if not (math.isfinite(displacement) and math.isfinite(velocity)):
            raise ValueError(f"OpenSees.set_motion: table_displacement = {displacement}, "
                             f"table_velocity = {velocity}: not finite")

    def set_acceleration(self, acceleration):
        """The table's acceleration at t_n, held over the next step."""
        if not math.isfinite(acceleration):
            raise ValueError(f"OpenSees.set_acceleration: table_acceleration = {acceleration}: not finite")
        self._acc_next = float(acceleration)

    def base_force(self):
        """D [N] at t_n, positive opposing the table's motion."""
        return self._force

    def outputs(self):
        ops = self._ops
        return (self._force,) + tuple(ops.nodeDisp(n, d) for n, d in self.record.values())

    def step(self, t, h):
        """Advance the model from t to t + h with the table's acceleration held."""
        ops = self._ops
        if ops is None or _live is not self:
            raise OpenSeesError(f"OpenSees.step(t = {t}): the specimen is not initialized")
        if not (h > 0.0 and math.isfinite(h)):
            raise ValueError(f"OpenSees.step: communication step h = {h} s must be positive and finite")
        a = self._acc_next
        if a != self._acc and self.excitation == "parameter":
            ops.updateParameter(self.parameter_tag, a)  # the pattern's factor: -M r a applied
            self._acc = a
        elif a != self._acc:
            if self._acc is not None:
                ops.remove("loadPattern", self.pattern_tag)
                ops.remove("timeSeries", self.series_tag)
            ops.timeSeries("Constant", self.series_tag, "-factor", a)
            ops.pattern("UniformExcitation", self.pattern_tag, self.dof, "-accel", self.series_tag)
            self._acc = a
        status = ops.analyze(self.substeps, h / self.substeps)
        if status != 0:
            raise OpenSeesError(
                f"OpenSees.step: analyze({self.substeps}, {h / self.substeps:g}) failed (status {status}) in "
                f"communication step n = {self._n}, t = {t:.6f} s -> {t + h:.6f} s, table acceleration "
                f"{a:.6g} m/s2{self._new_messages()}")
        self._n += 1
        force = self._base_reaction()
        if not math.isfinite(force):
            raise OpenSeesError(f"OpenSees.step: base force {force} N after communication step n = {self._n - 1}, "
                                f"t = {t + h:.6f} s{self._new_messages()}")
        self._force = force

    # ---- analysis helpers --------------------------------------------------
    def modal_frequencies(self, n_modes, solver="-fullGenLapack"):
        """The first n_modes natural frequencies [Hz] of the fixed-base model (eigen)."""
        ops = self._ops
        if ops is None or _live is not self:
            raise OpenSeesError("OpenSees.modal_frequencies: the specimen is not initialized")
        lam = ops.eigen(solver, int(n_modes))
        if not lam or len(lam) < n_modes:
            raise OpenSeesError(f"OpenSees.modal_frequencies: eigen returned {lam}{self._new_messages()}")
        return [math.sqrt(x) / (2.0 * math.pi) for x in lam[:n_modes]]

    def _base_reaction(self):
        ops = self._ops
        ops.reactions("-dynamic")  # element, damping and inertia forces: the force through the base
        return math.fsum(ops.nodeReaction(b, self.dof) for b in self.base_nodes)

    def _new_messages(self):
        """What OpenSees wrote to its log since the last call, as ': ...' (or '')."""
        if not self._log:
            return ""
        try:
            with open(self._log, encoding="utf-8", errors="replace") as fh:
                fh.seek(self._log_seen)
                text = fh.read()
                self._log_seen = fh.tell()
        except OSError:
            return ""
        text = " | ".join(line.strip() for line in text.splitlines() if line.strip())
        return f": OpenSees says: {text[-1500:]}" if text else ": OpenSees printed no message"
