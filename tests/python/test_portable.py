"""The portable binaries (glibc 2.17, cargo-zigbuild) compute what the host build computes, to the last bit.

tests/run.sh packages with ``--portable`` (SHAKETABLE_PORTABLE=1), and packaging/reproducible.sh has built the
host libraries (target/release/libfmu_*.so). Each FMU's cross-check case (crosscheck/<id>/) is simulated
by fmpy twice: from the archive as packaged, and from the same archive with the host library in its place.
Both libraries come from the same Rust code and link the same glibc at run time, so every output must be equal
bit for bit.
"""

import os
import pathlib
import shutil
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from test_conformance import CROSSCHECK, FMUS, _read_opt

ROOT = pathlib.Path(__file__).resolve().parents[2]
LIBS = {"ShakingTable": "fmu_plant", "DobController": "fmu_controller", "Specimen": "fmu_specimen"}


def _simulate(directory, model):
    d = CROSSCHECK / model
    opt = _read_opt(d / f"{model}_ref.opt")
    names = list(read_csv(str(d / f"{model}_ref.csv")).dtype.names[1:])
    return simulate_fmu(str(directory), start_time=opt["StartTime"], stop_time=opt["StopTime"],
                        output_interval=opt["StepSize"], relative_tolerance=opt["RelTol"],
                        input=read_csv(str(d / f"{model}_in.csv")), output=names)


@pytest.mark.skipif(os.environ.get("SHAKETABLE_PORTABLE") != "1",
                    reason="needs the portable archives: tests/run.sh builds them and sets SHAKETABLE_PORTABLE=1; "
                           "alone, run `cargo run --release -p packaging -- --portable` and then this file with "
                           "SHAKETABLE_PORTABLE=1")
@pytest.mark.parametrize("model", FMUS)
def test_portable_and_host_binaries_agree_bit_for_bit(model, tmp_path):
    host = ROOT / "target" / "release" / f"lib{LIBS[model]}.so"
    if not host.is_file():
        pytest.fail(f"{host} is missing: cargo build --release -p fmu-plant -p fmu-controller -p fmu-specimen",
                    pytrace=False)
    portable_dir, host_dir = tmp_path / "portable", tmp_path / "host"
    with zipfile.ZipFile(ROOT / "target" / "fmu" / f"{model}.fmu") as z:
        z.extractall(portable_dir)
    shutil.copytree(portable_dir, host_dir)
    inside = host_dir / "binaries" / "linux64" / f"{model}.so"
    assert inside.read_bytes() != host.read_bytes(), "the packaged library is the host build's: not portable"
    shutil.copyfile(host, inside)
    a, b = _simulate(portable_dir, model), _simulate(host_dir, model)
    assert a.dtype.names == b.dtype.names and len(a) == len(b)
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name]), f"{model}: {name} differs between the portable and host builds"
