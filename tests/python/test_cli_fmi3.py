"""`shaketable --fmi 3` runs the FMI 3.0 archives (target/fmu/fmi3/) through the runner's own master.

Both archive sets wrap the same model code and the same variable table and the master makes the same calls, so
the CSV of a `--fmi 3` run must equal the `--fmi 2` one byte for byte (the runner prints every f64 with its
shortest round-trip representation, so equal text is equal bits). Errors are one line on stderr.
"""

import json
import shutil
import subprocess
import zipfile

import pytest

from conftest import FMU_DIR, ROOT
from masters import runner_binary

FMI3_DIR = FMU_DIR / "fmi3"
SCENARIO_FILES = sorted((ROOT / "runner" / "scenarios").glob("*.toml"))


def shaketable(*args, timeout=120):
    """`shaketable --no-build ARGS` (the FMUs are built by the fixtures' packaging run)."""
    return subprocess.run([str(runner_binary()), "--no-build", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def ok(*args):
    r = shaketable(*args)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout


def one_line_error(*args, code=1):
    r = shaketable(*args)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == code, r.stderr
    assert len(lines) == 1 and lines[0].startswith("shaketable: error: "), r.stderr
    return lines[0]


@pytest.fixture(scope="module", autouse=True)
def fmi3_archives(plant_fmu):
    for name in ("ShakingTable", "DobController", "Specimen"):
        if not (FMI3_DIR / f"{name}.fmu").is_file():
            pytest.fail(f"{FMI3_DIR / name}.fmu is missing: run `cargo run --release -p packaging`", pytrace=False)


@pytest.mark.parametrize("args", [
    ["--specimen", "6.6"],
    ["--specimen-fmu", "--master", "jacobi"],
], ids=["table1-gauss-seidel", "specimen-fmu-jacobi"])
def test_the_fmi3_csv_equals_the_fmi2_csv(tmp_path, args):
    out = {}
    for v in (2, 3):
        stdout = ok("--fmi", v, "run", *args, "--duration", "2", "--no-pilot", "--no-baseline", "--csv",
                    "--out", tmp_path / f"fmi{v}")
        assert f"FMI {v}.0)" in stdout, stdout
        settings = json.loads((tmp_path / f"fmi{v}" / "metrics.json").read_text())["settings"]
        assert settings["fmi"] == f"FMI {v}.0", settings
        assert settings["plant_fmu"]["fmi_version"] == v, settings["plant_fmu"]
        (csv,) = (tmp_path / f"fmi{v}").glob("*.csv")
        out[v] = csv.read_bytes()
    assert out[2].count(b"\n") == 10_001 + 1  # header and t_0 .. t_10000 (2 s at Ts = 2e-4 s)
    assert out[3] == out[2]


def test_an_explicit_fmi3_directory_runs_what_its_archives_declare(tmp_path):
    stdout = ok("--fmu-dir", FMI3_DIR, "run", "--duration", "1", "--no-pilot", "--out", tmp_path)
    assert "FMI 3.0)" in stdout, stdout


def test_fmi_4_and_wrong_archives_are_one_line_errors(tmp_path):
    assert "invalid value '4' for '--fmi <VERSION>'" in one_line_error("--fmi", "4", "run", code=2)
    e = one_line_error("--fmi", "3", "--fmu-dir", FMU_DIR, "run", "--duration", "1", "--no-pilot")
    assert "ShakingTable.fmu is an FMI 2.0 archive, but --fmi 3 asks for FMI 3.0" in e, e
    (tmp_path / "ShakingTable.fmu").write_text("not a zip archive")
    e = one_line_error("--fmi", "3", "--fmu-dir", tmp_path, "run", "--duration", "1")
    assert "unzipping" in e and "ShakingTable.fmu" in e, e


def test_an_fmi3_archive_of_another_build_is_refused_with_the_fmus_message(tmp_path):
    """The instantiationToken of the description is not the binary's: fmi3InstantiateCoSimulation fails and
    says why; the runner's one line carries that message."""
    src = FMI3_DIR / "ShakingTable.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(tmp_path / src.name, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'instantiationToken="{', b'instantiationToken="{0', 1)
            zout.writestr(item, data)
    shutil.copy(FMI3_DIR / "DobController.fmu", tmp_path)
    e = one_line_error("--fmu-dir", tmp_path, "run", "--duration", "1", "--out", tmp_path / "out")
    assert "instantiating ShakingTable (FMI 3.0) from" in e, e
    assert "FMU log: [fmi3Error] [logStatusError] fmi3InstantiateCoSimulation: instantiationToken" in e, e


def test_the_fmi3_fmus_log_messages_reach_the_error(tmp_path):
    e = one_line_error("--fmi", "3", "run", "--duration", "1", "--set", "plant.M_b=-5",
                       "--out", tmp_path)
    assert "returned fmi3Error; FMU log: [fmi3Error] [logStatusError] fmi3SetFloat64: M_b = -5 kg" in e, e


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=[p.stem for p in SCENARIO_FILES])
def test_every_scenario_file_runs_with_fmi3(tmp_path, path):
    """2 s of every scenario of the file, with the pilot, each with its bare-table baseline (about 0.3 s)."""
    stdout = ok("--fmi", "3", "run", "--scenarios", path, "--duration", "2", "--jobs", "2", "--out", tmp_path)
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["settings"]["fmi"] == "FMI 3.0"
    names = [s["name"] for s in m["scenarios"]]
    declared = [line.split("=", 1)[1].strip().strip('"') for line in path.read_text().splitlines()
                if line.startswith("name")]
    assert set(declared) <= set(names), (declared, names)
    assert all(s["rms_table_acceleration"] > 0 for s in m["scenarios"]), stdout


def test_calibrate_and_paper_take_fmi3_too(tmp_path):
    """`calibrate` identifies the same actuator to the last digit through either version (same bits in, same
    least squares); `paper` names the version in report.md."""
    nominal = {}
    for v in (2, 3):
        out = tmp_path / f"cal{v}"
        assert f"from the FMI {v}.0 run" in ok("--fmi", v, "calibrate", "--duration", "4", "--out", out)
        nominal[v] = [line for line in (out / "nominal.txt").read_text().splitlines() if not line.startswith("#")]
    assert len(nominal[3]) == 3 and nominal[3] == nominal[2], nominal
    ok("--fmi", "3", "paper", "--duration", "2", "--no-pilot", "--out", tmp_path / "paper")
    assert "- **FMI version**: FMI 3.0" in (tmp_path / "paper" / "report.md").read_text()
