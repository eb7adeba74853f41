"""The sweep's compensator axis (`--compensator`) and its side-by-side heat maps.

A tiny sweep (2 specimen frequencies x the paper's mass ratio x compensators
none, dob and load_cell, a 6.6 s signal: one 32768-point Welch segment) runs
serially: 6 specimen runs and 3 bare ones, about 0.3 s of CPU each, so the
module takes ~10 s here (2 shared cores).
"""

import re

import numpy as np
import pytest

from shaketable import spectra, sweep
from shaketable.fmus import FmuBlob
from shaketable.runs import Run, _simulate

DURATION = 6.6
FREQS = [3.86, 13.2]
MASS_RATIO = 590.0 / 2700.0
COMPS = ["none", "dob", "load_cell"]


def test_the_axis_parses():
    assert sweep.parse_compensators(" none, load_cell,none ") == ["none", "load_cell"]
    assert sweep.compensator_settings() == ["none", "dob"]  # today's default, --dob both
    assert sweep.compensator_settings("on") == ["dob"] and sweep.compensator_settings("off") == ["none"]
    assert sweep.compensator_settings(None, "dob_corrected,load_cell") == ["dob_corrected", "load_cell"]
    assert sweep.compensator_settings("on", "load_cell") == ["load_cell"]
    assert sweep.compensator_settings("both", "load_cell") == ["none", "load_cell"]
    assert sweep.compensator_settings("off", "none") == ["none"]
    r = Run("tuned", 5.0, 0.2, 0.001, compensator="load_cell")
    assert r.dob is True and r.ctrl_start()["compensator"] == "load_cell" and r.ctrl_start()["dob_enabled"]
    assert r.key.endswith("/load_cell") and r.bare_run().key == "tuned/T40/seed1/bare/load_cell"
    off = Run("tuned", 5.0, 0.2, 0.001, compensator="none")
    assert off == Run("tuned", 5.0, 0.2, 0.001, False) and off.key.endswith("/nodob")
    assert "compensator" not in off.ctrl_start() and off.ctrl_start()["dob_enabled"] is False


@pytest.mark.parametrize("dob, comps, says", [
    (None, "load_cel", "unknown compensator 'load_cel'"),
    (None, " , ", "give at least one"),
    ("on", "none,load_cell", "'none' contradicts --dob on"),
    ("off", "none,load_cell", "load_cell contradicts --dob off"),
    ("both", "none", "--dob both needs a compensator"),
])
def test_the_axis_refuses(dob, comps, says):
    with pytest.raises(ValueError, match=re.escape(says)) as e:
        sweep.compensator_settings(dob, comps)
    assert "--compensator" in str(e.value) and "\n" not in str(e.value)


def test_a_run_refuses_a_contradiction():
    with pytest.raises(ValueError, match="compensator 'load_cell' contradicts dob=False"):
        Run("tuned", 5.0, 0.2, 0.001, False, compensator="load_cell")
    with pytest.raises(ValueError, match="unknown compensator 'lc'"):
        Run("tuned", 5.0, 0.2, 0.001, compensator="lc")


@pytest.fixture(scope="module")
def blobs(plant_fmu, controller_fmu):
    return FmuBlob.from_path(plant_fmu), FmuBlob.from_path(controller_fmu)


@pytest.fixture(scope="module")
def swept(blobs, tmp_path_factory):
    out = tmp_path_factory.mktemp("compensators")
    runs = sweep.grid(FREQS, [MASS_RATIO], duration_s=DURATION, compensators=",".join(COMPS))
    return sweep.run_sweep(runs, out, *blobs, serial=True, progress=False, plots=True)


def test_each_compensator_against_its_own_bare_table(swept, blobs):
    t = swept.table
    assert (t["error"] == "").all() and t["finite"].all()
    bare = t[t["kind"] == "bare"].set_index("compensator")
    spec = t[t["kind"] == "specimen"].set_index(["f_hz", "compensator"])
    assert sorted(bare.index) == sorted(COMPS) and len(spec) == len(FREQS) * len(COMPS)
    for (f, c), row in spec.iterrows():
        assert row["bare_key"] == bare.loc[c, "key"] == f"tuned/T{DURATION:g}/seed1/bare/{'nodob' if c == 'none' else c}"
    dev = spec["vs_bare_max_abs_dev_db"]
    # 13.2 Hz, inside the band: uncompensated the specimen is an absorber, a notch
    # of about 12-15 dB (-12.2 dB with the 40 s signal, 15.0 with this one); the
    # load cell keeps it within the 0.5 dB target of the design (measured 0.03 dB).
    assert dev[(13.2, "none")] > 10.0
    assert dev[(13.2, "load_cell")] < 0.5
    assert dev[(13.2, "dob")] > 2.0  # the paper's DOB leaves a peak-notch pair (5.9 dB here)

    # The dob row's metric is against the bare table with the DOB on, bit for bit,
    # and not against the one without it (their PSDs differ, if only slightly).
    plant, ctrl = blobs
    run = Run("tuned", 13.2, MASS_RATIO, 0.001, duration_s=DURATION, compensator="dob")
    a, _, _ = _simulate(plant, ctrl, run, 2700.0)
    f, p = spectra.psd(a)

    def against(c):
        b = Run("tuned", duration_s=DURATION, compensator=c)
        z = np.load(sweep._bare_cache_path(swept.out, b, plant, ctrl))
        return spectra.deviation_metrics_psd(f, p, z["psd"])["max_abs_dev_db"]

    assert against("dob") == dev[(13.2, "dob")]
    assert against("none") != dev[(13.2, "dob")]


def test_the_compensators_side_by_side(swept):
    stem = f"heatmap-tuned-z0.001-T{DURATION:g}-seed1-compensators"
    for ext in ("png", "svg"):
        assert (swept.out / f"{stem}.{ext}") in swept.files
        assert (swept.out / f"{stem}.{ext}").stat().st_size > 10_000
    svg = (swept.out / f"{stem}.svg").read_text()
    # One panel per compensator and one colour bar: four axes.
    assert len(re.findall(r'<g id="axes_\d+"', svg)) == len(COMPS) + 1
    for title in ("none (dob_enabled = false)", "dob (the paper's DOB)", "load_cell (measured base force)"):
        assert f"<!-- {title} -->" in svg
    assert "<!-- max |PSD deviation vs bare table|, 0.5–20 Hz [dB] -->" in svg
    assert (swept.out / f"heatmap-tuned-z0.001-T{DURATION:g}-seed1-load_cell.png").is_file()


def test_the_cli_takes_the_axis(capsys):
    assert sweep.main(["--freq", "3,6", "--mass-ratio", "0.2", "--dob", "both", "--compensator", "load_cell",
                       "--out", "unused", "--dry-run"]) == 0
    out = capsys.readouterr()
    keys = out.out.split()
    assert [k.rsplit("/", 1)[1] for k in keys] == ["nodob", "load_cell"] * 2
    assert "4 runs + 2 bare" in out.err
