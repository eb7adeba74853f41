"""shaketable: FMI 2.0 co-simulation of the Iwasaki et al. (IFAC 2005) shaking
table with a disturbance observer, driven from Python (fmpy), and parameter
sweeps over specimens that scale out with Dask.

Modules
-------
cosim    the hand-written FMI 2.0 master (Gauss-Seidel / Jacobi, ctypes fast path)
spectra  the docs/metrics.md metrics (Welch PSD, PSD deviation, NRMSE)
presets  the docs/presets.md parameter presets and the specimen parameters
fmus     FMUs as bytes that travel to Dask workers (no shared file system)
sweep    grid / random sweeps on Dask, results table, heat maps, CLI
"""

__version__ = "0.1.0"
