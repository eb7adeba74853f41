"""The native master: the Rust runner's co-simulation master, through the
`shaketable_native` extension (shaketable-native/, built by tests/setup-python.sh).

`run_closed_loop` takes the arguments of `cosim.run_closed_loop` for a
plant + controller loop and returns the same dict: one numpy array per
recorded variable (values at t_n = n*h, n = 0..n_steps-1, bit-identical to
the Python loop's: the same FMI calls in the same order), 't', 'wall_s' and
'warnings'. The Python loop (`shaketable.cosim`) stays the reference, and
the fallback where the extension is not installed.
"""

import atexit
import multiprocessing.util

import numpy as np

from . import cosim

try:
    import shaketable_native as _ext
    UNAVAILABLE = None
except ImportError as exc:  # not built or not installed here: the Python loop runs instead
    _ext = None
    UNAVAILABLE = f"shaketable_native is not importable ({exc})"

if _ext is not None:
    # The extension unpacks each FMU once per process; its directories go when
    # the process does (atexit, and multiprocessing's finalizers for Dask's
    # worker processes, which leave through os._exit: see shaketable.fmus).
    atexit.register(_ext.clear_cache)
    multiprocessing.util.Finalize(None, _ext.clear_cache, exitpriority=10)

MASTERS = ("native", "python")


def available():
    return _ext is not None


def choose(master=None):
    """The master a run uses: `master` ("native" or "python") as asked, or
    with None "native" where the extension imports and "python" elsewhere."""
    if master is None:
        return "native" if available() else "python"
    if master not in MASTERS:
        raise ValueError(f"master = {master!r}: expected one of {', '.join(MASTERS)} (or None: native if importable)")
    if master == "native" and not available():
        raise RuntimeError(f"master = 'native' was asked for, but {UNAVAILABLE}; build it with "
                           f"tests/setup-python.sh (or use master 'python')")
    return master


def run_closed_loop(plant_path, ctrl_path, plant_start, ctrl_start, n_steps, master="gauss-seidel", h=cosim.H,
                    record=None):
    """Plant + controller for n_steps communication steps of h, in Rust.

    The result has the keys of `cosim.run_closed_loop`'s (its PLANT_OUT and
    CTRL_OUT columns, 't', 'wall_s', 'warnings'); RuntimeError carries the
    master's message when an FMI call fails. `record`: the names of the
    columns to return (of PLANT_OUT and CTRL_OUT; None: all of them). Every
    column is stepped alike; a shorter list only saves the memory of the
    others (a 40 s run's column is 1.6 MB).
    """
    if _ext is None:
        raise RuntimeError(f"native.run_closed_loop: {UNAVAILABLE}")
    wanted = list(cosim.PLANT_OUT + cosim.CTRL_OUT) if record is None else [str(x) for x in record]
    r = _ext.run_closed_loop(str(plant_path), str(ctrl_path), dict(plant_start or {}), dict(ctrl_start or {}),
                             int(n_steps), float(h), master, wanted)
    # A writable array over the bytearray (no copy); each column a contiguous row of it.
    data = np.frombuffer(r["data"], dtype=np.float64).reshape(len(r["names"]), int(n_steps))
    out = {name: data[i] for i, name in enumerate(r["names"])}
    missing = set(wanted) - set(out)
    if missing:
        raise RuntimeError(f"native.run_closed_loop: the extension did not record {sorted(missing)}; "
                           f"it is older than this package: rebuild it with tests/setup-python.sh")
    out["t"] = np.arange(int(n_steps)) * float(h)
    out["wall_s"] = r["wall_s"]
    out["warnings"] = r["warnings"]
    return out
