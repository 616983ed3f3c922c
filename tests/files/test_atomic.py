"""files/atomic.py: a write that fails leaves the old file and no temporary, and names the file it was writing."""

from __future__ import annotations

import errno

import pytest

from drake_vsadmit.files.atomic import write_atomic, write_text_atomic


def test_a_disk_full_write_names_its_file_and_keeps_the_old_one(tmp_path):
    """ENOSPC from write() names no file (e.filename is None): the command then said only 'No space left on
    device', exit 1, with no path; now the error names the file, which the command line reports as bad
    environment (exit 2, 'cannot use <path>')."""
    target = write_text_atomic(tmp_path / "metrics.json", "old\n")

    def full(f) -> None:
        f.write(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError) as e:
        write_atomic(target, full)
    assert e.value.errno == errno.ENOSPC and e.value.filename == str(target)
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_an_error_that_names_its_file_passes_unchanged(tmp_path):
    def denied(f) -> None:
        raise PermissionError(errno.EACCES, "Permission denied", "/elsewhere")

    with pytest.raises(PermissionError) as e:
        write_atomic(tmp_path / "x", denied)
    assert e.value.filename == "/elsewhere"
