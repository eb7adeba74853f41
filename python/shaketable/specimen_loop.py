"""The step loops of `cosim.run_closed_loop` with a specimen: Specimen.fmu, or a
Python object with its interface (shaketable.specimens).

Both loops make the same connections in the same order:
  * Gauss-Seidel: plant outputs -> specimen displacement, velocity -> specimen
    base_force -> plant specimen_force_external -> the plant's outputs that
    depend directly on that force again (the force-fed sensors, the table
    acceleration and specimen_force) -> specimen acceleration -> the
    controller -> step plant, controller, specimen.
  * Jacobi: every output as it stands, then every input, then step all.
With the FMU, this is the Rust runner's sequence (runner/src/master.rs), call
for call, so the two give bit-identical results. Columns are found by name in
the plant's output row; the connections that are adjacent there are set or
read in one call.
"""

import ctypes
import time as _time

import numpy as np

from .cosim import (_DOSTEP, _GETSET, CTRL_OUT, CTRL_SENSORS, FORCE_FED_SENSORS, PLANT_VELOCITY, SPECIMEN_FORCE,
                    SPECIMEN_MOTION, SPECIMEN_OUT, _addr, _check)


def _offsets(plant_out):
    """Byte offsets of the plant's columns in a row; checks the adjacent pairs the loops rely on."""
    off = {name: 8 * i for i, name in enumerate(plant_out)}
    for a, b in (("table_displacement", PLANT_VELOCITY), ("table_acceleration", "specimen_force")):
        if off[b] != off[a] + 8:
            raise AssertionError(f"plant columns {a}, {b} must be adjacent: {plant_out}")
    fed = [off[n] for n in FORCE_FED_SENSORS]
    if fed != list(range(fed[0], fed[0] + 8 * len(fed), 8)):
        raise AssertionError(f"the force-fed sensors {FORCE_FED_SENSORS} must be adjacent in {plant_out}")
    return off


def _fmus(plant, ctrl, plant_out):
    bufs = {  # keep the arrays alive while their addresses are used
        "pvr": plant.vr_array(plant_out), "pin": plant.vr_array(["valve_command"]),
        "pforce": plant.vr_array([SPECIMEN_FORCE[1]]),
        "psens": plant.vr_array(FORCE_FED_SENSORS),
        "paccf": plant.vr_array(["table_acceleration", "specimen_force"]),
        "cin": ctrl.vr_array(CTRL_SENSORS), "cvr": ctrl.vr_array(CTRL_OUT),
    }
    fns = [plant.raw(f, p) for f, p in (("fmi2GetReal", _GETSET), ("fmi2SetReal", _GETSET), ("fmi2DoStep", _DOSTEP))]
    fns += [ctrl.raw(f, p) for f, p in (("fmi2GetReal", _GETSET), ("fmi2SetReal", _GETSET), ("fmi2DoStep", _DOSTEP))]
    return bufs, fns


def _result(plant_out, P, C, names, S, points, wall, warnings):
    out = {name: P[:, i].copy() for i, name in enumerate(plant_out)}
    out.update({name: C[:, i].copy() for i, name in enumerate(CTRL_OUT)})
    out.update({name: S[:, i].copy() for i, name in enumerate(names)})
    out["t"] = np.array(points)
    out["wall_s"] = wall
    out["warnings"] = warnings
    return out


def run_fmu(plant, ctrl, spec, plant_out, P, C, points, sizes, master):
    """The loop with the specimen FMU (initialized instances)."""
    n_steps = len(points)
    off = _offsets(plant_out)
    S = np.zeros((n_steps, len(SPECIMEN_OUT)))
    np_, nc, ns, nsens, nfed = P.shape[1], C.shape[1], S.shape[1], len(CTRL_SENSORS), len(FORCE_FED_SENSORS)
    bufs, (p_get, p_set, p_step, c_get, c_set, c_step) = _fmus(plant, ctrl, plant_out)
    bufs.update({"spos": spec.vr_array([SPECIMEN_MOTION[0][1], SPECIMEN_MOTION[1][1]]),
                 "sacc": spec.vr_array([SPECIMEN_MOTION[2][1]]), "sout": spec.vr_array(SPECIMEN_OUT)})
    a = {k: ctypes.addressof(v) for k, v in bufs.items()}
    pvr_a, pin_a, pforce_a, psens_a, paccf_a = a["pvr"], a["pin"], a["pforce"], a["psens"], a["paccf"]
    cin_a, cvr_a, spos_a, sacc_a, sout_a = a["cin"], a["cvr"], a["spos"], a["sacc"], a["sout"]
    o_pos, o_acc, o_fed = off[SPECIMEN_MOTION[0][0]], off[SPECIMEN_MOTION[2][0]], off[FORCE_FED_SENSORS[0]]
    pc, cc, sc = _addr(plant.fmu.component), _addr(ctrl.fmu.component), _addr(spec.fmu.component)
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
            s = p_get(pc, pvr_a, np_, pa)              # plant outputs at t_n
            s |= s_set(sc, spos_a, 2, pa + o_pos)      # table displacement, velocity -> specimen
            s |= s_get(sc, sout_a, ns, sa)             # base force at t_n
            s |= p_set(pc, pforce_a, 1, sa)            # -> plant specimen_force_external
            s |= p_get(pc, psens_a, nfed, pa + o_fed)  # force-fed sensors, acceleration, force again:
            s |= p_get(pc, paccf_a, 2, pa + o_acc)     # they depend directly on that force
            s |= s_set(sc, sacc_a, 1, pa + o_acc)      # table acceleration -> specimen
            s |= c_set(cc, cin_a, nsens, pa)           # -> controller sensors
            s |= c_get(cc, cvr_a, nc, ca)              # controller outputs at t_n
            s |= p_set(pc, pin_a, 1, ca)               # valve_command -> plant
            s |= p_step(pc, t, hn, 1)
            s |= c_step(cc, t, hn, 1)
            s |= s_step(sc, t, hn, 1)
            if s > 1:
                _check(s, "Gauss-Seidel step", slaves, n)
    else:
        for n in range(n_steps):
            t, hn = points[n], sizes[n]
            pa, ca, sa = pbase + n * prow, cbase + n * crow, sbase + n * srow
            s = p_get(pc, pvr_a, np_, pa)              # every output at t_n, as it stands
            s |= c_get(cc, cvr_a, nc, ca)
            s |= s_get(sc, sout_a, ns, sa)
            s |= s_set(sc, spos_a, 2, pa + o_pos)      # then every input
            s |= s_set(sc, sacc_a, 1, pa + o_acc)
            s |= p_set(pc, pforce_a, 1, sa)
            s |= c_set(cc, cin_a, nsens, pa)
            s |= p_set(pc, pin_a, 1, ca)
            s |= p_step(pc, t, hn, 1)
            s |= c_step(cc, t, hn, 1)
            s |= s_step(sc, t, hn, 1)
            if s > 1:
                _check(s, "Jacobi step", slaves, n)
    wall = _time.perf_counter() - t0
    warnings = plant.log.text(1) + ctrl.log.text(1) + spec.log.text(1)
    return _result(plant_out, P, C, SPECIMEN_OUT, S, points, wall, warnings)


def run_python(plant, ctrl, spec, plant_out, P, C, points, sizes, master):
    """The loop with a Python specimen (initialized): the FMU loop's order,
    the specimen's methods in place of its fmi2SetReal / GetReal / DoStep."""
    n_steps = len(points)
    off = _offsets(plant_out)
    names = tuple(spec.output_names)
    if not names or names[0] != "base_force":
        raise ValueError(f"run_closed_loop: the specimen {spec!r} must list base_force first in output_names, "
                         f"has {names}")
    S = np.zeros((n_steps, len(names)))
    np_, nc, nsens, nfed = P.shape[1], C.shape[1], len(CTRL_SENSORS), len(FORCE_FED_SENSORS)
    bufs, (p_get, p_set, p_step, c_get, c_set, c_step) = _fmus(plant, ctrl, plant_out)
    force = (ctypes.c_double * 1)()
    bufs["force"] = force
    a = {k: ctypes.addressof(v) for k, v in bufs.items()}
    pvr_a, pin_a, pforce_a, psens_a, paccf_a = a["pvr"], a["pin"], a["pforce"], a["psens"], a["paccf"]
    cin_a, cvr_a, f_a = a["cin"], a["cvr"], a["force"]
    i_d, i_v, i_a = (off[p] // 8 for p, _ in SPECIMEN_MOTION)
    o_acc, o_fed = off["table_acceleration"], off[FORCE_FED_SENSORS[0]]
    pc, cc = _addr(plant.fmu.component), _addr(ctrl.fmu.component)
    set_motion, set_acc, base_force, outputs, step = (spec.set_motion, spec.set_acceleration, spec.base_force,
                                                       spec.outputs, spec.step)
    pbase, cbase = P.ctypes.data, C.ctypes.data
    prow, crow = 8 * np_, 8 * nc
    slaves = (plant, ctrl)
    n = 0
    t0 = _time.perf_counter()
    try:
        if master == "gauss-seidel":
            for n in range(n_steps):
                t, hn = points[n], sizes[n]
                pa, ca, row = pbase + n * prow, cbase + n * crow, P[n]
                s = p_get(pc, pvr_a, np_, pa)              # plant outputs at t_n
                set_motion(float(row[i_d]), float(row[i_v]))
                S[n] = outputs()                           # base force (and the rest) at t_n
                force[0] = S[n, 0]
                s |= p_set(pc, pforce_a, 1, f_a)           # -> plant specimen_force_external
                s |= p_get(pc, psens_a, nfed, pa + o_fed)  # the outputs that depend on that force, again
                s |= p_get(pc, paccf_a, 2, pa + o_acc)
                set_acc(float(row[i_a]))                   # table acceleration -> specimen
                s |= c_set(cc, cin_a, nsens, pa)           # -> controller sensors
                s |= c_get(cc, cvr_a, nc, ca)              # controller outputs at t_n
                s |= p_set(pc, pin_a, 1, ca)               # valve_command -> plant
                s |= p_step(pc, t, hn, 1)
                s |= c_step(cc, t, hn, 1)
                if s > 1:
                    _check(s, "Gauss-Seidel step", slaves, n)
                step(t, hn)
        else:
            for n in range(n_steps):
                t, hn = points[n], sizes[n]
                pa, ca, row = pbase + n * prow, cbase + n * crow, P[n]
                s = p_get(pc, pvr_a, np_, pa)              # every output at t_n, as it stands
                s |= c_get(cc, cvr_a, nc, ca)
                S[n] = outputs()
                set_motion(float(row[i_d]), float(row[i_v]))  # then every input
                set_acc(float(row[i_a]))
                force[0] = S[n, 0]
                s |= p_set(pc, pforce_a, 1, f_a)
                s |= c_set(cc, cin_a, nsens, pa)
                s |= p_set(pc, pin_a, 1, ca)
                s |= p_step(pc, t, hn, 1)
                s |= c_step(cc, t, hn, 1)
                if s > 1:
                    _check(s, "Jacobi step", slaves, n)
                step(t, hn)
    except (ArithmeticError, RuntimeError, ValueError) as e:
        if getattr(e, "reports_step", False) or (isinstance(e, RuntimeError) and "failed at step n" in str(e)):
            raise  # the specimen's or the FMUs' (_check) own report names the step already
        msg = f"the specimen {spec!r} failed in communication step n = {n} (t = {points[n]:.6f} s): {e}"
        try:
            err = type(e)(msg)
        except Exception:  # an exception class that takes other arguments
            err = RuntimeError(msg)
        raise err from e
    wall = _time.perf_counter() - t0
    return _result(plant_out, P, C, names, S, points, wall, plant.log.text(1) + ctrl.log.text(1))

