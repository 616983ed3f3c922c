"""files/process.py: SIGTERM raises as Ctrl-C does; a standard stream that fails loses nothing."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys

import pytest

from drake_vsadmit.files.process import (
    Terminated,
    TolerantStream,
    interrupt_received,
    signals_held,
    sigterm_as_interrupt,
    tolerant_std_streams,
)


def test_sigterm_raises_a_keyboard_interrupt_naming_it():
    previous = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt) as e, sigterm_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
        signal.pause()  # the handler runs here at the latest
    assert isinstance(e.value, Terminated) and str(e.value) == "SIGTERM"
    assert signal.getsignal(signal.SIGTERM) is previous


def test_held_signals_are_recorded_not_raised_and_the_handlers_come_back():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with signals_held() as held:
        assert interrupt_received() is None
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(100):  # the handlers run between bytecodes; nothing is raised
            pass
        assert held == [signal.SIGINT, signal.SIGTERM] and interrupt_received() == signal.SIGINT
    assert {s: signal.getsignal(s) for s in before} == before
    assert interrupt_received() is None  # outside every block: nothing stale for a later caller


def test_ctrl_c_raises_as_before_and_is_recorded():
    with sigterm_as_interrupt():
        with pytest.raises(KeyboardInterrupt) as e:
            os.kill(os.getpid(), signal.SIGINT)
            signal.pause()
        assert not isinstance(e.value, Terminated) and interrupt_received() == signal.SIGINT
    with sigterm_as_interrupt():  # a new outermost block starts afresh
        assert interrupt_received() is None


def test_a_late_signal_in_the_interpreter_teardown_no_longer_kills():
    """After ignore_late_signals, a SIGINT that lands while CPython tears down (here: the exit itself) leaves
    the exit code; with Python's own handler, the same signal kills the process (-2)."""
    code = ("import os, signal, sys; from drake_vsadmit.files.process import ignore_late_signals; "
            "{} os.kill(os.getpid(), signal.SIGINT); sys.exit(3)")  # fmt: skip
    ignored = subprocess.run([sys.executable, "-c", code.format("ignore_late_signals();")], check=False)
    default = subprocess.run([sys.executable, "-c", code.format("")], check=False, capture_output=True)
    assert ignored.returncode == 3 and default.returncode == -signal.SIGINT


def test_a_broken_pipe_is_swallowed_and_later_writes_go_nowhere():
    read, write = os.pipe()
    os.close(read)  # the reader went away (| head)
    raw = os.fdopen(write, "w", buffering=1)
    stream = TolerantStream(raw)
    assert stream.write("first line\n") == len("first line\n")  # EPIPE inside, not raised
    assert stream.broken
    stream.write("more\n")
    stream.flush()
    os.write(write, b"C++ writes to the descriptor: now /dev/null, no EPIPE\n")
    raw.close()


def test_a_closed_stream_is_swallowed():
    raw = io.StringIO()
    raw.close()
    stream = TolerantStream(raw)
    stream.write("x")
    stream.flush()
    assert stream.broken


def test_std_streams_are_wrapped_and_restored():
    saved = sys.stdout, sys.stderr
    with tolerant_std_streams():
        assert isinstance(sys.stdout, TolerantStream) and isinstance(sys.stderr, TolerantStream)
        assert sys.stdout.isatty() == saved[0].isatty()  # the rest is the wrapped stream's
    assert (sys.stdout, sys.stderr) == saved


POOL_PARENT = """
import multiprocessing, os, sys, time
from concurrent.futures import ProcessPoolExecutor
from drake_vsadmit.files.process import die_with_parent

if __name__ == "__main__":
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=context, initializer=die_with_parent, initargs=(os.getpid(), 0.1)) as pool:
        futures = [pool.submit(time.sleep, 0.5) for _ in range(2)]  # starts both workers
        print(" ".join(str(p) for p in pool._processes), flush=True)
        time.sleep(60)
"""


def test_pool_workers_die_with_a_killed_parent(tmp_path):
    """A real spawned pool whose parent is SIGKILLed: its workers are gone within a few check periods."""
    import subprocess  # noqa: PLC0415

    import psutil  # noqa: PLC0415

    script = tmp_path / "parent.py"
    script.write_text(POOL_PARENT)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    workers = [psutil.Process(int(p)) for p in parent.stdout.readline().split()]
    assert len(workers) == 2 and all(w.is_running() for w in workers)
    parent.send_signal(signal.SIGKILL)  # the parent cannot stop its pool
    parent.wait()
    _, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive


def test_a_worker_whose_parent_is_already_gone_ends_at_once(tmp_path):
    import subprocess  # noqa: PLC0415

    code = "from drake_vsadmit.files.process import die_with_parent\ndie_with_parent(1)\nprint('survived')\n"
    out = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "survived" not in out.stdout
