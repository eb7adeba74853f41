"""Every reference the project makes points into the repository.

A user's clone holds only the tracked tree, so neither code, docs, CLI help nor the texts inside the built FMUs
may cite material outside it (the private design notes the project was specified from), and every repository
path they cite, with its `#section` where given, must exist. Checked: every tracked text file, and the
modelDescription.xml and documentation/*.html inside target/fmu/*.fmu.
"""

import re
import subprocess
import unicodedata
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# Built by concatenation so this file does not match itself.
FORBIDDEN = re.compile("|".join([r"SPEC" r"\.md", r"\bSPEC" r" ?§", r"COMPENSATOR" r"\.md", r"STYLE" r"\.md",
                                 r"(?<![\w-])shared" r"/", r"\.\./shared"]))
BINARY = (".png", ".ttf", ".fmu", ".zip", ".svg")


def tracked_files():
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    return [p for p in out.decode().split("\0") if p]


ALL_TRACKED = tracked_files()
TRACKED = [p for p in ALL_TRACKED if not p.endswith(BINARY)]
TOP_DIRS = sorted({p.split("/", 1)[0] for p in ALL_TRACKED if "/" in p} | {"target"})
# A cited path: starts with a top-level folder of the repository, optionally followed by #section.
PATH_TOKEN = re.compile(r"(?<![\w./-])((?:%s)/[\w./+-]*[\w])(#[\w-]+)?" % "|".join(map(re.escape, TOP_DIRS)))
MD_LINK = re.compile(r"\]\(([^)\s]+)\)")


def slug(heading):
    """GitHub's anchor for a Markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    h = heading.strip().lower()
    h = "".join(c for c in h if c in " -_" or unicodedata.category(c)[0] in "LN")
    return h.replace(" ", "-")


def anchors(md_path):
    text = md_path.read_text(encoding="utf-8")
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    return {slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.*)$", text, re.M)}


def check_path(path, anchor, where):
    """The problems with one cited path: relative to the repository root, or, inside a tracked file, to the
    folder (crate) the citing file belongs to (`tests/cli.rs` in runner/README.md)."""
    full = ROOT / path
    own = ROOT / where.split("/", 1)[0] / path
    if not full.exists() and "/" in where and own.exists():
        full = own
    if not full.exists():
        return [f"{where}: cites {path}, which does not exist"]
    if anchor and path.endswith(".md") and anchor[1:] not in anchors(full):
        return [f"{where}: cites {path}{anchor}, which has no such section"]
    return []


def problems_in_text(text, where, base=None):
    found = [f"{where}: cites {m.group(0)!r}, which is not in the repository" for m in FORBIDDEN.finditer(text)]
    for m in PATH_TOKEN.finditer(text):
        path = m.group(1).rstrip(".")
        # Only file names count (`physics/Plant::step` is a benchmark's name, not a path).
        if path.startswith("target/") or "." not in path.rsplit("/", 1)[-1]:
            continue
        found += check_path(path, m.group(2), where)
    if base is not None:  # a Markdown file: its relative links
        for target in MD_LINK.findall(text):
            if re.match(r"[a-z]+:", target):
                continue
            file, _, anchor = target.partition("#")
            rel = (base / file).resolve().relative_to(ROOT) if file else Path(where)
            found += check_path(rel.as_posix(), "#" + anchor if anchor else "", where)
    return sorted(set(found))


def test_the_checker_catches_what_it_is_for():
    # A dangling path, a missing section, an outside citation, a broken Markdown link.
    bad = "see docs/nothing-here.md, docs/model.md#no-such-section, " + "SPEC" + ".md §1, [x](docs/gone.md)"
    found = problems_in_text(bad, "sample", base=ROOT)
    assert len(found) == 4, found
    assert problems_in_text("see docs/model.md#plant and [m](docs/paper-reading.md#k_b)", "ok", base=ROOT) == []
    assert slug("The FMUs' interface") == "the-fmus-interface" and slug("A_I and V_I") == "a_i-and-v_i"


def test_tracked_files_cite_only_what_the_repository_holds():
    found = []
    for rel in TRACKED:
        if rel == "tests/python/test_citations.py":
            continue
        try:
            text = (ROOT / rel).read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        found += problems_in_text(text, rel, base=(ROOT / rel).parent if rel.endswith(".md") else None)
    assert not found, "\n".join(found)


@pytest.mark.parametrize("name", ["ShakingTable", "DobController", "Specimen"])
def test_fmu_texts_cite_only_what_the_repository_holds(name, plant_fmu):
    fmu = plant_fmu.parent / f"{name}.fmu"
    found = []
    with zipfile.ZipFile(fmu) as z:
        texts = [n for n in z.namelist() if n == "modelDescription.xml" or n.startswith("documentation/")]
        assert "modelDescription.xml" in texts and "documentation/index.html" in texts
        for n in texts:
            found += problems_in_text(z.read(n).decode("utf-8"), f"{fmu.name}:{n}")
    assert not found, "\n".join(found)
