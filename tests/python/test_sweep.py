"""The Dask sweeps of the `shaketable` package (python/shaketable/sweep.py).

A small sweep (2 specimen frequencies x 1 mass ratio x DOB off/on, an 8 s
signal: one 32768-point Welch segment) runs serially in this process and on
a local Dask cluster of 2 worker processes. The metrics must be bit-identical:
same binaries, same inputs, same arithmetic (the NRMSE sums with numpy, not
BLAS, whose summation order depends on its thread count). Then an interrupted
sweep is simulated (half the runs first, a cut line at the end of the results
file) and the full sweep must run only the rest.

Measured on this 2-core machine (shared, load ~4-9): the whole module takes
~20-40 s, most of it the cluster's start and the 16 closed-loop runs of 8 s.
"""

import json
import os
import shutil

import numpy as np
import pandas as pd
import pytest

from shaketable import sweep
from shaketable.fmus import FmuBlob
from shaketable.runs import METRIC_COLUMNS, Run

DURATION = 8.0
# Before any cluster of this session could have set it (see the test that uses it).
MALLOC_TRIM_AT_IMPORT = os.environ.get("MALLOC_TRIM_THRESHOLD_")
FREQS = [3.86, 13.2]
MASS_RATIOS = [590.0 / 2700.0]


def _runs():
    return sweep.grid(FREQS, MASS_RATIOS, dob="both", presets=("tuned",), duration_s=DURATION)


@pytest.fixture(scope="module")
def cluster():
    import distributed  # dask[distributed] is in tests/requirements.txt: never skipped
    c = sweep.local_cluster(n_workers=2, threads_per_worker=1)
    client = distributed.Client(c)
    yield c, client
    client.close()
    c.close()


@pytest.fixture(scope="module")
def blobs(plant_fmu, controller_fmu, tmp_path_factory):
    """The FMUs as bytes read from copies that are deleted at once: the
    workers cannot be reading any path."""
    d = tmp_path_factory.mktemp("fmus")
    out = []
    for p in (plant_fmu, controller_fmu):
        q = d / p.name
        shutil.copy(p, q)
        out.append(FmuBlob.from_path(q))
        q.unlink()
    return out


@pytest.fixture(scope="module")
def serial(blobs, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return sweep.run_sweep(_runs(), out, *blobs, serial=True, progress=False, plots=False)


@pytest.fixture(scope="module")
def on_dask(blobs, cluster, tmp_path_factory):
    out = tmp_path_factory.mktemp("dask")
    return sweep.run_sweep(_runs(), out, *blobs, client=cluster[1], progress=False, plots=True)


def test_local_workers_keep_the_adaptive_malloc_threshold(cluster):
    """distributed starts its workers with MALLOC_TRIM_THRESHOLD_=65536, which
    turns glibc's adaptive mmap threshold off: every large array of a task is
    then a fresh mapping, faulted in page by page (16,674 page faults per
    40 s sweep task, against none). local_cluster's workers inherit this
    process's environment as it was before any cluster (distributed also
    writes the variable into its parent's environment), and nothing more."""
    got = cluster[1].run(os.environ.get, "MALLOC_TRIM_THRESHOLD_")
    assert len(got) == 2
    assert set(got.values()) == {MALLOC_TRIM_AT_IMPORT}, got


def _metrics(table):
    return table.set_index("key")[METRIC_COLUMNS].sort_index()


def test_axes_and_keys():
    assert sweep.parse_axis("1,2.5") == [1.0, 2.5]
    assert sweep.parse_axis("0.1:0.5:5") == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    f = sweep.parse_axis("1:20:12:log")
    assert len(f) == 12 and f[0] == pytest.approx(1.0) and f[-1] == pytest.approx(20.0)
    assert np.allclose(np.diff(np.log(f)), np.log(20) / 11)
    runs = sweep.grid([1.0, 2.0], [0.1, 0.2, 0.3], zetas=[0.001, 0.01], presets=("tuned", "paper"))
    assert len(runs) == 2 * 3 * 2 * 2 * 2
    assert len({r.key for r in runs}) == len(runs)
    # Each run's baseline is the bare table under its own compensator (none or dob here).
    assert {r.bare_run().key for r in runs} == {f"{p}/T40/seed1/bare/{d}" for p in ("tuned", "paper")
                                                for d in ("nodob", "dob")}
    r = Run("tuned", 5.0, 0.2, 0.01, True)
    m_b, k_b, c_b = r.specimen()
    assert m_b == pytest.approx(540.0)
    assert k_b == pytest.approx(540.0 * (2 * np.pi * 5.0) ** 2)
    assert c_b == pytest.approx(2 * 0.01 * np.sqrt(k_b * m_b))
    assert r.ctrl_start()["dob_enabled"] is True and r.ctrl_start()["reference_duration"] == 40.0
    sample = sweep.random_sample(5, (1, 20), (0.05, 0.5), sample_seed=3)
    assert len(sample) == 10 and all(1 <= s.f_hz <= 20 and 0.05 <= s.mass_ratio <= 0.5 for s in sample)
    assert [s.compensator for s in sample[:2]] == ["none", "dob"]
    assert [s.key for s in sample] == [s.key for s in sweep.random_sample(5, (1, 20), (0.05, 0.5), sample_seed=3)]
    with pytest.raises(ValueError):
        Run(duration_s=5.0)  # shorter than one Welch segment


def test_serial_sweep_is_sane(serial):
    t = serial.table
    assert len(t) == 6 and (t["kind"] == "bare").sum() == 2  # the bare table without and with the DOB
    assert (t["error"] == "").all() and t["finite"].all()
    assert len(set(t["reference_sha256"])) == 1  # every run saw the same signal
    for _, bare in t[t["kind"] == "bare"].iterrows():
        assert bare["vs_bare_max_abs_dev_db"] == 0.0 and bare["nrmse_vs_bare"] == 0.0
    s = t[t["kind"] == "specimen"].set_index(["f_hz", "dob"])
    # The paper's 13.2 Hz specimen: a deep notch without the DOB, far less with it.
    assert s.loc[(13.2, False), "vs_bare_max_abs_dev_db"] > 10.0
    assert s.loc[(13.2, True), "vs_bare_max_abs_dev_db"] < s.loc[(13.2, False), "vs_bare_max_abs_dev_db"]
    assert s.loc[(13.2, False), "vs_bare_max_dev_freq_hz"] == pytest.approx(13.2, abs=0.5)
    assert set(serial.ran) == set(t["key"])
    for name in ("results.jsonl", "results.parquet", "results.csv"):
        assert (serial.out / name).is_file()
    back = pd.read_parquet(serial.out / "results.parquet")
    pd.testing.assert_frame_equal(_metrics(back), _metrics(t))


def test_dask_matches_serial_bit_for_bit(serial, on_dask):
    a, b = _metrics(serial.table), _metrics(on_dask.table)
    assert list(a.index) == list(b.index)
    # Exact equality, NaN nowhere (all runs finite): same binaries, same inputs.
    for col in METRIC_COLUMNS:
        assert (a[col] == b[col]).all(), (col, a[col].tolist(), b[col].tolist())
    # The runs were done by worker processes, not by this one.
    assert os.getpid() not in set(on_dask.table["pid"])


def test_heat_maps_written(on_dask):
    names = {p.name for p in on_dask.files}
    for which in ("nodob", "dob", "diff", "panels"):
        for ext in ("png", "svg"):
            name = f"heatmap-tuned-z0.001-T8-seed1-{which}.{ext}"
            assert name in names
            assert (on_dask.out / name).stat().st_size > 1000


def test_workers_draw_the_heat_maps_this_process_would(on_dask, tmp_path):
    """A sweep on a cluster has its workers draw the figures (a figure each,
    in parallel); the PNGs are byte for byte those drawn here."""
    from shaketable.plots import heatmaps

    here = heatmaps(on_dask.table, tmp_path, formats=("png",))
    assert len(here) == 5
    for p in here:
        assert p.read_bytes() == (on_dask.out / p.name).read_bytes(), p.name


def test_heat_maps_are_drawn_here_when_the_workers_cannot(on_dask, tmp_path):
    """A cluster whose workers cannot draw (an older package there) costs the
    sweep its parallel drawing, not its figures."""
    from shaketable.plots import heatmaps

    class Refusing:
        def map(self, *args, **kw):
            raise AttributeError("module 'shaketable.plots' has no attribute 'render'")

    said = []
    files = heatmaps(on_dask.table, tmp_path, formats=("png",), client=Refusing(), log=said.append)
    assert [p.read_bytes() for p in files] == [(on_dask.out / p.name).read_bytes() for p in files]
    assert len(said) == 1 and "could not draw them (AttributeError" in said[0], said


def test_resume_runs_only_the_rest(blobs, cluster, serial, tmp_path):
    c, client = cluster
    runs = _runs()
    first = sweep.run_sweep(runs[:2], tmp_path, *blobs, client=client, progress=False, plots=False)
    # runs[:2] are one specimen without and with the DOB: two bare runs.
    first_bares = [runs[0].bare_run().key, runs[1].bare_run().key]
    assert sorted(first.ran) == sorted(first_bares + [r.key for r in runs[:2]])
    # The interruption cut the next line short.
    with open(tmp_path / sweep.RESULTS, "a") as fh:
        fh.write('{"key": "' + runs[2].key + '", "finite": tr')
    # The full sweep on the same cluster, reached by its address (as --scheduler does).
    full = sweep.run_sweep(runs, tmp_path, *blobs, scheduler=c.scheduler_address, progress=False, plots=False)
    assert sorted(full.ran) == sorted(r.key for r in runs[2:])  # the bares came from their cache
    assert sorted(full.skipped) == sorted(first_bares + [r.key for r in runs[:2]])
    a, b = _metrics(serial.table), _metrics(full.table)
    assert list(a.index) == list(b.index)
    for col in METRIC_COLUMNS:
        assert (a[col] == b[col]).all(), col
    # Done: nothing runs again.
    again = sweep.run_sweep(runs, tmp_path, *blobs, client=client, progress=False, plots=False)
    assert again.ran == [] and len(again.table) == 6
    # A row made with other FMUs, or with the row layout of before the compensator
    # axis (schema 1: every run against the bare table without the DOB), does not
    # count as done: that run repeats.
    lines = (tmp_path / sweep.RESULTS).read_text().splitlines()
    rows = [json.loads(x) for x in lines if x.endswith("}")]
    for r in rows:
        if r["key"] == runs[3].key:
            r["plant_sha256"] = "0" * 64
        if r["key"] == runs[2].key:
            r["schema"] = 1
    with open(tmp_path / sweep.RESULTS, "w") as fh:
        for r in rows:
            fh.write(json.dumps(r) + "\n")
    redo = sweep.run_sweep(runs, tmp_path, *blobs, serial=True, progress=False, plots=False)
    assert sorted(redo.ran) == sorted([runs[2].key, runs[3].key])
    assert (_metrics(redo.table)[METRIC_COLUMNS].equals(a[METRIC_COLUMNS]))


def test_cli_dry_run(capsys):
    assert sweep.main(["--grid", "--freq", "1:20:3:log", "--mass-ratio", "0.1,0.2", "--preset", "tuned,paper",
                       "--out", "unused", "--dry-run"]) == 0
    out = capsys.readouterr()
    assert len(out.out.split()) == 3 * 2 * 2 * 2
    assert "24 runs + 4 bare" in out.err  # per preset, the bare table without and with the DOB


def test_ctrl_c_race_of_dask_sync_is_filtered_and_nothing_else():
    """The record distributed's sync() leaves when Ctrl-C beats its future (a NameError logged with a traceback
    by tornado) is dropped; the same message with another error, and other records, pass."""
    import logging

    def record(msg, exc):
        return logging.LogRecord("tornado.application", logging.ERROR, __file__, 1, msg, None,
                                 (type(exc), exc, None) if exc else None)

    f = sweep.DaskCancelRace()
    msg = "Exception in callback functools.partial(<function sync.<locals>.cancel at 0x7f0c74640040>)"
    race = NameError("cannot access free variable 'future' where it is not associated with a value in enclosing scope")
    assert not f.filter(record(msg, race))
    assert f.filter(record(msg, ValueError("future")))
    assert f.filter(record("Exception in callback something_else", race))
    assert f.filter(record("a plain error", None))
