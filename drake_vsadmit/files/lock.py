"""One writer per output folder: a lock file in the folder, held for the life of the command.

The lock is ``<folder>/.vsadmit.lock``: the holder keeps an exclusive, non-blocking ``flock`` on it (the kernel
grants it to one process at a time, which a bare ``O_EXCL`` create cannot do once a stale file must be taken
over) and writes its PID and command line into it.  A second writer finds
the lock held and is refused with one line naming the holder's PID and command (:class:`FolderLockedError`).
A process that dies without releasing it (SIGKILL, a power cut) loses its ``flock`` with its file descriptors,
so the next writer takes the stale lock over without asking whether the PID still runs (no PID-reuse
confusion).  On release the file is removed; a writer that opened the file just before it was removed finds
that its descriptor no longer names the path and tries again.

The lock is advisory: it stops our own commands from writing one folder at a time, not other programs.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path

#: The lock file of an output folder (hidden; an output folder's emptiness check ignores it).
LOCK_FILE = ".vsadmit.lock"

#: The folders this process holds: a folder inside one of them is this command's own (the studies' sweeps
#: inside the studies' folder), not another writer's.
_HELD_HERE: set[Path] = set()


class FolderError(Exception):
    """An output folder that cannot be used (locked, not writable, a file); the message is one line naming
    the path and why."""


class FolderLockedError(FolderError):
    """Another live process holds the folder's lock."""


def _holder(path: Path) -> str:
    """Who holds the lock at ``path``, as the lock file says (its PID and command)."""
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
        return f"PID {int(info['pid'])} (`{info.get('command', '?')}`, since {info.get('started', '?')})"
    except (OSError, ValueError, KeyError, TypeError):
        return "a process that has not written its PID yet"


class FolderLock:
    """The lock of one output folder (module docstring); a context manager.  ``command``: what the lock file
    says the holder is doing (default: this process's command line)."""

    def __init__(self, folder: Path | str, command: str | None = None) -> None:
        self.folder = Path(folder)
        self.path = self.folder / LOCK_FILE
        self.command = command if command is not None else " ".join(["vsadmit", *sys.argv[1:]])
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def _check_ancestors(self) -> None:
        """A folder inside one another command holds (a run into a paper's results) is refused too: probe each
        ancestor's lock with a non-blocking flock of our own, let go at once."""
        for folder in self.folder.resolve().parents:
            if folder in _HELD_HERE:
                continue
            path = folder / LOCK_FILE
            try:
                fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
            except OSError:
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except OSError:
                raise FolderLockedError(
                    f"the output folder {str(self.folder)!r} is inside {str(folder)!r}, which is in use by "
                    f"{_holder(path)}; wait for it to finish, stop it, or choose another --out"
                ) from None
            finally:
                os.close(fd)

    def acquire(self) -> FolderLock:
        """Take the lock (creating the folder), or raise FolderLockedError naming the holder (of it or of a
        folder it is in)."""
        self._check_ancestors()
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise FolderError(f"cannot create the output folder {str(self.folder)!r}: {e.strerror}") from None
        for _ in range(100):  # each retry is a lock file removed between our open and our flock: rare
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as e:
                raise FolderError(
                    f"cannot write in the output folder {str(self.folder)!r}: {e.strerror}"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                os.close(fd)
                if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise FolderError(f"cannot lock the output folder {str(self.folder)!r}: {e.strerror}") from None
                raise FolderLockedError(
                    f"the output folder {str(self.folder)!r} is in use by {_holder(self.path)}; wait for it to "
                    f"finish, stop it, or choose another --out"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the holder removed the file after our open: ours is a lock on nothing
                os.close(fd)
                continue
            info = {"pid": os.getpid(), "command": self.command, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
            self._fd = fd
            _HELD_HERE.add(self.folder.resolve())
            return self
        raise FolderLockedError(f"the output folder {str(self.folder)!r}: its lock file keeps changing")

    def release(self) -> None:
        """Remove the lock file and let go of it (a no-op when not held)."""
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()  # while still holding it: whoever opens it next opens a new file
        os.close(self._fd)
        self._fd = None
        _HELD_HERE.discard(self.folder.resolve())

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


@contextlib.contextmanager
def folder_lock(folder: Path | str | None, command: str | None = None) -> Iterator[FolderLock | None]:
    """``with folder_lock(out):`` hold ``out``'s lock for the block (None: no folder, no lock)."""
    if folder is None:
        yield None
        return
    with FolderLock(folder, command) as lock:
        yield lock
