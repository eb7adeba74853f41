"""Re-export of `shaketable.spectra` (python/shaketable/spectra.py), the one
implementation of the docs/metrics.md metrics: edit that file, not this one."""

try:
    import shaketable  # noqa: F401
except ImportError:  # not installed: use the source tree
    import pathlib
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))

from shaketable.spectra import *  # noqa: E402,F401,F403
from shaketable.spectra import _summary  # noqa: E402,F401
