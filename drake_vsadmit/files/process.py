"""What a command does about its process: SIGTERM as Ctrl-C, and standard streams whose failure loses nothing.

- :func:`sigterm_as_interrupt`: SIGTERM (``kill``, a job scheduler, ``timeout``) raises :class:`Terminated`, a
  ``KeyboardInterrupt``, where Ctrl-C would raise one: whatever keeps a failed record on Ctrl-C keeps it on
  SIGTERM too, and the command exits with 130.
- :func:`tolerant_std_streams`: ``sys.stdout`` and ``sys.stderr`` that never raise.  A closed reader (``| head``,
  a terminal that went away) makes a write fail with ``BrokenPipeError`` (EPIPE; Python ignores SIGPIPE); a
  progress message must not abort a batch whose results are on disk.  The first failed write points the file
  descriptor at ``/dev/null``, so that later writes, C++'s own and those of child processes started
  afterwards, go nowhere instead of failing.
- :func:`die_with_parent`: a worker process (a sweep's pool, a local Dask cluster's) that ends when the
  process that started it is gone, even by SIGKILL, which gives the parent no chance to stop it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator

#: How often a worker checks that its parent is alive [s].
PARENT_CHECK_PERIOD_S = 0.5


def _watch_parent(parent_pid: int, period_s: float) -> None:
    import time  # noqa: PLC0415

    while os.getppid() == parent_pid:
        time.sleep(period_s)
    os._exit(1)  # orphaned: nothing of ours is left to report to; no cleanup that could hang


def die_with_parent(parent_pid: int, period_s: float = PARENT_CHECK_PERIOD_S) -> None:
    """End this process (``os._exit``) within ``period_s`` of the death of ``parent_pid``, its parent.

    A daemon thread compares ``os.getppid()`` with ``parent_pid`` (a process whose parent dies is adopted by
    another, so the value changes).  The parent's PID is given, not read, so that a worker whose parent died
    before this call ends at once.  (Linux's ``prctl(PR_SET_PDEATHSIG)`` would be immediate but fires when the
    parent *thread* that started the worker ends, which for a Dask nanny is not the parent's end.)
    """
    if os.getppid() != parent_pid:
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid, period_s), name="die-with-parent", daemon=True).start()


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as Ctrl-C is (a ``KeyboardInterrupt``), naming the signal."""

    def __str__(self) -> str:
        return "SIGTERM"


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread (elsewhere: unchanged)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class TolerantStream:
    """A text stream that swallows the failures of the stream it wraps (module docstring)."""

    def __init__(self, stream: object) -> None:
        self._stream = stream
        self.broken = False

    def _give_up(self) -> None:
        self.broken = True
        with contextlib.suppress(Exception):
            fd = self._stream.fileno()
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, fd)
            os.close(devnull)

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                return self._stream.write(text)
            except (OSError, ValueError):  # EPIPE, EIO, ENOSPC; ValueError: the stream was closed
                self._give_up()
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self._stream.flush()
            except (OSError, ValueError):
                self._give_up()

    def __getattr__(self, name: str) -> object:  # isatty, fileno, encoding, ...: the wrapped stream's
        return getattr(self._stream, name)


@contextlib.contextmanager
def tolerant_std_streams() -> Iterator[None]:
    """Within the block, ``sys.stdout`` and ``sys.stderr`` are :class:`TolerantStream` s (restored after)."""
    saved = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = TolerantStream(sys.stdout), TolerantStream(sys.stderr)
    try:
        yield
    finally:
        for wrapper in (sys.stdout, sys.stderr):
            if isinstance(wrapper, TolerantStream):
                wrapper.flush()
        sys.stdout, sys.stderr = saved
