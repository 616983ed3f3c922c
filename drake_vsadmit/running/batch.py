"""The one batch engine: every batch of runs (``vsadmit paper``, ``compare``, ``sweep``, ``studies``) runs here.

- **Executors** (:func:`make_executor`): this process (``--workers 1``), a pool of *spawned* worker processes
  (a fresh interpreter each: no threads and no Drake state are forked; each imports pydrake once, when it
  starts, and serves many runs), or Dask (a LocalCluster of worker processes, or the scheduler at an
  address).  Each executor starts its workers in ``_start`` and stops them in ``_stop`` and nowhere else; a
  ``with`` block holds them, and nested blocks share one start (the studies run several sweeps on one pool).
- **Tasks** are plain data handed to a module-level function (picklable: the spawned and the Dask workers
  import it by name); :meth:`results` yields ``(task, fn(task))`` as runs finish, or ``(task, the exception)``
  for a run that was lost with its worker.  A worker that dies fails only the runs in flight.
- **One progress bar** (:class:`ProgressBar`, tqdm on stderr): runs done, failed, time left.
- **One resume rule** (:func:`finished_ok`): a run whose folder's ``metrics.json`` says ``"status": "ok"``
  for this very configuration, written by this very code (the fingerprint of
  :mod:`drake_vsadmit.files.code_version` in its marker), is skipped; failed, missing and other code's runs are
  run again.
- Ctrl-C, and SIGTERM (:func:`drake_vsadmit.files.process.sigterm_as_interrupt`), stop the workers at once; what
  finished is kept.
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from drake_vsadmit.config import ConfigError
from drake_vsadmit.files.process import die_with_parent, sigterm_as_interrupt
from drake_vsadmit.running.dask_probe import check_dask_scheduler
from drake_vsadmit.running.run_folder import (
    CONFIG_FILE,
    METRICS_FILE,
    STATUS_OK,
    load_metrics,
    written_by_this_code,
)

#: Environment of every worker process: one thread each (numpy's BLAS would otherwise start one per core).
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: How long ``--dask-scheduler`` tries to reach the scheduler [s].
CONNECT_TIMEOUT_S = 10
#: Runs handed to each pool worker at a time (one running, one queued: no worker waits between runs).
RUNS_IN_FLIGHT_PER_WORKER = 2

Task = object
Result = object


# ----------------------------------------------------------------------------------------------------------
# The resume rule


def finished_ok(folder: Path | None, config_yaml: str | None = None, required: Iterable[str] = ()) -> bool:
    """Whether a run need not run again: its folder's metrics.json says ok, its config.yaml is ``config_yaml``
    (when given: the folder holds this configuration's run, not another's), the code that wrote it is the code
    running now (the marker's fingerprint) and the ``required`` files are there.  A run without a folder, a
    failed one, a corrupt metrics.json or one made by other code runs again."""
    if folder is None or not (Path(folder) / METRICS_FILE).is_file():
        return False
    folder = Path(folder)
    try:
        if load_metrics(folder).get("status") != STATUS_OK:
            return False
        if config_yaml is not None and (folder / CONFIG_FILE).read_text(encoding="utf-8") != config_yaml:
            return False
        if not written_by_this_code(folder):
            return False
    except (ConfigError, OSError, UnicodeDecodeError):
        return False
    return all((folder / name).is_file() for name in required)


# ----------------------------------------------------------------------------------------------------------
# Workers


def init_worker(parent_pid: int) -> None:
    """A pool worker: Ctrl-C is the parent's to handle (it stops the workers), the worker ends with its parent
    (even a SIGKILLed one); figures drawn off-screen; what every run needs (pydrake, the compiled kernels)
    imported once, up front."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)
    os.environ.setdefault("MPLBACKEND", "Agg")
    import drake_vsadmit.model.kernels  # noqa: F401, PLC0415
    import drake_vsadmit.running.run_folder  # noqa: F401, PLC0415
    import drake_vsadmit.running.simulate  # noqa: F401, PLC0415


class _Workers:
    """What every executor shares: ``with`` starts the workers once (nested blocks share them) and stops them
    when the outermost block ends, at once when it ends with an exception (Ctrl-C)."""

    description = ""

    def __init__(self) -> None:
        self._depth = 0

    def __enter__(self):
        if self._depth == 0:
            self._start()
        self._depth += 1
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self._depth -= 1
        if self._depth == 0:
            self._stop(abort=exc_type is not None)

    def _start(self) -> None:
        """Start the workers (the one place they are started)."""

    def _stop(self, abort: bool) -> None:
        """Stop the workers (the one place they are stopped); ``abort``: now, losing the runs in flight."""


class SerialExecutor(_Workers):
    """Runs in this process, one after the other (``--workers 1``)."""

    description = "this process"

    def results(self, tasks: list[Task], fn: Callable[[Task], Result]) -> Iterator[tuple[Task, Result]]:
        """``(task, fn(task))`` for each task, in order."""
        for task in tasks:
            yield task, fn(task)


class ProcessExecutor(_Workers):
    """A pool of ``workers`` spawned processes, reused across runs, one thread each (SINGLE_THREAD_ENV).

    At most RUNS_IN_FLIGHT_PER_WORKER runs per worker are handed out at a time; a worker that dies (a crash in
    native code) fails the runs in flight and the pool is started again for the rest."""

    def __init__(self, workers: int) -> None:
        super().__init__()
        self.workers = workers
        self.description = f"{workers} worker processes"
        self._pool: ProcessPoolExecutor | None = None
        self._saved_env: dict[str, str | None] = {}

    def _new_pool(self) -> ProcessPoolExecutor:
        context = multiprocessing.get_context("spawn")  # a fresh interpreter: no threads or Drake state forked
        return ProcessPoolExecutor(
            max_workers=self.workers, mp_context=context, initializer=init_worker, initargs=(os.getpid(),)
        )

    def _start(self) -> None:
        # Workers inherit the environment when they start (lazily, as runs are submitted): set for the pool's life.
        self._saved_env = _environment()
        os.environ.update(SINGLE_THREAD_ENV)
        self._pool = self._new_pool()

    def _stop(self, abort: bool) -> None:
        try:
            if self._pool is not None:
                if abort:
                    _terminate_pool(self._pool)
                else:
                    self._pool.shutdown(wait=True)
        finally:
            self._pool = None
            _restore_environment(self._saved_env)

    def results(self, tasks: list[Task], fn: Callable[[Task], Result]) -> Iterator[tuple[Task, Result]]:
        """``(task, fn(task))`` as runs finish, or ``(task, the exception)`` for a run that was lost; ``fn`` must
        be importable by name (a module-level function)."""
        pending = iter(tasks)
        inflight: dict[Future, Task] = {}

        def refill() -> None:
            while len(inflight) < RUNS_IN_FLIGHT_PER_WORKER * self.workers:
                task = next(pending, None)
                if task is None:
                    return
                inflight[self._pool.submit(fn, task)] = task

        refill()
        while inflight:
            done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
            broken = False
            for fut in done:
                task = inflight.pop(fut)
                try:
                    out: object = fut.result()
                except Exception as e:  # the run was lost, not failed by itself (its worker died, say)
                    out = e
                    broken = broken or isinstance(e, BrokenProcessPool)
                yield task, out
            if broken:  # every run still in flight is lost with the pool; start a new one for the rest
                for task in list(inflight.values()):
                    yield task, BrokenProcessPool("a worker process died while this run was in flight")
                inflight.clear()
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = self._new_pool()
            refill()


def _environment() -> dict[str, str | None]:
    return {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}


def _restore_environment(saved: dict[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _terminate_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the worker processes now (their runs are lost, to be rerun)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in processes:
        with contextlib.suppress(Exception):
            p.join(timeout=5)


class DaskExecutor(_Workers):
    """Runs as Dask tasks (``pure=False``: every run computes): on an existing cluster (``address``) or on a
    LocalCluster on 127.0.0.1 with ``local_workers`` single-threaded worker processes."""

    def __init__(self, address: str | None = None, local_workers: int | None = None) -> None:
        super().__init__()
        if (address is None) == (local_workers is None):
            raise ValueError("DaskExecutor: give exactly one of address and local_workers")
        self.address = address
        self.local_workers = local_workers
        self.description = (
            f"the Dask cluster at {address}" if address else f"a local Dask cluster of {local_workers} workers"
        )
        self._cluster = None
        self._client = None
        self._futures: list = []
        self._saved_env: dict[str, str | None] = {}

    def _start(self) -> None:
        from distributed import Client, LocalCluster  # noqa: PLC0415 (only for Dask batches)

        if self.address is not None:
            check_dask_scheduler(self.address)  # a listener that is not Dask: refused in seconds, saying what it is

        # Dask's nannies run in this process and set their workers' environment in ours: restored on leaving.
        self._saved_env = _environment()
        if self.local_workers is not None:
            self._cluster = LocalCluster(
                n_workers=self.local_workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,
                env=dict(SINGLE_THREAD_ENV),
            )
            self._client = Client(self._cluster)
            return
        try:
            self._client = Client(self.address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError, TypeError) as e:
            _restore_environment(self._saved_env)
            first = (str(e).strip().splitlines() or [type(e).__name__])[0]
            raise ConfigError(
                f"invalid --dask-scheduler {self.address!r}: cannot connect ({first}); allowed: the address of a "
                "running Dask scheduler, e.g. tcp://10.0.0.5:8786"
            ) from None

    def _stop(self, abort: bool) -> None:
        with contextlib.suppress(Exception):
            if abort and self._futures:
                self._client.cancel(self._futures, force=True)
        with contextlib.suppress(Exception):
            self._client.close()
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close()
        self._client = self._cluster = None
        self._futures = []
        _restore_environment(self._saved_env)

    def results(self, tasks: list[Task], fn: Callable[[Task], Result]) -> Iterator[tuple[Task, Result]]:
        """``(task, fn(task))`` as runs finish, or ``(task, the exception)`` for a task that was lost."""
        from distributed import as_completed  # noqa: PLC0415

        if not tasks:
            return
        self._futures = self._client.map(fn, tasks, pure=False)
        task_of = {fut.key: task for fut, task in zip(self._futures, tasks, strict=True)}
        for fut in as_completed(self._futures):
            try:
                out: object = fut.result()
            except Exception as e:  # the task was lost (a worker died, the package is missing on a worker)
                out = e
            task = task_of[fut.key]
            fut.release()
            yield task, out


Executor = SerialExecutor | ProcessExecutor | DaskExecutor


def make_executor(
    workers: int | None = None, dask_scheduler: str | None = None, dask_local: int | None = None
) -> Executor:
    """The executor of the ``--workers``, ``--dask-scheduler`` and ``--dask-local`` flags: a Dask cluster if
    asked for, else ``workers`` processes (default: the cores this process may use; 1: in this process)."""
    if dask_scheduler is not None:
        return DaskExecutor(address=dask_scheduler)
    if dask_local is not None:
        return DaskExecutor(local_workers=dask_local)
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return SerialExecutor() if workers <= 1 else ProcessExecutor(workers)


# ----------------------------------------------------------------------------------------------------------
# The batch: tasks in, results out as they finish, one progress bar


class ProgressBar:
    """The tqdm bar of a batch (on stderr): runs done, failures and the time left, estimated from the relative
    costs of the runs still to finish (``show=None``: shown on a terminal only)."""

    def __init__(self, costs: list[float], show: bool | None = None) -> None:
        from tqdm import tqdm  # noqa: PLC0415

        self._bar = tqdm(
            total=len(costs),
            unit="run",
            file=sys.stderr,
            disable=(None if show is None else not show),
            bar_format="{desc}{percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} runs [{elapsed}{postfix}]",
            dynamic_ncols=True,
        )
        self.all_cost, self.done_cost, self.failed = float(sum(costs)), 0.0, 0
        self._started = time.perf_counter()
        self._bar.set_postfix_str("0 failed", refresh=False)

    def advance(self, cost: float, failed: bool) -> None:
        """One run finished (``cost``: its relative cost, as given to the constructor)."""
        self.done_cost += cost
        self.failed += bool(failed)
        elapsed = time.perf_counter() - self._started
        done = self.done_cost
        left = elapsed * (self.all_cost - done) / done if done > 0 else math.nan
        self._bar.set_postfix_str(f"{self.failed} failed, ~{minutes(left)} left", refresh=False)
        self._bar.update(1)

    def write(self, line: str, write: Callable[[str], None] = print) -> None:
        """A line above the bar."""
        with self._bar.external_write_mode():
            write(line)

    def close(self) -> None:
        self._bar.close()


def minutes(seconds: float) -> str:
    """``m:ss``, or ``?`` for an unknown time."""
    if not math.isfinite(seconds):
        return "?"
    return f"{int(seconds // 60)}:{int(seconds % 60):02d}"


def run_batch(
    tasks: list[Task],
    fn: Callable[[Task], Result],
    executor: Executor,
    on_result: Callable[[Task, Result], tuple[bool, str | None]],
    costs: list[float] | None = None,
    bar: bool | None = None,
    log: Callable[[str], None] = print,
) -> None:
    """Run ``fn`` on every task on ``executor``.  ``on_result(task, result or the exception that lost it)``
    takes each run as it finishes (in this process) and returns whether it failed and a line to ``log`` above
    the bar (None: none), numbered ``[done/total]``.

    With ``costs`` (one relative cost per task) the runs start longest first, so that the last to finish are
    short ones, and the bar's time left weighs them; without, they start in order and weigh the same.  The
    executor's workers are started here unless the caller holds them already (``with executor:``)."""
    costs = list(costs) if costs is not None else [1.0] * len(tasks)
    order = sorted(range(len(tasks)), key=lambda i: -costs[i])  # stable: equal costs keep their order
    cost_of = {id(tasks[i]): costs[i] for i in order}
    progress = ProgressBar(costs, show=bar)
    try:
        with sigterm_as_interrupt(), executor:
            for done, (task, out) in enumerate(executor.results([tasks[i] for i in order], fn), start=1):
                failed, line = on_result(task, out)
                progress.advance(cost_of[id(task)], failed)
                if line is not None:
                    progress.write(f"[{done}/{len(tasks)}] {line}", log)
    finally:
        progress.close()
