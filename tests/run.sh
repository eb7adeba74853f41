#!/usr/bin/env bash
# The one test command: builds and packages the FMUs, runs every Rust test and
# every Python test (fmpy and other FMI tools), from a fresh clone.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# Each phase says when it began (seconds since the start), so a slow one shows.
phase() { echo "== $1 (at ${SECONDS} s)"; }

phase "Formatting and lints (cargo fmt, clippy with warnings as errors)"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings

phase "Python environment"
tests/setup-python.sh
# The native master is this project's own wheel and needs only the Rust toolchain,
# so here its absence is a failure, not a skip (the Python loop is the fallback for
# machines that run sweeps without Rust, not for this one).
.venv/bin/python -c "import shaketable_native" || {
    echo "tests/run.sh: shaketable_native is not importable: tests/setup-python.sh could not build or" \
        "install its wheel (its warning above says why)" >&2
    exit 1
}

phase "Packaging the FMUs (portable: glibc 2.17, with cargo-zigbuild from .venv)"
cargo run --release -p packaging -- --portable
# packaging/tests/platforms.rs then holds every binary to the glibc 2.17 floor.
export SHAKETABLE_PORTABLE=1

phase "Rust tests"
cargo test --workspace --release

phase "Host libraries, and a reproducible build (DobController's library built twice)"
packaging/reproducible.sh

phase "Valgrind memcheck (conformance misuse suite)"
conformance/valgrind.sh

phase "Python tests"
# -rs: every skipped test is listed with its reason (docs/tests.md says which may skip).
.venv/bin/python -m pytest tests/python -q -rs -p no:cacheprovider
echo "== All tests passed in ${SECONDS} s"
