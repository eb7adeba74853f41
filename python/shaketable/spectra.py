"""PSD and deviation metrics exactly as docs/metrics.md defines them.

The one implementation: tests/python/spectra.py re-exports this module.

- PSD: Welch, Hann window, 32768-point segments (df = 5000/32768 = 0.153 Hz),
  50 % overlap, constant detrend, over the whole record, fs = 5 kHz.
- deviation(f) = 10 log10(P_table / P_ref) on the bins 0.5 <= f <= 20 Hz;
  reported as max |deviation| (with its frequency) and RMS over those bins.
- NRMSE = ||a_t - a_ref|| / ||a_ref||.
"""

import numpy as np

FS = 5000.0
NPERSEG = 32768
NOVERLAP = 16384
BAND = (0.5, 20.0)


def psd(x, fs=FS):
    """One-sided Welch PSD per docs/metrics.md; returns (f, P)."""
    x = np.asarray(x, dtype=float)
    if x.size < NPERSEG:
        raise ValueError(
            f"record of {x.size} samples is shorter than one {NPERSEG}-point Welch segment "
            f"({NPERSEG / fs:.2f} s at {fs:g} Hz)"
        )
    # Imported here: scipy.signal is most of the package's import time (1.5 s of
    # 1.8 s on a loaded machine), and a sweep's client never computes a PSD.
    import scipy.signal

    return scipy.signal.welch(
        x, fs=fs, window="hann", nperseg=NPERSEG, noverlap=NOVERLAP, detrend="constant"
    )


def band_mask(f, lo=BAND[0], hi=BAND[1]):
    return (f >= lo) & (f <= hi)


def deviation_db(x, ref, fs=FS, lo=BAND[0], hi=BAND[1]):
    """deviation(f) = 10 log10(P_x/P_ref) on the bins lo <= f <= hi; returns (f, dev)."""
    f, px = psd(x, fs)
    _, pr = psd(ref, fs)
    m = band_mask(f, lo, hi)
    return f[m], 10.0 * np.log10(px[m] / pr[m])


def deviation_metrics(x, ref, fs=FS, lo=BAND[0], hi=BAND[1]):
    """max |dev| [dB], its frequency [Hz] and the RMS dev [dB] over lo..hi Hz."""
    f, d = deviation_db(x, ref, fs, lo, hi)
    return _summary(f, d)


def deviation_metrics_psd(f, p, p_ref, lo=BAND[0], hi=BAND[1]):
    """As deviation_metrics, from two PSDs already computed on the same bins f."""
    m = band_mask(f, lo, hi)
    return _summary(f[m], 10.0 * np.log10(p[m] / p_ref[m]))


def _summary(f, d):
    i = int(np.argmax(np.abs(d)))
    return {
        "max_abs_dev_db": float(abs(d[i])),
        "max_dev_db_signed": float(d[i]),
        "max_dev_freq_hz": float(f[i]),
        "rms_dev_db": float(np.sqrt(np.mean(d * d))),
        "n_bins": int(d.size),
    }


def nrmse(x, ref):
    """||x - ref|| / ||ref|| (time domain, same samples).

    Sums with numpy's own (pairwise) summation, not np.linalg.norm: that calls
    BLAS, whose summation order depends on its thread count, so the same data
    gave last-bit differences between a 2-thread main process and a Dask
    worker (1 BLAS thread)."""
    x = np.asarray(x, dtype=float)
    ref = np.asarray(ref, dtype=float)
    d = x - ref
    return float(np.sqrt(np.sum(d * d)) / np.sqrt(np.sum(ref * ref)))
