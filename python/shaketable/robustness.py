"""The compensators under eight plant-error cases, nominal and calibrated, by
running the `shaketable` runner (docs/compensators.md, "Plant errors").

    python -m shaketable.robustness [--runner target/release/shaketable] [--out robustness.md]
                                    [--report out/paper/report.md]

`--report` puts the table into a `paper` report.md as its section "Robustness to plant errors"
(replacing that section when the report already has one).

For each case the plant's parameters are changed while the controller keeps
Table 1. "Nominal" runs `paper` on `runner/scenarios/compensators.toml` with
each compensator as is; "calibrated" first runs `shaketable calibrate` on the
bare table with the same plant error and then `paper --nominal` with its file.
Each cell is the worst signed dB vs the bare table over the thirteen specimens
(and where it occurs). Seed 2005, Gauss–Seidel, 40 s.
"""

import argparse
import json
import pathlib
import subprocess
import tempfile

K_A, K_SV, M_T = 1.42e-13, 4.01e-4, 2.70e3
CASES = [
    ("none", []),
    ("K_a × 0.8", [f"plant.K_a={K_A * 0.8!r}"]),
    ("K_a × 1.25", [f"plant.K_a={K_A * 1.25!r}"]),
    ("M_t × 0.8", [f"plant.M_t={M_T * 0.8!r}"]),
    ("M_t × 1.2", [f"plant.M_t={M_T * 1.2!r}"]),
    ("K_sv × 0.9", [f"plant.K_sv={K_SV * 0.9!r}"]),
    ("K_sv × 1.1", [f"plant.K_sv={K_SV * 1.1!r}"]),
    ("K_a × 1.25, K_sv × 0.9", [f"plant.K_a={K_A * 1.25!r}", f"plant.K_sv={K_SV * 0.9!r}"]),
]
COMPENSATORS = ["dob", "dob_corrected", "load_cell"]


def _sets(items):
    return [x for s in items for x in ("--set", s)]


def worst(runner, root, out, extra):
    cmd = [runner, "--no-build", "paper", "--no-csv", "--seed", "2005",
           "--scenarios", str(root / "runner/scenarios/compensators.toml"), "--out", str(out)] + extra
    subprocess.run(cmd, check=True, capture_output=True)
    sc = [s for s in json.loads((out / "metrics.json").read_text())["scenarios"] if s["name"] != "bare"]
    w = max(sc, key=lambda s: abs(s["vs_bare"]["max_signed_db"]))
    return f"{w['vs_bare']['max_signed_db']:+.2f} ({w['name']})"


def table(runner, root):
    head = ["plant error"] + COMPENSATORS + [f"calibrated: {c}" for c in COMPENSATORS]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        for i, (name, sets) in enumerate(CASES):
            cal = tmp / f"cal{i}"
            subprocess.run([runner, "--no-build", "calibrate", "--seed", "2005", "--out", str(cal)] + _sets(sets),
                           check=True, capture_output=True)
            cells = [worst(runner, root, tmp / f"n{i}{c}", _sets(sets + [f"controller.compensator={c}"]))
                     for c in COMPENSATORS]
            cells += [worst(runner, root, tmp / f"c{i}{c}",
                            ["--nominal", str(cal / "nominal.txt")] + _sets(sets + [f"controller.compensator={c}"]))
                      for c in COMPENSATORS]
            rows.append("| " + " | ".join([name] + cells) + " |")
    return "\n".join(rows) + "\n"


SECTION = "## Robustness to plant errors"


def into_report(report, md):
    """`report` (a report.md's text) with `md` as its robustness section: replaced if present, else appended."""
    section = (f"{SECTION}\n\nWorst signed dB against the bare table under the same controller over the thirteen "
               "specimens of runner/scenarios/compensators.toml (and where it occurs), with the plant's parameter "
               "changed while the controller keeps Table 1; \"calibrated\" runs `shaketable calibrate` on the bare "
               "table first and uses its `--nominal` file. Made by `python -m shaketable.robustness --report`.\n\n"
               + md)
    start = report.find(SECTION)
    if start < 0:
        return report.rstrip("\n") + "\n\n" + section
    end = report.find("\n## ", start + len(SECTION))
    return report[:start] + section + ("" if end < 0 else "\n" + report[end + 1:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", default="target/release/shaketable")
    ap.add_argument("--root", default=".", help="the repository (for runner/scenarios/compensators.toml)")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="write the markdown table here too")
    ap.add_argument("--report", type=pathlib.Path, default=None,
                    help="a `shaketable paper` report.md to put the table into, as its robustness section")
    a = ap.parse_args()
    if a.report and not a.report.is_file():
        ap.error(f"--report {a.report}: no such report.md (run `shaketable paper` first)")
    md = table(a.runner, pathlib.Path(a.root).resolve())
    print(md, end="")
    if a.out:
        a.out.write_text(md)
    if a.report:
        a.report.write_text(into_report(a.report.read_text(), md))


if __name__ == "__main__":
    main()
