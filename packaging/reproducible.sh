#!/usr/bin/env bash
# Two builds of one commit give the same library, byte for byte: builds the
# three host libraries into target/release (tests/python/test_portable.py
# compares them with the portable ones), then DobController's again in a fresh
# target directory, and compares the two.
# Its XML's generationDateAndTime is the commit's date (model-description/build.rs),
# so nothing in the binary depends on when or where it was built.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
built=target/release/libfmu_controller.so
cargo build --release -p fmu-plant -p fmu-controller -p fmu-specimen --quiet
again=$(mktemp -d)
trap 'rm -rf "$again"' EXIT
CARGO_TARGET_DIR="$again" cargo build --release -p fmu-controller --quiet
if cmp -s "$built" "$again/release/libfmu_controller.so"; then
    echo "reproducible: two builds of $(git rev-parse --short HEAD 2>/dev/null || echo this tree) give the same libfmu_controller.so ($(stat -c %s "$built") bytes)"
else
    echo "packaging/reproducible.sh: a second build of libfmu_controller.so differs from the first" >&2
    cmp "$built" "$again/release/libfmu_controller.so" | head -3 >&2 || true
    exit 1
fi
