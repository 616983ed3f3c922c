"""What a command does about its process: SIGTERM as Ctrl-C, and standard streams whose failure loses nothing.

- :func:`sigterm_as_interrupt`: SIGTERM (``kill``, a job scheduler, ``timeout``) raises :class:`Terminated`, a
  ``KeyboardInterrupt``, where Ctrl-C would raise one: whatever keeps a failed record on Ctrl-C keeps it on
  SIGTERM too, and the command exits with 130.
- :func:`tolerant_std_streams`: ``sys.stdout`` and ``sys.stderr`` that never raise.  A closed reader (``| head``,
  a terminal that went away) makes a write fail with ``BrokenPipeError`` (EPIPE; Python ignores SIGPIPE); a
  progress message must not abort a batch whose results are on disk.  The first failed write points the file
  descriptor at ``/dev/null``, so that later writes, C++'s own and those of child processes started
  afterwards, go nowhere instead of failing.
- :func:`signals_held`: while a command loads its modules (pydrake takes seconds), Ctrl-C and SIGTERM are
  recorded instead of raised.  A ``KeyboardInterrupt`` raised inside an import escapes every handler (the
  command's own are not yet in place), and CPython then ends the process by SIGINT itself (exit status -2, not
  130); one raised inside a compiled module's initialisation becomes ``ImportError: initialization failed``.
  :func:`interrupt_received` says whether either signal arrived, so that such an error is reported as the
  interruption it is.  :func:`ignore_late_signals`: once a command has finished, the interpreter's teardown
  (about 0.6 s with pydrake loaded) no longer turns a signal into a death by that signal, and
  :func:`exit_interrupted` ends an interrupted program with its own exit code (130), not by SIGINT.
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


#: The signals that arrived while the outermost :func:`signals_held` or :func:`sigterm_as_interrupt` block is
#: open, and how many such blocks are open.
_received: list[int] = []
_depth = [0]


def interrupt_received() -> int | None:
    """The first SIGINT or SIGTERM received since the outermost open :func:`signals_held` or
    :func:`sigterm_as_interrupt` block began, or None (also outside every such block)."""
    return _received[0] if _received and _depth[0] else None


@contextlib.contextmanager
def _counted() -> Iterator[None]:
    if _depth[0] == 0:
        _received.clear()
    _depth[0] += 1
    try:
        yield
    finally:
        _depth[0] -= 1


def _raise_interrupt(signum: int, frame: object) -> None:
    _received.append(signum)
    raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` and Ctrl-C ``KeyboardInterrupt`` in the main thread,
    each recorded for :func:`interrupt_received` (elsewhere: unchanged)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise_interrupt) for s in _signals()}
    try:
        with _counted():
            yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _signals() -> tuple[int, ...]:
    """SIGTERM, and SIGINT unless something else than Python's default handles it (a process started with
    SIGINT ignored, as ``nohup`` and a shell's ``&`` do, stays deaf to it)."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        return signal.SIGTERM, signal.SIGINT
    return (signal.SIGTERM,)


@contextlib.contextmanager
def signals_held() -> Iterator[list[int]]:
    """Within the block, SIGINT and SIGTERM are only recorded (in the list it yields, and for
    :func:`interrupt_received`); after it, their previous handlers are back.  For the imports of a command's
    start, which no signal must cut in half (module docstring)."""
    if threading.current_thread() is not threading.main_thread():
        yield []
        return
    held: list[int] = []

    def hold(signum: int, frame: object) -> None:
        held.append(signum)
        _received.append(signum)

    previous = {s: signal.signal(s, hold) for s in _signals()}
    try:
        with _counted():
            yield held
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def ignore_late_signals() -> None:
    """Ignore SIGINT and SIGTERM from now on: for a program whose command has finished, written its results and
    has only its exit code left to give.  CPython's teardown resets every Python-level handler to the default
    (which kills with the signal, exit status -2) before it ends; only an ignored signal stays ignored."""
    if threading.current_thread() is threading.main_thread():
        for s in _signals():
            signal.signal(s, signal.SIG_IGN)


def exit_interrupted(code: int) -> None:
    """End the process now with ``code``, its standard streams flushed: for a program interrupted by a signal,
    whose command has kept what it computed and released what it held.

    A ``KeyboardInterrupt`` that passed through code run by ``PyRun_*`` (pybind11's ``py::exec``, in pydrake's
    module initialisation, runs that way) sets CPython's ``_Py_UnhandledKeyboardInterrupt``, even if it is caught
    later; at the end of ``python -m drake_vsadmit`` CPython then kills itself by SIGINT (status -2) whatever
    the exit code.  ``os._exit`` skips that check (and the teardown, which the command no longer needs)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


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
