"""What the command-line tools print when something is wrong, or expected to be refused.

Every error of `python -m shaketable.sweep` is one line on stderr with exit code 2 (the runner's are tested in
runner/tests/cli.rs), and packaging's wrong-GUID probe reports in one line that it passed rather than printing
the FMU's refusal, which reads as a failure.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("args, says", [
    (["--freq", "1:20:bad"], "1:20:bad"),
    (["--preset", "papr"], "papr"),
    (["--duration", "5"], "shorter than one 32768-point Welch segment"),
    (["--duration", "abc"], "--duration"),
    (["--mass-ratio", "0.1,x"], "0.1,x"),
    (["--compensator", "loadcell"], "unknown compensator 'loadcell'"),
    (["--dob", "off", "--compensator", "load_cell"], "load_cell contradicts --dob off"),
])
def test_sweep_errors_are_one_line(tmp_path, args, says):
    r = subprocess.run([sys.executable, "-m", "shaketable.sweep", *args, "--out", str(tmp_path), "--dry-run"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0] and "Traceback" not in r.stderr, r.stderr


def test_packaging_reports_the_wrong_guid_probe_in_one_line(plant_fmu):
    exe = ROOT / "target" / "release" / "packaging"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: run `cargo run --release -p packaging` first", pytrace=False)
    # Under tests/run.sh the archives the other tests load are the portable ones: keep them so.
    portable = ["--portable"] if os.environ.get("SHAKETABLE_PORTABLE") == "1" else []
    r = subprocess.run([str(exe), *portable], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    passed = [l for l in r.stderr.splitlines() if "wrong-GUID probe passed" in l]
    assert len(passed) == 3, r.stderr  # one per FMU
    assert "fmi2Error" not in r.stderr and "does not match" not in r.stderr, r.stderr


def test_ctrl_c_stops_a_dask_sweep_once_without_tracebacks(tmp_path, plant_fmu, controller_fmu):
    """Was: on Ctrl-C each Dask worker printed a KeyboardInterrupt traceback before the clean message. Ctrl-C
    in a terminal sends SIGINT to the whole foreground process group; here the sweep runs in a group of its
    own and gets the same, once a first result is on disk."""
    import os
    import signal
    import time

    out = tmp_path / "sweep"
    p = subprocess.Popen([sys.executable, "-m", "shaketable.sweep", "--grid", "--freq", "1:20:12:log",
                          "--mass-ratio", "0.05:0.5:8:log", "--duration", "40", "--out", str(out), "--no-progress"],
                         cwd=ROOT, stderr=subprocess.PIPE, text=True, start_new_session=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    results = out / "results.jsonl"
    deadline = time.monotonic() + 120
    while not (results.exists() and results.read_text().count("\n") >= 2) and time.monotonic() < deadline:
        time.sleep(0.2)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    assert "interrupted:" in err and "the same command resumes" in err, err[-3000:]
