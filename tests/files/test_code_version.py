"""The code fingerprint: it changes with any source byte or file name, and only with those."""

from __future__ import annotations

import shutil
from pathlib import Path

from drake_vsadmit.files.code_version import code_fingerprint, fingerprint_of

PACKAGE = Path(__file__).resolve().parents[2] / "drake_vsadmit"


def test_the_fingerprint_follows_the_source_and_nothing_else(tmp_path):
    tree = tmp_path / "pkg"
    (tree / "sub").mkdir(parents=True)
    (tree / "a.py").write_text("x = 1\n")
    (tree / "sub" / "k.c").write_text("int f(void) { return 1; }\n")
    first = fingerprint_of(tree)
    assert len(first) == 16 and fingerprint_of(tree) == first
    (tree / "notes.txt").write_text("not source")  # not a source file
    (tree / "sub" / "__pycache__").mkdir()
    (tree / "sub" / "__pycache__" / "a.cpython-311.py").write_text("cached")
    assert fingerprint_of(tree) == first
    (tree / "a.py").write_text("x = 2\n")  # one byte of the source
    second = fingerprint_of(tree)
    assert second != first
    (tree / "a.py").rename(tree / "b.py")  # the same bytes under another name
    assert fingerprint_of(tree) not in (first, second)


def test_the_reports_and_the_command_line_are_not_in_the_fingerprint(tmp_path):
    tree = tmp_path / "pkg"
    for sub in ("model", "reports", "cli"):
        (tree / sub).mkdir(parents=True)
        (tree / sub / "m.py").write_text("x = 1\n")
    first = fingerprint_of(tree)
    (tree / "reports" / "m.py").write_text("x = 2\n")  # a verdict's wording: no run depends on it
    (tree / "cli" / "m.py").write_text("x = 2\n")
    (tree / "cli" / "new.py").write_text("y = 1\n")
    assert fingerprint_of(tree) == first
    (tree / "model" / "m.py").write_text("x = 2\n")  # what a run computes
    assert fingerprint_of(tree) != first


def test_the_package_fingerprint_is_its_source_tree(tmp_path):
    copy = tmp_path / "drake_vsadmit"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.so"))
    assert code_fingerprint() == fingerprint_of(copy)
