"""OpenSees (OpenSeesPy) specimens on the closed-loop table (shaketable.specimens).

Scenario: the one of test_three_fmu.py -- DOB on, `tuned` preset, the built-in
test signal shortened to 4 s with 1 s ramps (seed 1), ShakingTable.fmu with
specimen_model = external, Gauss-Seidel, h = Ts = 0.2 ms -- with the specimen
an OpenSees model (shaketable.specimens.examples) in place of Specimen.fmu.

Where openseespy cannot be installed or imported, this module skips with the
reason in one line; the rest of the suite runs.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from cosim import H, run_closed_loop
from test_masters import CTRL

try:
    from shaketable.specimens import OpenSees, OpenSeesError, import_opensees

    import_opensees()
except ImportError as e:
    pytest.skip(f"openseespy cannot be imported here ({e}); tests/setup-python.sh installs it from "
                f"tests/requirements.txt where PyPI has a wheel for this platform", allow_module_level=True)

from shaketable.specimens import examples as ex  # noqa: E402

DURATION = 4.0
EXTERNAL = {"specimen_model": "external"}
LINEAR = {"specimen_model": "linear", "M_b": ex.M, "K_b": ex.K, "C_b": ex.C}
FMU_BOUC_WEN = {"storeys": 1, "storey_model": "bouc_wen", "m_1": ex.M, "k_1": ex.K, "c_1": ex.C,
                "yield_drift_1": ex.BOUC_WEN["yield_drift"], "bouc_wen_alpha": ex.BOUC_WEN["alpha"],
                "bouc_wen_beta": ex.BOUC_WEN["beta"], "bouc_wen_gamma": ex.BOUC_WEN["gamma"],
                "bouc_wen_n": ex.BOUC_WEN["n"]}
REPORT = {"scenario": {"controller": CTRL, "h_s": H, "duration_s": DURATION}}


@pytest.fixture(scope="module", autouse=True)
def _write_report(report_dir):
    yield
    (report_dir / "opensees.json").write_text(json.dumps(REPORT, indent=2, default=str) + "\n")


def _run(plant_fmu, controller_fmu, h=H, plant=EXTERNAL, **specimen):
    return run_closed_loop(plant_fmu, controller_fmu, plant, CTRL, int(round(DURATION / h)), h=h, **specimen)


def _nrmse(x, ref):
    return float(np.linalg.norm(x - ref) / np.linalg.norm(ref))


def _peak(x):
    return float(np.max(np.abs(x)))


def test_openseespy_imports_in_a_fresh_process():
    """The Linux trap (openseespy's liblapack.so.3 cannot find its libblas.so.3)
    is handled by import_opensees, in a process that has imported nothing else."""
    code = "from shaketable.specimens import import_opensees; print(import_opensees().version())"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip()[:1].isdigit(), r.stderr[-2000:]


def test_linear_sdof_reproduces_the_built_in_linear_specimen(plant_fmu, controller_fmu, specimen_fmu):
    """The OpenSees linear SDOF on the table, at h = 0.2 ms and 0.1 ms:

    * against the plant's built-in linear specimen (same M_b, K_b, C_b): the
      specimen's force is held over each step (explicit coupling, as
      Specimen.fmu's), a splitting error of order h. fmu-specimen/tests/three_fmu.rs
      derives its size for Specimen.fmu, (h/2) dD/dt / M_t ~ 5e-3 m/s2 against
      1 m/s2 RMS, and bounds the table-acceleration NRMSE by 2e-2 and max |dD| /
      max |D| by 1.2e-2; the OpenSees specimen gets the same bounds, and its
      NRMSE must halve with h. Measured: NRMSE 9.10e-3 (Specimen.fmu: 9.10e-3),
      4.56e-3 at 0.1 ms (ratio 2.00); max |dD| / max |D| 6.0e-3.
    * against Specimen.fmu's linear storey on the same loop: both hold the force
      and re-anchor on the table's motion, so only the integrators differ.
      Specimen.fmu's is exact; Newmark's average acceleration lengthens the
      period by (w h)^2 / 12 = 5.7e-6 at 6.6 Hz, 9.2e-4 rad of phase over the 26
      cycles of the 4 s: a force error of at most ~9.2e-4 of the peak, second
      order in h (quartering with h). Measured: 4.8e-4, 1.2e-4 at 0.1 ms."""
    res = {}
    for h in (H, H / 2):
        two = _run(plant_fmu, controller_fmu, h, plant=LINEAR)
        fmu = _run(plant_fmu, controller_fmu, h, specimen_path=specimen_fmu,
                   specimen_start={"storeys": 1, "storey_model": "linear", "m_1": ex.M, "k_1": ex.K, "c_1": ex.C})
        os_ = _run(plant_fmu, controller_fmu, h, specimen=ex.linear_sdof_specimen())
        assert np.array_equal(os_["specimen_force"], os_["base_force"]), "the plant did not take the force"
        res[h] = (_nrmse(os_["table_acceleration"], two["table_acceleration"]),
                  _peak(os_["base_force"] - two["specimen_force"]) / _peak(two["specimen_force"]),
                  _peak(os_["base_force"] - fmu["base_force"]) / _peak(fmu["base_force"]))
    (a, da, fa), (b, db, fb) = res[H], res[H / 2]
    REPORT["linear_sdof"] = {
        "vs_built_in": {"nrmse_table_acceleration": {"0.2ms": a, "0.1ms": b}, "ratio": a / b,
                        "max_abs_dD_over_peak_D": {"0.2ms": da, "0.1ms": db}},
        "vs_specimen_fmu": {"max_abs_dD_over_peak_D": {"0.2ms": fa, "0.1ms": fb}, "ratio": fa / fb}}
    assert a < 2e-2 and da < 1.2e-2, f"vs the built-in specimen: NRMSE {a:.3e}, max |dD| / max |D| {da:.3e}"
    assert 1.7 < a / b < 2.3, f"NRMSE {a:.3e} at h, {b:.3e} at h/2: not first order in h"
    assert fa < 9.2e-4, f"vs Specimen.fmu: max |dD| / max |D| {fa:.3e} above Newmark's phase error"
    assert 3.4 < fa / fb < 4.6, f"vs Specimen.fmu: {fa:.3e} at h, {fb:.3e} at h/2: not second order in h"


def test_bouc_wen_sdof_reproduces_specimen_fmu_bouc_wen_storey(plant_fmu, controller_fmu, specimen_fmu):
    """OpenSees's BoucWen SDOF (the mapping of examples.py) against Specimen.fmu's
    Bouc-Wen storey, both external specimens on the same closed loop, both
    holding the force and re-anchoring on the table's motion. They differ by

        dD(m) = dD_c + dD_mat / m        (m = OpenSees steps per 0.2 ms step)

    * dD_mat: OpenSees's BoucWen material integrates z by backward Euler over
      each strain increment du (first order). Its leading local error is
      du^2 z''/2 with z'' = Phi_z Phi (z' = Phi(z) along the strain); summed
      along a loading branch it is (du/2) times the change of Phi there, at most
      1 (Phi falls from 1 to 0 on yielding; beta = gamma = 0.5 unloads with
      Phi = 1 and carries the error unchanged), and the next loading branch
      contracts it. So at most the current and the previous branch's errors
      stand: |e_z| <= du, a force error of (1 - alpha) k du, with du =
      max |d(drift)/dt| h / m. Measured: 2 max|dD(1) - dD(2)| = 4.6e-3 of the
      peak force against the bound 1.0e-2.
    * dD_c: the rest (m -> infinity, Richardson: 2 dD(2) - dD(1)): Newmark's
      period error against Specimen.fmu's exact linear part, at most 9.2e-4 of
      the peak (test_linear_sdof_reproduces_the_built_in_linear_specimen).
      Measured: 2e-5 (yielding lowers the frequency and bounds the force).
    First order in m is checked by the ratio of successive differences:
    |dD(1) - dD(2)| / |dD(2) - dD(4)| = 2 (measured 2.01)."""
    fmu = _run(plant_fmu, controller_fmu, specimen_path=specimen_fmu, specimen_start=FMU_BOUC_WEN)
    d_ref = fmu["base_force"]
    peak = _peak(d_ref)
    assert peak > 1.05 * (1 - ex.BOUC_WEN["alpha"]) * ex.K * ex.BOUC_WEN["yield_drift"], "the storey barely yields"
    runs = {m: _run(plant_fmu, controller_fmu, specimen=ex.bouc_wen_sdof_specimen(substeps=m)) for m in (1, 2, 4)}
    dd = {m: r["base_force"] - d_ref for m, r in runs.items()}
    ratio = float(np.linalg.norm(dd[1] - dd[2]) / np.linalg.norm(dd[2] - dd[4]))
    material = 2 * _peak(dd[1] - dd[2]) / peak
    rest = _peak(2 * dd[2] - dd[1]) / peak
    total = _peak(dd[1]) / peak
    drift_rate = _peak(np.gradient(runs[1]["floor_displacement_1"], H))
    bound = (1 - ex.BOUC_WEN["alpha"]) * ex.K * drift_rate * H / peak
    REPORT["bouc_wen_sdof_vs_specimen_fmu"] = {
        "max_abs_dD_over_peak": {f"m={m}": _peak(d) / peak for m, d in dd.items()}, "ratio_m": ratio,
        "material_part_m1": material, "material_bound_m1": bound, "extrapolated_rest": rest,
        "nrmse_table_acceleration_m1": _nrmse(runs[1]["table_acceleration"], fmu["table_acceleration"])}
    assert 1.7 < ratio < 2.3, f"successive differences in m shrink by {ratio:.3f}, not 2 (first order)"
    assert material < bound, f"material error {material:.3e} of the peak force, bound {bound:.3e}"
    assert rest < 9.2e-4, f"extrapolated (m -> inf) difference {rest:.3e} of the peak force"
    assert total < bound + 9.2e-4, f"max |dD| / peak {total:.3e}"


def test_two_storey_modal_frequencies_match_specimen_fmu(specimen_fmu):
    """OpenSees's eigen analysis of the two-storey frame against Specimen.fmu's
    mode_frequency_1, _2 for the same masses and stiffnesses. Both solve the same
    symmetric 2x2 generalised eigenproblem in double precision (backward-stable
    solvers: relative error a few eps times the condition, here ~3); 1e-12 leaves
    three orders of magnitude (measured: ~2e-16)."""
    from cosim import Slave

    tw = ex.TWO_STOREY
    start = {"storeys": 2, "storey_model": "linear"}
    for i in (1, 2):
        start.update({f"m_{i}": tw["masses"][i - 1], f"k_{i}": tw["stiffnesses"][i - 1],
                      f"c_{i}": tw["dampings"][i - 1]})
    fmu = Slave(specimen_fmu, "specimen")
    try:
        fmu.initialize(start, 0.0, 1.0)
        f_fmu = [fmu.get("mode_frequency_1"), fmu.get("mode_frequency_2")]
    finally:
        fmu.free()
    spec = ex.two_storey_specimen()
    spec.initialize()
    try:
        f_os = spec.modal_frequencies(2)
    finally:
        spec.free()
    rel = [abs(a - b) / b for a, b in zip(f_os, f_fmu)]
    REPORT["two_storey_modes"] = {"opensees_hz": f_os, "specimen_fmu_hz": f_fmu, "rel_diff": rel}
    assert max(rel) < 1e-12, f"OpenSees {f_os} Hz, Specimen.fmu {f_fmu} Hz"


def test_two_storey_and_fibre_column_run_on_the_table(plant_fmu, controller_fmu):
    """The other examples run 1 s in closed loop and load the table: finite
    responses, the plant's force is the specimen's (Gauss-Seidel), and the base
    force is of the order of the floors' mass times the table's peak acceleration
    (between 0.5x and 50x: more near resonance, never nothing)."""
    for spec, mass in ((ex.two_storey_specimen(), sum(ex.TWO_STOREY["masses"])),
                       (ex.fibre_column_specimen(), ex.COLUMN["top_mass"])):
        out = run_closed_loop(plant_fmu, controller_fmu, EXTERNAL, CTRL, int(round(1.5 / H)), specimen=spec)
        d, a = out["base_force"], out["table_acceleration"]
        assert np.all(np.isfinite(d)) and np.all(np.isfinite(a))
        assert np.array_equal(out["specimen_force"], d)
        ratio = _peak(d) / (mass * _peak(a))
        REPORT.setdefault("examples_1_5s", {})[spec.name] = {"peak_D_over_m_peak_a": ratio,
                                                             "us_per_step": 1e6 * out["wall_s"] / len(d)}
        assert 0.5 < ratio < 50, f"{spec!r}: peak D / (m peak a) = {ratio:.3g}"


def test_a_failed_step_stops_the_run_with_opensees_message(plant_fmu, controller_fmu):
    """A step that does not converge (one Newton iteration, an unreachable
    tolerance) raises with OpenSees's message, the step and the time."""
    spec = OpenSees(ex.sdof_model, 0, 1, build_args={"bouc_wen": ex.BOUC_WEN}, test=("NormDispIncr", 1e-30, 1))
    with pytest.raises(OpenSeesError) as err:
        run_closed_loop(plant_fmu, controller_fmu, EXTERNAL, CTRL, 5000, specimen=spec)
    msg = str(err.value)
    assert "communication step n = " in msg and "t = " in msg and "OpenSees says" in msg, msg
    assert "OpenSees printed no message" not in msg, msg


def test_bad_specimens_are_refused_with_names():
    with pytest.raises(ValueError, match="base_nodes"):
        OpenSees(ex.sdof_model, [], 1)
    with pytest.raises(ValueError, match="substeps"):
        OpenSees(ex.sdof_model, 0, 1, substeps=0)
    unfixed = OpenSees(ex.sdof_model, 1, 1)  # node 1 is the floor, free
    with pytest.raises(OpenSeesError, match="base node 1 is not fixed in dof 1"):
        unfixed.initialize()
    unfixed.free()

    def two_supports(ops):
        ex.sdof_model(ops)
        ops.node(5, 0.0)
        ops.fix(5, 1)

    stray = OpenSees(two_supports, 0, 1)
    with pytest.raises(OpenSeesError, match="node 5 is fixed in dof 1 but not a base node"):
        stray.initialize()
    stray.free()
    a, b = ex.linear_sdof_specimen(), ex.linear_sdof_specimen()
    a.initialize()
    try:
        with pytest.raises(OpenSeesError, match="one per process"):
            b.initialize()
        with pytest.raises(ValueError, match="table_acceleration = nan"):
            a.set_acceleration(float("nan"))
    finally:
        a.free()


@pytest.mark.parametrize("example", ["bouc-wen", "fibre-column"])
def test_parameter_excitation_equals_a_new_pattern_each_step(example, plant_fmu, controller_fmu):
    """The default excitation updates one UniformExcitation's factor (an OpenSees
    parameter); a new Constant series and pattern each step is the plain way.
    Both must apply the same -M r a_n: bit-identical base forces over 1 s."""
    forces = []
    for how in ("parameter", "recreate"):
        spec = ex.EXAMPLES[example]()
        spec.excitation = how
        forces.append(run_closed_loop(plant_fmu, controller_fmu, EXTERNAL, CTRL, 5000, specimen=spec)["base_force"])
    assert np.max(np.abs(forces[0])) > 100.0, "the specimen barely loads the table"
    assert np.array_equal(forces[0], forces[1]), f"max difference {np.max(np.abs(forces[0] - forces[1]))} N"


def test_sweep_runs_an_opensees_specimen_serially_and_on_dask(tmp_path, plant_fmu, controller_fmu):
    """A sweep point whose specimen is made by a factory (module:function, from
    the run's M_b, K_b, C_b) runs with the plant external, in this process and on
    a Dask worker process, bit for bit alike; its table acceleration RMS differs
    from the built-in linear specimen's run by the splitting error (< 2e-2, as
    above)."""
    from shaketable.runs import Run
    from shaketable.sweep import run_sweep

    kw = dict(preset="tuned", f_hz=6.55, mass_ratio=590.0 / 2700.0, zeta=0.001, dob=True, duration_s=6.6)
    opensees = Run(**kw, specimen_factory="shaketable.specimens.examples:linear_sdof_specimen")
    runs = [opensees, Run(**kw)]
    serial = run_sweep(runs, tmp_path / "serial", plant=plant_fmu, controller=controller_fmu, serial=True,
                       progress=False, plots=False).table.set_index("key")
    dask = run_sweep([opensees], tmp_path / "dask", plant=plant_fmu, controller=controller_fmu, n_workers=1,
                     progress=False, plots=False).table.set_index("key")
    os_key, lin_key = opensees.key, runs[1].key
    assert "/py:shaketable.specimens.examples:linear_sdof_specimen/" in os_key
    for t in (serial, dask):
        assert t.loc[os_key, "error"] == "" and t.loc[os_key, "finite"], t.loc[os_key, "error"]
    assert dask.loc[os_key, "acceleration_sha256"] == serial.loc[os_key, "acceleration_sha256"]
    assert dask.loc[os_key, "pid"] != serial.loc[os_key, "pid"], "the Dask run ran in this process"
    d = abs(serial.loc[os_key, "rms_table_acceleration"] - serial.loc[lin_key, "rms_table_acceleration"])
    assert d / serial.loc[lin_key, "rms_table_acceleration"] < 2e-2


def test_the_docs_example_runs(plant_fmu, controller_fmu):
    """docs/opensees.md's "Bring your model" block, as written but 1 s long: a
    yielding Steel01 storey of 1200 kg on the table loads it (peak force at
    least the mass times a tenth of a g's worth of the signal's peak)."""
    import pathlib
    import re

    root = pathlib.Path(__file__).resolve().parents[2]
    text = (root / "docs" / "opensees.md").read_text()
    code = re.search(r"## Bring your model\n\n```python\n(.*?)```", text, re.S).group(1)
    assert "n_steps=50_000" in code
    env = {}
    cwd = pathlib.Path.cwd()
    try:
        import os

        os.chdir(root)
        exec(code.replace("n_steps=50_000", "n_steps=5_000"), env)
    finally:
        os.chdir(cwd)
    out = env["out"]
    assert np.all(np.isfinite(out["base_force"])) and np.all(np.isfinite(out["roof"]))
    assert _peak(out["base_force"]) > 1200.0 * 0.1 * _peak(out["table_acceleration"])


def test_sweep_cli_takes_a_specimen_factory(capsys, tmp_path):
    from shaketable.sweep import main

    fac = "shaketable.specimens.examples:bouc_wen_sdof_specimen"
    assert main(["--freq", "3,6", "--mass-ratio", "0.1", "--dob", "on", "--duration", "7",
                 "--specimen-factory", fac, "--out", str(tmp_path), "--dry-run"]) == 0
    keys = capsys.readouterr().out.split()
    assert len(keys) == 2 and all(f"/py:{fac}/" in k for k in keys), keys


def test_the_load_cell_measures_the_opensees_base_force(plant_fmu, controller_fmu):
    """With compensator = load_cell the OpenSees specimen's base force reaches
    the controller through the plant's load cell: its reading is the base force
    the master set at each point, bit for bit (the load cell's errors are off by
    default), and the load-cell compensation acts on it (its command is not 0)."""
    ctrl = {**CTRL, "compensator": "load_cell"}
    out = run_closed_loop(plant_fmu, controller_fmu, EXTERNAL, ctrl, int(round(1.5 / H)),
                          specimen=ex.linear_sdof_specimen())
    d = out["base_force"]
    assert np.all(np.isfinite(d)) and _peak(d) > 100.0
    assert np.array_equal(out["specimen_force_sensor"], d)
    assert _peak(out["dob_command"]) > 0.0
