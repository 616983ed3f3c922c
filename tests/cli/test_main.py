"""The command line against real processes: SIGTERM, two writers, closed pipes, read-only folders, exit codes.

Each command here runs for a few control ticks at most, except the one that is stopped by a signal.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from drake_vsadmit import cli
from drake_vsadmit.files.lock import LOCK_FILE

VSADMIT = [sys.executable, "-m", "drake_vsadmit"]
TINY_RUN = ["run", "--duration", "0.01", "--no-plot"]
TINY_SWEEP = "case: 1\ncontrollers: [ltasmc]\nduration_s: 0.01\nseeds: 2\n"


def _holds_lock(proc: subprocess.Popen, out: Path, timeout_s: float = 120) -> None:
    """Wait until ``proc`` holds the lock of ``out`` (its command line is valid; it is building or running)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not (out / LOCK_FILE).is_file():
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)


def test_sigterm_keeps_a_failed_record_and_a_second_writer_is_refused(tmp_path):
    """A real `vsadmit run` stopped by SIGTERM midway exits 130 with its partial run; while it ran, a second
    `vsadmit run` into the same --out was refused (exit 2) naming its PID, and touched nothing.  The signal
    lands while the first is building its diagram or simulating (the second's start-up is the wait): either way
    the folder says it was interrupted by SIGTERM, with the time series up to then once the simulation began."""
    out = tmp_path / "run"
    first = subprocess.Popen([*VSADMIT, "run", "--duration", "20", "--no-plot", "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    _holds_lock(first, out)
    second = subprocess.run([*VSADMIT, *TINY_RUN, "--out", str(out)], check=False, capture_output=True, text=True,
                            timeout=120)  # fmt: skip
    assert second.returncode == 2, second.stderr
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and f"is in use by PID {first.pid}" in lines[0] and str(out) in lines[0]
    assert first.poll() is None  # still running: the refusal did not disturb it
    first.send_signal(signal.SIGTERM)
    _, err = first.communicate(timeout=60)
    assert first.returncode == 130, err
    assert "SIGTERM" in err and "Traceback" not in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "failed" and metrics["failure"]["reason"].startswith("interrupted (SIGTERM)")
    assert metrics["failure"]["kind"] in ("KeyboardInterrupt", "Terminated")
    if (out / "timeseries.npz").is_file():
        t = np.load(out / "timeseries.npz")["t"]
        # The signal can land after the simulation began but before its first logged row: then no row is kept.
        assert (t.size == 0 or t[-1] < 20.0) and metrics["sim_time_s"] < 20.0
    assert not (out / LOCK_FILE).exists()  # released on the way out


def _catches_sigterm(pid: int) -> bool:
    """Whether the process catches SIGTERM: vsadmit's main (signals_held) is the first to, so from then on the
    process runs our code; before it, the interpreter starts (its site module), which no code of ours can guard."""
    status = Path(f"/proc/{pid}/status").read_text()
    caught = int(next(line for line in status.splitlines() if line.startswith("SigCgt:")).split()[1], 16)
    return bool(caught & (1 << (signal.SIGTERM - 1)))


@pytest.mark.skipif(not Path("/proc/self/status").is_file(), reason="reads the signal mask in /proc")
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_the_command_starts_exits_130_with_one_line(tmp_path, signum):
    """Ctrl-C (and SIGTERM) at several instants of a `vsadmit run`'s first two seconds in our code (its imports,
    pydrake's among them, then the diagram's build): always 130 and one line.  A KeyboardInterrupt inside an
    import used to escape every handler, and CPython then killed the process by SIGINT itself (status -2); inside
    a compiled module's initialisation it became 'ImportError: initialization failed' (exit 1), and one that
    passed through pydrake's own initialisation made `python -m` kill itself by SIGINT at its end, after its 130.
    The delays count from the moment main holds the signals: before it the interpreter starts (0.1 s on an idle
    machine, seconds on a loaded one), which no code of ours can guard."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        pytest.skip("started with SIGINT ignored (nohup, &): its children inherit that")
    delays = (0.0, 0.5, 1.1, 1.8) if signum == signal.SIGINT else (0.4,)
    for delay in delays:
        out = tmp_path / f"run_{delay}"
        proc = subprocess.Popen([*VSADMIT, "run", "--duration", "20", "--no-plot", "--out", str(out)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
        deadline = time.monotonic() + 120
        while not _catches_sigterm(proc.pid) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.005)
        time.sleep(delay)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
        lines = err.strip().splitlines()
        assert proc.returncode == 130, (delay, err)
        word = "interrupted" if signum == signal.SIGINT else "SIGTERM"
        assert len(lines) == 1 and lines[0].startswith(f"vsadmit run: {word}"), (delay, lines)


def _closed_pipe() -> int:
    """The write end of a pipe whose reader is gone (what `| head` leaves once it has read its lines)."""
    read, write = os.pipe()
    os.close(read)
    return write


def test_closed_stdout_and_stderr_lose_no_result(tmp_path):
    """`vsadmit run` and `vsadmit sweep` (its progress bar on stderr) with both streams broken: exit 0, every
    result written."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(TINY_SWEEP)
    for argv, result in (
        ([*TINY_RUN, "--out", str(tmp_path / "run")], tmp_path / "run" / "metrics.json"),
        (["sweep", str(spec), "--out", str(tmp_path / "sweep"), "--workers", "1", "--no-plot"],
         tmp_path / "sweep" / "summary.csv"),
    ):  # fmt: skip
        fd = _closed_pipe()
        try:
            code = subprocess.run([*VSADMIT, *argv], check=False, stdout=fd, stderr=fd, timeout=180).returncode
        finally:
            os.close(fd)
        assert code == 0, argv
        assert result.is_file()
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "ok"
    assert len((tmp_path / "sweep" / "summary.csv").read_text().strip().splitlines()) == 1 + 2


def _ok(argv: list[str]) -> bool:
    return subprocess.run(argv, check=False, capture_output=True).returncode == 0


@contextlib.contextmanager
def _read_only(folder: Path):
    """``folder`` made read-only for root too: a read-only bind mount onto itself, else the immutable flag."""
    folder.mkdir(parents=True, exist_ok=True)
    how = None
    if _ok(["mount", "--bind", str(folder), str(folder)]):
        if _ok(["mount", "-o", "remount,bind,ro", str(folder)]):
            how = "mount"
        else:
            _ok(["umount", str(folder)])
    if how is None and _ok(["chattr", "+i", str(folder)]):
        how = "chattr"
    if how is None:
        pytest.skip("needs a read-only bind mount or chattr +i (root)")
    try:
        yield folder
    finally:
        _ok(["umount", str(folder)] if how == "mount" else ["chattr", "-i", str(folder)])


def test_read_only_output_folders_are_named_with_exit_2(tmp_path, monkeypatch, capsys):
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro" / "run").mkdir()
    spec = tmp_path / "spec.yaml"
    spec.write_text(TINY_SWEEP)
    monkeypatch.chdir(tmp_path)
    cases = [
        [*TINY_RUN, "--out", "ro/new"],  # a new folder under a read-only one
        [*TINY_RUN, "--out", "ro/run"],  # an existing empty folder, read-only
        ["compare", "--case", "1", "--duration", "0.01", "--out", "ro"],
        ["paper", "--duration", "0.01", "--out", "ro"],
        ["sweep", str(spec), "--out", "ro/sweep", "--workers", "1"],
        ["studies", "--out", "ro", "--doc", "ro/studies.md", "--only", "friction"],
    ]
    with _read_only(tmp_path / "ro"):
        for argv in cases:
            capsys.readouterr()
            assert cli.main(argv) == 2, argv
            lines = capsys.readouterr().err.strip().splitlines()
            assert len(lines) == 1, (argv, lines)
            assert "ro" in lines[0] and ("Read-only file system" in lines[0] or "not permitted" in lines[0]), lines


def test_exit_codes_are_written_in_the_readme():
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    for code in cli.EXIT_CODES:
        assert f"| {code} |" in readme


def test_a_sweep_on_a_listener_that_is_not_dask_fails_in_seconds(tmp_path, monkeypatch, capsys):
    """`vsadmit sweep --dask-scheduler` at a real TCP listener on 127.0.0.1 that accepts and says nothing: exit 2
    in seconds, naming what answered, nothing written.  The time includes planning the sweep (importing pydrake,
    validating its configurations: several seconds on a loaded machine); the probe itself waits 1 s.  Without
    the probe Dask's client waited for minutes."""
    import socket  # noqa: PLC0415

    from drake_vsadmit.running import dask_probe  # noqa: PLC0415

    monkeypatch.setattr(dask_probe, "PROBE_TIMEOUT_S", 1.0)
    monkeypatch.setattr(dask_probe.check_dask_scheduler, "__defaults__", (1.0,))
    spec = tmp_path / "spec.yaml"
    spec.write_text(TINY_SWEEP)
    with socket.create_server(("127.0.0.1", 0)) as server:
        port = server.getsockname()[1]
        start = time.monotonic()
        code = cli.main(["sweep", str(spec), "--out", str(tmp_path / "s"), "--dask-scheduler", f"tcp://127.0.0.1:{port}"])
        elapsed = time.monotonic() - start
    assert code == 2 and elapsed < 30
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "accepted the connection but sent nothing in 1 s" in err[0]
    assert not (tmp_path / "s" / "summary.csv").exists()


@pytest.mark.parametrize("executor", [["--workers", "2"], ["--dask-local", "2"]], ids=["pool", "dask-local"])
def test_the_workers_of_a_sigkilled_sweep_die_with_it(tmp_path, executor):
    """SIGKILL gives a sweep no chance to stop its workers: they end on their own within seconds (the pool's watch
    their parent; Dask's watch the pipe of the process that spawned them)."""
    import psutil  # noqa: PLC0415

    spec = tmp_path / "spec.yaml"
    spec.write_text("case: 1\ncontrollers: [ltasmc]\nduration_s: 5.0\nseeds: 4\n")
    proc = subprocess.Popen([*VSADMIT, "sweep", str(spec), "--out", str(tmp_path / "s"), *executor, "--no-plot"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    workers: list = []
    while time.monotonic() < deadline and len(workers) < 2:  # the two workers (the pool spawns them on submit)
        time.sleep(0.2)
        workers = [c for c in parent.children(recursive=True) if "resource_tracker" not in " ".join(c.cmdline())]
    assert len(workers) >= 2
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _, alive = psutil.wait_procs(workers, timeout=10)
    for p in alive:
        p.kill()
    assert not alive


def test_a_sweep_into_a_folder_another_writer_holds_is_refused(tmp_path, capsys):
    from drake_vsadmit.files.lock import FolderLock  # noqa: PLC0415

    spec = tmp_path / "spec.yaml"
    spec.write_text(TINY_SWEEP)
    with FolderLock(tmp_path / "s", command="another sweep"):
        assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "s"), "--workers", "1", "--no-plot"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert f"is in use by PID {os.getpid()} (`another sweep`" in err[-1]
    assert not (tmp_path / "s" / "spec.yaml").exists()


def test_an_import_a_signal_cut_short_is_reported_as_the_interruption(monkeypatch, capsys):
    """pybind11 turns a KeyboardInterrupt inside a compiled module's initialisation into ImportError: after a
    received Ctrl-C, that error is the interruption (130); without one, it is a failure (1)."""
    from drake_vsadmit.cli import commands

    def cmd_boom(args) -> int:
        if args.signal:
            try:  # what pybind11 does with a KeyboardInterrupt raised in a module's initialisation
                os.kill(os.getpid(), signal.SIGINT)
                signal.pause()
            except KeyboardInterrupt:
                raise ImportError("initialization failed") from None
        raise ImportError("initialization failed")

    def add_boom_parser(sub, common) -> None:
        boom = sub.add_parser("boom", parents=[common])
        boom.add_argument("--signal", action="store_true")
        boom.set_defaults(func=cmd_boom)

    monkeypatch.setattr(commands, "SUBCOMMANDS", (*commands.SUBCOMMANDS, add_boom_parser))
    assert cli.main(["boom"]) == 1
    assert "ImportError: initialization failed" in capsys.readouterr().err
    assert cli.main(["boom", "--signal"]) == 130
    assert capsys.readouterr().err == "vsadmit boom: interrupted; what was computed is kept\n"


@pytest.mark.parametrize("command", [["paper", "--duration", "0.01"], ["compare", "--case", "1", "--duration", "0.01"],
                                     ["studies", "--only", "friction", "--doc", "s.md"]])  # fmt: skip
def test_a_batch_into_the_folder_of_one_run_is_refused(tmp_path, monkeypatch, capsys, command):
    """paper, compare and studies mix their folders and files among a `vsadmit run` folder's otherwise (the
    paper suite ran into one, its runs.json beside the run's metrics.json)."""
    from drake_vsadmit.running.run_folder import RUN_MARKER, RUN_MARKER_FILE

    monkeypatch.chdir(tmp_path)
    run = tmp_path / "one_run"
    run.mkdir()
    (run / RUN_MARKER_FILE).write_text(json.dumps(RUN_MARKER))
    out = run
    if command[0] == "compare":  # compare writes OUT/case1/: make that the run folder
        out, run = tmp_path, run.rename(tmp_path / "case1")
    assert cli.main([*command, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "it is the folder of one `vsadmit run`" in err[0], err
    assert [p.name for p in run.iterdir()] == [RUN_MARKER_FILE]  # nothing written into it


def test_diagram_into_a_file_is_named_like_every_other_output(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert cli.main(["diagram", "--dot-only", "--out", str(tmp_path / "f")]) == 2
    assert capsys.readouterr().err == (
        f"vsadmit diagram: invalid --out '{tmp_path / 'f'}': it is a file; allowed: a folder (new or existing)\n"
    )


@pytest.mark.parametrize("argv", [["cell", "--lcm-url", "memq://"], ["control", "--set", "lcm.url=memq://"]])
def test_the_in_process_lcm_bus_is_refused_for_the_two_processes(argv, capsys):
    """memq joins the threads of one process: `vsadmit cell` and `vsadmit control` on it each waited their start
    timeout and then blamed the other ('no command from the controller within 30 s')."""
    assert cli.main([*argv, "--duration", "0.01"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "memq is a bus inside one process" in err[0], err
