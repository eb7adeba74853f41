#!/usr/bin/env bash
# Every benchmark in one command (bench/README.md): packages the FMUs, runs
# criterion (cargo bench -p bench), the fmpy overhead measurement, the native
# master's sweeps (bench/native_sweep.py), the OpenSees
# specimens' cost per step (bench/opensees_cost.py), the
# callgrind instruction counts and the runner's `paper` command, then writes
# the table to target/bench/summary.md.
# Takes about 9 minutes. Not part of tests/run.sh: speed is measured here only.
#
#   bench/run.sh                  # everything
#   REFERENCE_FEEDTHROUGH_FMU=path/Feedthrough.fmu bench/run.sh   # and the C master against it
#   bench/run.sh closed_loop      # only the criterion benchmarks matching a filter (no fmpy, no paper)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
target=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
mkdir -p "$target/bench"

echo "== Packaging the FMUs"
cargo run --release -p packaging

echo "== Criterion (cargo bench -p bench)"
cargo bench -p bench -- "$@"

if [ $# -eq 0 ]; then
    echo "== Variable steps against fixed, in alternating chunks (closed_loop ... plant-ratio)"
    cargo build --release -p bench --bin closed_loop
    for s in linear-6.6Hz external bouc-wen; do
        "$target/release/closed_loop" "$s" dob 200000 plant-ratio
    done

    echo "== fmpy overhead (bench/fmpy_overhead.py)"
    [ -x .venv/bin/python ] || tests/setup-python.sh
    .venv/bin/python bench/fmpy_overhead.py

    echo "== A C master: our pair against trivial C FMUs (bench/c_master.py)"
    counts=$(command -v valgrind >/dev/null && echo --instructions || true)
    .venv/bin/python bench/c_master.py $counts
    if [ -n "${REFERENCE_FEEDTHROUGH_FMU:-}" ]; then
        .venv/bin/python bench/c_master.py $counts --trivial-fmu "$REFERENCE_FEEDTHROUGH_FMU"
    else
        echo "REFERENCE_FEEDTHROUGH_FMU is not set: no figures against the Reference FMUs' Feedthrough.fmu"
    fi

    echo "== Sweeps: the native master against the Python loop (bench/native_sweep.py)"
    if .venv/bin/python -c "import shaketable_native" 2>/dev/null; then
        .venv/bin/python bench/native_sweep.py
    else
        echo "shaketable_native cannot be imported here (see tests/setup-python.sh's warning): no native figures"
    fi

    echo "== OpenSees specimens against Specimen.fmu (bench/opensees_cost.py)"
    if .venv/bin/python -c "from shaketable.specimens import import_opensees; import_opensees()" 2>/dev/null; then
        .venv/bin/python bench/opensees_cost.py
    else
        echo "openseespy cannot be imported here: no OpenSees figures"
    fi

    echo "== Instructions per step (bench/instructions.sh, callgrind)"
    bench/instructions.sh

    echo "== cargo run --release -- paper"
    cargo build --release -p runner  # build outside the timing
    start=$(date +%s.%N)
    cargo run --release -- paper --out "$target/bench/paper"
    end=$(date +%s.%N)
    python3 -c "print(f'{$end - $start:.2f}')" > "$target/bench/paper_seconds.txt"
    echo "paper: $(cat "$target/bench/paper_seconds.txt") s"
fi

echo "== Summary"
python3 bench/summarize.py "$target"
