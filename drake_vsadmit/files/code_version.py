"""The version of the code that made a result: a fingerprint of the package's own source files.

A finished run is reused by a batch (the resume rule of :mod:`drake_vsadmit.running.batch`) only when the code
that made it is the code running now: a run folder records this fingerprint in its marker file, and a folder made
by other code (an edit, a pull, another install) runs again instead of mixing its numbers with new ones.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

#: The files whose bytes make the fingerprint: everything that computes or writes a result.  The shipped
#: URDFs and case files are read into the configuration (config.yaml), which the resume rule compares apart.
SOURCE_SUFFIXES = (".py", ".c", ".lcm")
#: Top-level folders of the package that no run folder depends on: the reports read finished runs and write pages,
#: the command line turns flags into the configuration (which config.yaml records).  A change there (a verdict's
#: wording, a table) must not make a batch simulate again what it already has.
NOT_IN_RESULTS = ("reports", "cli")


def fingerprint_of(root: Path) -> str:
    """sha256 over the relative paths and bytes of the source files under ``root`` (sorted, so the order the
    file system lists them in does not matter); 16 hex digits."""
    root = Path(root)
    digest = hashlib.sha256()
    files = sorted(
        p
        for p in root.rglob("*")
        if p.suffix in SOURCE_SUFFIXES
        and p.is_file()
        and "__pycache__" not in p.parts
        and p.relative_to(root).parts[0] not in NOT_IN_RESULTS
    )
    for path in files:
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()[:16]


@functools.cache
def code_fingerprint() -> str:
    """The fingerprint of this process's installed drake_vsadmit package, computed once per process."""
    return fingerprint_of(Path(__file__).resolve().parents[1])
