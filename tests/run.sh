#!/usr/bin/env bash
# The one test command: builds and packages the FMUs, runs every Rust test and
# every Python test (fmpy and other FMI tools), from a fresh clone.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

echo "== Formatting and lints (cargo fmt, clippy with warnings as errors)"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings

echo "== Python environment"
tests/setup-python.sh

echo "== Packaging the FMUs (portable: glibc 2.17, with cargo-zigbuild from .venv)"
cargo run --release -p packaging -- --portable
# packaging/tests/platforms.rs then holds every binary to the glibc 2.17 floor.
export SHAKETABLE_PORTABLE=1

echo "== Rust tests"
cargo test --workspace --release

echo "== Host libraries, and a reproducible build (DobController's library built twice)"
packaging/reproducible.sh

echo "== Valgrind memcheck (conformance misuse suite)"
conformance/valgrind.sh

echo "== Python tests"
.venv/bin/python -m pytest tests/python -q -p no:cacheprovider
