"""The PSD deviation of the 13.2 Hz specimen from the bare table under each
compensator (none, the paper's DOB, dob_corrected, load_cell), like the
paper's Fig. 8, from runs of the `shaketable` runner.

    python -m shaketable.compensator_figure [--runner target/release/shaketable] [--out docs/img/fig-compensators-13.2Hz.png]

Each compensator is one `shaketable run --specimen 13.2 --seed 2005` with its
bare-table baseline (same controller), Gauss–Seidel, 40 s.
"""

import argparse
import pathlib
import subprocess
import tempfile

import numpy as np

from .spectra import deviation_db

CASES = [
    ("none", ["--set", "controller.dob_enabled=false"]),
    ("paper DOB", ["--set", "controller.compensator=dob"]),
    ("dob_corrected", ["--set", "controller.compensator=dob_corrected"]),
    ("load_cell", ["--set", "controller.compensator=load_cell"]),
]


def acceleration(csv):
    names = csv.read_text().split("\n", 1)[0].replace('"', "").split(",")
    col = names.index("plant.table_acceleration")
    return np.loadtxt(csv, delimiter=",", skiprows=1, usecols=[col])


def run(runner, out, extra, specimen):
    cmd = [runner, "--no-build", "run", "--csv", "--seed", "2005", "--specimen", specimen, "--out", str(out)] + extra
    subprocess.run(cmd, check=True, capture_output=True)
    return acceleration(next(p for p in out.glob("*.csv")))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", default="target/release/shaketable")
    ap.add_argument("--out", default="docs/img/fig-compensators-13.2Hz.png")
    a = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in CASES:
            d = pathlib.Path(tmp) / label.replace(" ", "_")
            loaded = run(a.runner, d / "loaded", extra + ["--no-baseline"], "13.2")
            bare = run(a.runner, d / "bare", extra + ["--no-baseline"], "none")
            f, dev = deviation_db(loaded, bare)
            worst = dev[np.argmax(np.abs(dev))]
            # dob_corrected dashed, so that it shows where it lies on load_cell.
            ax.plot(f, dev, ls="--" if label == "dob_corrected" else "-", label=f"{label} (worst {worst:+.2f} dB)")
    ax.axhspan(-0.5, 0.5, color="0.85", zorder=0, label="±0.5 dB")
    ax.set_xscale("log")
    ax.set_xlim(0.5, 20)
    # The band's ends and the decades between, as plain numbers.
    ticks = [0.5, 1, 2, 5, 10, 20]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.set_xticks([], minor=True)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("PSD deviation from the bare table [dB]")
    ax.set_title("13.2 Hz specimen (590 kg, ζ = 0.001), each compensator vs the bare table under it")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower left")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
