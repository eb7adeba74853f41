"""Every code block of README.md and of the sub-READMEs runs, as written or with a shorter duration.

Python blocks are executed (stop times shortened, outputs into a temporary directory). Shell blocks are split
into commands; each command must match one of RULES below, which either runs it (the runner with a 2 s
duration, packaging, the SSP build, the sweep's planner) or names why it is not run here (it is this test
suite itself, or takes minutes) and checks that what it calls exists. A command no rule knows fails the test,
so a new README command cannot go untested.
"""

import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
READMES = ["README.md", "runner/README.md", "python/README.md", "ssp/README.md", "bench/README.md",
           "conformance/README.md"] + sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))
RUNNER = ROOT / "target" / "release" / "shaketable"
RECORD = ROOT / "runner" / "tests" / "data" / "peer-nga-header.AT2"


def blocks(lang):
    """(file, index, code) of every ```lang block."""
    out = []
    for f in READMES:
        for i, code in enumerate(re.findall(rf"```{lang}\n(.*?)```", (ROOT / f).read_text(), re.S)):
            out.append((f, i, code))
    return out


def commands(code):
    """The commands of a shell block: continuation lines joined, comments and blank lines dropped."""
    text = code.replace("\\\n", " ")
    return [c.split(" #")[0].strip() for c in text.splitlines() if c.strip() and not c.lstrip().startswith("#")]


def run(argv, **kw):
    r = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600, **kw)
    assert r.returncode == 0, f"{' '.join(map(str, argv))} failed:\n{r.stderr[-3000:]}"
    return r


def runner(args, tmp):
    """`shaketable ARGS` through the built binary (what `cargo run --release --` runs), 2 s, into tmp."""
    if not RUNNER.is_file():
        pytest.fail(f"{RUNNER} is missing: cargo build --release -p runner", pytrace=False)
    args = [str(RECORD) if a == "record.AT2" else a for a in args]
    if args and args[0] in ("paper", "run"):
        for opt in ("--out", "--duration"):
            if opt in args:
                i = args.index(opt)
                del args[i:i + 2]
        args += ["--duration", "2", "--out", str(tmp / "out")]
    run([str(RUNNER), "--no-build", *args])


def packaging(args):
    """Packaging as the README writes it. Under tests/run.sh (SHAKETABLE_PORTABLE=1) the archives the other
    tests load are the portable ones, so a plain run is made portable too rather than replace them."""
    if os.environ.get("SHAKETABLE_PORTABLE") == "1" and "--portable" not in args:
        args = ["--portable", *args]
    run([str(ROOT / "target" / "release" / "packaging"), *args])


def not_run(why, *paths):
    """A command left to its own run: what it needs must exist."""
    for p in paths:
        f = ROOT / p
        assert f.exists(), f"{p} is named by a README but missing ({why})"
        if f.suffix == ".sh":
            assert os.access(f, os.X_OK), f"{p} is not executable"
            run(["bash", "-n", str(f)])


RULES = [
    (r"cargo run --release -- (.*)", lambda m, t: runner(shlex.split(m[1]), t)),
    (r"shaketable (.*)", lambda m, t: runner(shlex.split(m[1]), t)),
    (r"cargo run --release -p packaging", lambda m, t: packaging([])),
    (r"cargo run --release -p packaging -- --portable", lambda m, t: packaging(["--portable"])),
    (r"cargo run --release -p packaging -- .*--add-binary .*",
     lambda m, t: not_run("it needs libraries built on Windows or macOS; packaging/tests/platforms.rs packages "
                          "renamed copies of the Linux ones this way", "packaging/tests/platforms.rs")),
    (r"cargo build --release -p fmu-plant -p fmu-controller -p fmu-specimen --features "
     r"fmu-plant/fmi3,fmu-controller/fmi3,fmu-specimen/fmi3 --target-dir target/fmi3-build",
     lambda m, t: not_run("it compiles the FMI 3.0 libraries, minutes; packaging runs this build (same "
                          "packages, features and target directory) every time", "packaging/src/fmi3.rs")),
    (r"cargo build --release -p fmu-plant -p fmu-controller -p fmu-specimen", lambda m, t: run(m[0].split())),
    (r"tests/setup-python\.sh", lambda m, t: not_run("it made the environment these tests run in",
                                                      "tests/setup-python.sh")),
    (r"cargo install --path runner", lambda m, t: not_run("it compiles the runner again, minutes",
                                                           "runner/Cargo.toml")),
    (r"tests/run\.sh", lambda m, t: not_run("it is this test suite", "tests/run.sh")),
    (r"bench/run\.sh", lambda m, t: not_run("about 9 minutes", "bench/run.sh")),
    (r"cargo bench -p bench", lambda m, t: not_run("criterion, minutes", "bench/benches/fmi.rs")),
    (r"bench/instructions\.sh", lambda m, t: not_run("callgrind, minutes", "bench/instructions.sh")),
    (r"\.venv/bin/python bench/fmpy_overhead\.py", lambda m, t: not_run("minutes", "bench/fmpy_overhead.py")),
    (r"python3 bench/summarize\.py", lambda m, t: not_run("it summarises bench/run.sh's results",
                                                          "bench/summarize.py")),
    (r"python -m pip install -e \./python", lambda m, t: not_run("it changes the environment; "
                                                                "tests/setup-python.sh does it", "python/pyproject.toml")),
    (r"python3 ssp/build\.py", lambda m, t: run([sys.executable, "ssp/build.py"])),
    (r"(?:\.venv/bin/)?python -m shaketable\.sweep (.*)",
     lambda m, t: run([sys.executable, "-m", "shaketable.sweep", *shlex.split(m[1]), "--dry-run"])),
    (r"pip install 'shaketable\[opensees\]'", lambda m, t: not_run("it changes the environment; "
                                                                    "tests/setup-python.sh installs openseespy",
                                                                    "python/pyproject.toml")),
    (r"\.venv/bin/python -m shaketable\.specimens\.examples (\S+)", lambda m, t: opensees_example(m[1])),
    (r"\.venv/bin/python bench/opensees_cost\.py", lambda m, t: not_run("minutes", "bench/opensees_cost.py")),
    (r"\.venv/bin/python bench/c_master\.py", lambda m, t: c_master(t)),
    (r"\.venv/bin/python bench/c_master\.py --trivial-fmu \S+", lambda m, t: c_master_other(t)),
    (r"\.venv/bin/python bench/native_sweep\.py", lambda m, t: not_run("minutes", "bench/native_sweep.py")),
    (r'python -m pip install "maturin>=1\.9,<2"', lambda m, t: not_run("it changes the environment; "
                                                                       "tests/setup-python.sh does it",
                                                                       "tests/setup-python.sh")),
    (r"maturin build --release -m shaketable-native/Cargo\.toml -i \.venv/bin/python --out target/wheels",
     lambda m, t: not_run("it compiles the extension, minutes; tests/setup-python.sh does it",
                          "shaketable-native/Cargo.toml", "shaketable-native/pyproject.toml")),
    (r"python -m pip install target/wheels/shaketable_native-\*\.whl",
     lambda m, t: not_run("it changes the environment; tests/setup-python.sh does it", "tests/setup-python.sh")),
]


def c_master(tmp):
    """The C master in one short chunk: it builds, steps all four pairings and writes its JSON."""
    out = tmp / "c_master.json"
    run([sys.executable, "bench/c_master.py", "--steps", "200", "--chunks", "1", "--out", str(out)])
    r = json.loads(out.read_text())
    assert set(r) == {"trivial", "quiet", "loaded"} and r["trivial"] == "bench/c-master/trivial_fmu.c"


STAND_IN = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="standin" guid="{standin}" generationTool="test_readme.py">
  <CoSimulation modelIdentifier="standin"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="10" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="7" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="19" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>
"""


def c_master_other(tmp):
    """The C master with another FMU in the trivial seats: trivial_fmu.c packed as an FMU whose
    variables are named on the command line (the defaults name the Reference FMUs' Feedthrough)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    so = tmp / "standin.so"
    run([cc, "-O3", "-shared", "-fPIC", "-o", str(so), str(ROOT / "bench" / "c-master" / "trivial_fmu.c")])
    fmu = tmp / "standin.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", STAND_IN)
        z.write(so, "binaries/linux64/standin.so")
    out = tmp / "c_master_standin.json"
    base = [sys.executable, "bench/c_master.py", "--steps", "200", "--chunks", "1", "--trivial-fmu", str(fmu)]
    refused = subprocess.run(base + ["--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert refused.returncode != 0 and "has no Real variable 'Float64_discrete_output'" in refused.stderr
    counts = ["--instructions"] if shutil.which("valgrind") else []
    run(base + ["--trivial-output", "y", "--trivial-input", "u", "--trivial-integer", "k", "--out", str(out), *counts])
    r = json.loads(out.read_text())
    assert r["trivial"] == "standin.fmu (test_readme.py)"
    assert all(r[k]["pair_trivial"] > 0 and r[k]["pair_ours"] > 0 for k in ("quiet", "loaded"))
    if counts:
        # callgrind counts inside the master's run(): a trivial_fmu.c pair is about 300 instructions a step
        # (the master's own sine among them), ours about 2,700; nothing counted would read 0.
        n = r["instructions"]
        assert 100 < n["pair_trivial"] < 1000 and n["pair_ours"] > 3 * n["pair_trivial"], n


def opensees_example(name):
    """An OpenSees example on the closed-loop table, 0.2 s instead of 4 (it needs openseespy)."""
    pytest.importorskip("openseespy", reason="openseespy is not installed in this Python: tests/setup-python.sh "
                        "installs it from tests/requirements.txt where PyPI has a wheel for this platform, and "
                        "warns where it has none")
    run([sys.executable, "-m", "shaketable.specimens.examples", name, "--duration", "0.2"])


SHELL = [(f, i, c) for lang in ("sh", "console") for f, i, code in blocks(lang) for c in commands(code)]


@pytest.mark.parametrize("readme, index, command", SHELL, ids=[f"{f}:{c[:40]}" for f, _, c in SHELL])
def test_shell_commands_run(readme, index, command, tmp_path, plant_fmu):
    for pattern, action in RULES:
        m = re.fullmatch(pattern, command)
        if m:
            action(m, tmp_path)
            return
    pytest.fail(f"{readme}: no rule of tests/python/test_readme.py knows {command!r}")


def test_every_python_block_is_run_somewhere():
    known = {("README.md", 0), ("README.md", 1), ("python/README.md", 0), ("python/README.md", 1),  # here
             ("ssp/README.md", 0), ("ssp/README.md", 1), ("ssp/README.md", 2),  # tests/python/test_ssp.py
             ("docs/opensees.md", 0),  # tests/python/test_opensees.py
             ("docs/interface.md", 0)}  # tests/python/test_fmi3.py
    assert {(f, i) for f, i, _ in blocks("python")} == known


def _python(readme, index):
    return next(c for f, i, c in blocks("python") if (f, i) == (readme, index))


def test_fmpy_simulate_examples_run(monkeypatch, plant_fmu, controller_fmu):
    monkeypatch.chdir(ROOT)
    env = {}
    exec(_python("README.md", 0).replace("stop_time=40", "stop_time=1"), env)
    assert len(env["ref"]) > 1000 and len(env["res"]) > 10
    assert env["res"]["time"][-1] == 2.0  # the plant ran to its stop time


def test_closed_loop_example_runs_with_any_start_value_type(monkeypatch, plant_fmu, controller_fmu):
    code = _python("README.md", 1)
    assert "int(40 / h)" in code and "K_b=3.47e5" in code and "dob_enabled=True" in code
    monkeypatch.chdir(ROOT)
    env = {}
    exec(code.replace("int(40 / h)", "int(0.5 / h)"), env)
    acc = env["acc"]
    assert len(acc) == 2500
    # 0.5 s into the built-in signal's 2 s ramp the table moves, but gently:
    # the ramp's weight is below 0.15 and the signal's peak is about 4 m/s².
    assert all(math.isfinite(a) for a in acc)
    assert 0 < max(abs(a) for a in acc) < 1.0
    # The Real start value arrived as a Real (a setInteger would have refused or truncated it).
    plant, p = env["plant"], env["p"]
    assert plant.getReal([p["K_b"]]) == [3.47e5]


def test_python_package_sweep_example_runs(monkeypatch, tmp_path, plant_fmu, controller_fmu):
    code = _python("python/README.md", 1)
    small = (code.replace('"1:20:12:log"', '"4:8:2"').replace("[0.1, 0.2, 0.4]", "[0.2]")
             .replace('"out/sweep"', repr(str(tmp_path / "sweep"))))
    assert small != code
    monkeypatch.chdir(ROOT)
    env = {}
    exec(small, env)
    t = env["res"].table
    # 2 frequencies x 1 mass ratio x DOB off/on, plus the bare table without and with the DOB.
    assert len(t) == 6 and (t["error"].fillna("") == "").all()


def test_native_master_example_runs(monkeypatch, plant_fmu, controller_fmu):
    from shaketable import native

    if not native.available():
        pytest.skip(f"{native.UNAVAILABLE}; tests/setup-python.sh builds and installs it with maturin, "
                    f"which needs only the Rust toolchain")
    code = _python("python/README.md", 0)
    small = code.replace("n_steps=200_000", "n_steps=2_000")
    assert small != code
    monkeypatch.chdir(ROOT)
    env = {}
    exec(small, env)
    # 2000 steps of 0.2 ms: 0.4 s into the built-in signal's ramp, the table moves a little.
    a = env["out"]["table_acceleration"]
    assert a.shape == (2000,) and 0 < abs(a).max() < 1.0
