"""The repository stands alone: every paragraph of docs/modelling.md that the code cites exists, and no file
points at notes or paths a clone does not have."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODELLING = ROOT / "docs" / "modelling.md"

#: "modelling.md, 'Force sign'" or "modelling.md, 'Stiffness ratio ρ', 'Discretisation'" (a citation may name
#: several paragraphs; a Python source may break the line after the comma).
CITATION = re.compile(r"modelling\.md,\s*((?:'[^'\n]+'(?:,\s*)?)+)")
#: References to things outside the repository: notes a clone does not have, this machine's paths, the numbers of
#: an issue tracker.
OUTSIDE = re.compile(r"paper[-]notes|/work/|/tmp/bash_jobs|\bissues? #?\d+\b", re.IGNORECASE)
SUFFIXES = {".py", ".md", ".yaml", ".ipynb", ".urdf", ".toml", ".c", ".cfg", ".txt"}


def tracked_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [ROOT / p for p in out.split() if Path(p).suffix in SUFFIXES and (ROOT / p).is_file()]


def modelling_names() -> set[str]:
    """The headings (without their parenthesised equation list) and the bold paragraph names of modelling.md."""
    text = MODELLING.read_text(encoding="utf-8")
    names = set()
    for heading in re.findall(r"^#+ (.+)$", text, flags=re.M):
        names.add(heading.strip())
        names.add(re.sub(r"\s*\(.*\)\s*$", "", heading).strip())
    for raw in re.findall(r"^- \*\*(.+?)\*\*", text, flags=re.M):
        bold = raw.strip().rstrip(".:")
        names.add(bold)
        names.add(re.sub(r"\s*\(.*\)$", "", bold).strip())
    return names


def test_every_citation_of_modelling_md_names_one_of_its_paragraphs():
    names = modelling_names()
    missing = []
    for path in tracked_files():
        text = path.read_text(encoding="utf-8", errors="replace").replace('\\"', '"')
        for match in CITATION.finditer(text):
            for name in re.findall(r"'([^'\n]+)'", match.group(1)):
                if name not in names:
                    missing.append(f"{path.relative_to(ROOT)}: '{name}'")
    assert not missing, "citations of docs/modelling.md that name no heading or bold paragraph:\n" + "\n".join(missing)


def test_no_file_points_outside_the_repository():
    hits = []
    for path in tracked_files():
        if path == Path(__file__).resolve():
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if OUTSIDE.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:100]}")
    assert not hits, "references outside the repository:\n" + "\n".join(hits)
