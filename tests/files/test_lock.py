"""The folder lock (files/lock.py) between real processes: refused with the holder's PID, stale taken over."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from drake_vsadmit.files.lock import LOCK_FILE, FolderError, FolderLock, FolderLockedError

HOLD = (
    "import sys, time\n"
    "from drake_vsadmit.files.lock import FolderLock\n"
    "lock = FolderLock(sys.argv[1], command='holder').acquire()\n"
    "print('held', flush=True)\n"
    "time.sleep(60)\n"
)


def _holder(folder: Path) -> subprocess.Popen:
    """A child process that takes the lock of ``folder`` and sleeps (it has it once it prints 'held')."""
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_writer_is_refused_naming_the_holder(tmp_path):
    proc = _holder(tmp_path / "out")
    try:
        with pytest.raises(FolderLockedError) as e:
            FolderLock(tmp_path / "out").acquire()
        message = str(e.value)
        assert f"PID {proc.pid}" in message and "`holder`" in message and "\n" not in message
    finally:
        proc.kill()
        proc.wait()


def test_the_lock_of_a_killed_process_is_taken_over(tmp_path):
    proc = _holder(tmp_path / "out")
    proc.send_signal(signal.SIGKILL)  # no chance to release: the lock file stays behind, stale
    proc.wait()
    assert (tmp_path / "out" / LOCK_FILE).is_file()
    with FolderLock(tmp_path / "out", command="taker") as lock:
        assert lock.held
        info = json.loads((tmp_path / "out" / LOCK_FILE).read_text())
        assert info["pid"] == os.getpid() and info["command"] == "taker"
    assert not (tmp_path / "out" / LOCK_FILE).exists()  # released: removed


def test_one_process_holds_it_at_a_time_under_contention(tmp_path):
    """Eight processes try at once, each holding it 0.2 s if it gets it: never two holders at one moment."""
    code = (
        "import sys, time, os\n"
        "from drake_vsadmit.files.lock import FolderLock, FolderLockedError\n"
        "end = time.monotonic() + 3\n"
        "while time.monotonic() < end:\n"
        "    try:\n"
        "        with FolderLock(sys.argv[1]):\n"
        "            t0 = time.time(); time.sleep(0.2); print(t0, time.time(), flush=True)\n"
        "    except FolderLockedError:\n"
        "        time.sleep(0.01)\n"
    )
    procs = [subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "out")], stdout=subprocess.PIPE, text=True)
             for _ in range(8)]  # fmt: skip
    spans = sorted(tuple(map(float, line.split())) for p in procs for line in p.communicate(timeout=60)[0].split("\n")
                   if line)  # fmt: skip
    assert len(spans) >= 5  # 3 s of 0.2 s holds, start-up aside
    for (_, end), (start, _) in zip(spans, spans[1:], strict=False):
        assert start >= end - 1e-3  # the next hold starts after the last one ended


def test_a_folder_that_cannot_be_created_is_named(tmp_path):
    (tmp_path / "f").write_text("a file")
    with pytest.raises(FolderError) as e:
        FolderLock(tmp_path / "f" / "out").acquire()
    assert "cannot create the output folder" in str(e.value) and str(tmp_path / "f" / "out") in str(e.value)


def test_release_is_idempotent_and_reacquire_works(tmp_path):
    lock = FolderLock(tmp_path)
    lock.acquire()
    lock.release()
    lock.release()
    with FolderLock(tmp_path) as again:
        assert again.held


def test_a_folder_inside_a_held_one_is_refused(tmp_path):
    proc = _holder(tmp_path / "results")
    try:
        with pytest.raises(FolderLockedError) as e:
            FolderLock(tmp_path / "results" / "case1" / "ltasmc").acquire()
        assert f"is inside {str(tmp_path / 'results')!r}, which is in use by PID {proc.pid}" in str(e.value)
    finally:
        proc.kill()
        proc.wait()
    with FolderLock(tmp_path / "results" / "case1" / "ltasmc"):  # the holder is gone: its stale file is no lock
        pass


def test_a_folder_inside_one_this_process_holds_is_its_own(tmp_path):
    # The studies hold their folder and their sweeps lock theirs inside it: the same command, not a second writer.
    with FolderLock(tmp_path / "studies"), FolderLock(tmp_path / "studies" / "friction_fine") as inner:
        assert inner.held
    with FolderLock(tmp_path / "studies" / "friction_fine"):  # both released
        pass


def test_studies_into_a_folder_another_command_holds_is_refused(tmp_path):
    proc = _holder(tmp_path / "studies")
    try:
        result = subprocess.run(
            [sys.executable, "-m", "drake_vsadmit", "studies", "--out", str(tmp_path / "studies"), "--only",
             "pixels", "--doc", str(tmp_path / "studies.md")],
            capture_output=True, text=True, timeout=120, check=False,
        )  # fmt: skip
        assert result.returncode == 2, result.stderr
        assert f"in use by PID {proc.pid}" in result.stderr and "Traceback" not in result.stderr
        assert not (tmp_path / "studies.md").exists()
    finally:
        proc.kill()
        proc.wait()
