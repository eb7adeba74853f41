#!/usr/bin/env bash
# Creates .venv (Python virtual environment) with what the tests need.
# Idempotent: re-running only installs what is missing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/.venv"
python=${PYTHON:-python3}
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
# From the root: requirements.txt names the package as ./python (pip reads
# relative paths from the working directory).
cd "$root"
# openseespy is optional: where it cannot be installed, the rest is, and the
# OpenSees tests skip saying why.
if ! "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$root/tests/requirements.txt"; then
    echo "warning: retrying without openseespy; tests/python/test_opensees.py will skip" >&2
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        -r <(grep -v '^openseespy' "$root/tests/requirements.txt")
fi
# Other FMI masters (libcosim, Ecos): optional. If the set cannot be installed
# as a whole, each is tried alone; whatever is missing makes its tests skip.
masters="$root/tests/requirements-masters.txt"
if ! "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$masters"; then
    grep -v '^[[:space:]]*\(#\|$\)' "$masters" | while read -r req; do
        "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$req" \
            || echo "warning: could not install $req; the tests that need it will skip" >&2
    done
fi
# The native master (shaketable-native/: the runner's master as the extension
# module shaketable_native), built with maturin into target/wheels/ and
# installed; the same wheel file installs on a Dask worker (python/README.md).
# Where it cannot be built, the sweeps fall back to the Python loop.
if "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "maturin>=1.9,<2" \
    && "$venv/bin/maturin" build --release --quiet -m "$root/shaketable-native/Cargo.toml" \
        -i "$venv/bin/python" --out "$root/target/wheels"; then
    wheel=$(ls -t "$root"/target/wheels/shaketable_native-*.whl | head -n 1)
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$wheel"
    echo "native master installed: $wheel"
else
    echo "warning: could not build the shaketable_native wheel (shaketable-native/); sweeps use the Python loop," \
        "and tests/run.sh stops (pytest run by hand skips the native master's tests)" >&2
fi
echo "Python environment ready: $venv"
