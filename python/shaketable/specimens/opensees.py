"""An OpenSees model (OpenSeesPy) as a specimen on the shaking table.

You write a function that builds your model with OpenSeesPy, as for any
uniform-excitation analysis: nodes, masses, materials, elements, damping, and
the base node(s) fixed in the direction the table drives. `OpenSees(build,
base_nodes, dof)` then stands where Specimen.fmu stands in the closed loop.

Coupling (held base motion, force back), as Specimen.fmu's: at each
communication point t_n the model is re-anchored on the table's displacement
and velocity (its free nodes move by the error of the table motion that the
integrated accelerations imply), the table's acceleration a_n is applied as a
uniform excitation held over the step (one `pattern UniformExcitation` whose
factor is an OpenSees parameter), OpenSees advances by h with your integrator
in `substeps` equal analysis steps, and the base force is the sum of the base
nodes' reactions (`reactions -dynamic`: element, damping and inertia forces).
The model's displacements are relative to the table. The table holds that
force over the next step: an explicit coupling, first order in h
(docs/opensees.md).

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
    anchor       re-anchor on the table's displacement and velocity at each t_n,
                 as Specimen.fmu does: the model's free nodes are moved (in dof)
                 by the difference between the table motion that the integrated
                 accelerations imply and the table's own. Without it the model
                 follows the sampled accelerations only, which in closed loop
                 (where they jump with the held force) drifts from the table.
                 The implied motion is that of a "ghost" node (tag ghost_tag,
                 a unit mass on no element) added to your model.
    """

    def __init__(self, build, base_nodes, dof=1, *, build_args=None, integrator=("Newmark", 0.5, 0.25),
                 algorithm=("Newton",), test=("NormDispIncr", 1e-12, 50), system=("BandGeneral",),
                 constraints=("Plain",), numberer=("RCM",), substeps=1, record=None, pattern_tag=987_001,
                 series_tag=987_001, parameter_tag=987_001, excitation="parameter", anchor=True,
                 ghost_tag=987_001, name=None):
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
        self.anchor, self.ghost_tag = bool(anchor), int(ghost_tag)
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
        for t in sorted(fixed - set(self.base_nodes)):
            if self.dof in ops.getFixedDOFs(t):
                raise OpenSeesError(f"OpenSees.initialize: node {t} is fixed in dof {self.dof} but not a base node: "
                                    f"it would move with the table without its force reaching it; add it to "
                                    f"base_nodes {list(self.base_nodes)}")
        for node, d in self.record.values():
            if node not in tags:
                raise OpenSeesError(f"OpenSees.initialize: record node {node} is not in the model")
        self._free_nodes = []
        if self.anchor:
            if self.ghost_tag in tags:
                raise OpenSeesError(f"OpenSees.initialize: node {self.ghost_tag} (ghost_tag) is in your model: "
                                    f"pass another ghost_tag")
            self._free_nodes = [t for t in sorted(tags) if t not in self.base_nodes]  # the nodes on the floors
            ndf = ops.getNDF()[0]
            ops.node(self.ghost_tag, *ops.nodeCoord(self.base_nodes[0]))
            ops.mass(self.ghost_tag, *[1.0 if i == self.dof else 0.0 for i in range(1, ndf + 1)])
            if ndf > 1:
                ops.fix(self.ghost_tag, *[0 if i == self.dof else 1 for i in range(1, ndf + 1)])
            self._free_nodes.append(self.ghost_tag)  # it moves with the anchored table too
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
        self._ref = None  # (table displacement, velocity, ghost displacement, velocity) at the last anchoring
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
        """The table's displacement and velocity at t_n: with `anchor`, the
        model's free nodes move by the implied table's error against them."""
        if not (math.isfinite(displacement) and math.isfinite(velocity)):
            raise ValueError(f"OpenSees.set_motion: table_displacement = {displacement}, "
                             f"table_velocity = {velocity}: not finite")
        if not self.anchor:
            return
        ops, g, dof = self._ops, self.ghost_tag, self.dof
        gd, gv = ops.nodeDisp(g, dof), ops.nodeVel(g, dof)
        if self._ref is not None:
            # The ghost moves by minus the implied table's motion (relative coordinates).
            y0, v0, gd0, gv0 = self._ref
            ed, ev = y0 - (gd - gd0) - displacement, v0 - (gv - gv0) - velocity
            if ed != 0.0 or ev != 0.0:
                for node in self._free_nodes:
                    ops.setNodeDisp(node, dof, ops.nodeDisp(node, dof) + ed, "-commit")
                    ops.setNodeVel(node, dof, ops.nodeVel(node, dof) + ev, "-commit")
                ops.domainChange()  # the integrator takes the moved state as its own
                gd, gv = gd + ed, gv + ev
        self._ref = (float(displacement), float(velocity), gd, gv)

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
        """Advance the model from t to t + h, the table's acceleration held."""
        ops = self._ops
        if ops is None or _live is not self:
            raise OpenSeesError(f"OpenSees.step(t = {t}): the specimen is not initialized")
        if not (h > 0.0 and math.isfinite(h)):
            raise ValueError(f"OpenSees.step: communication step h = {h} s must be positive and finite")
        a, m = self._acc_next, self.substeps
        self._apply(a)
        self._analyze(m, h / m, t, h, a)
        self._n += 1
        force = self._base_reaction()
        if not math.isfinite(force):
            raise OpenSeesError(f"OpenSees.step: base force {force} N after communication step n = {self._n - 1}, "
                                f"t = {t + h:.6f} s{self._new_messages()}")
        self._force = force

    def _apply(self, a):
        """The excitation -M r a on the model (r: ones in dof)."""
        if a == self._acc:
            return
        ops = self._ops
        if self.excitation == "parameter":
            ops.updateParameter(self.parameter_tag, a)  # the pattern's scale factor
        else:
            if self._acc is not None:
                ops.remove("loadPattern", self.pattern_tag)
                ops.remove("timeSeries", self.series_tag)
            ops.timeSeries("Constant", self.series_tag, "-factor", a)
            ops.pattern("UniformExcitation", self.pattern_tag, self.dof, "-accel", self.series_tag)
        self._acc = a

    def _analyze(self, k, dt, t, h, a):
        status = self._ops.analyze(k, dt)
        if status != 0:
            raise OpenSeesError(
                f"OpenSees.step: analyze({k}, {dt:g}) failed (status {status}) in communication step "
                f"n = {self._n}, t = {t:.6f} s -> {t + h:.6f} s, table acceleration {a:.6g} m/s2"
                f"{self._new_messages()}")

    # ---- analysis helpers --------------------------------------------------
    def modal_frequencies(self, n_modes, solver="-fullGenLapack"):
        """The first n_modes natural frequencies [Hz] of the fixed-base model (eigen)."""
        ops = self._ops
        if ops is None or _live is not self:
            raise OpenSeesError("OpenSees.modal_frequencies: the specimen is not initialized")
        ghost = 1 if self.anchor else 0  # the ghost node: a free mass, one zero eigenvalue (the lowest)
        lam = ops.eigen(solver, int(n_modes) + ghost)
        if not lam or len(lam) < n_modes + ghost:
            raise OpenSeesError(f"OpenSees.modal_frequencies: eigen returned {lam}{self._new_messages()}")
        return [math.sqrt(max(x, 0.0)) / (2.0 * math.pi) for x in lam[ghost:n_modes + ghost]]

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
