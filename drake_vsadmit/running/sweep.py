"""``vsadmit sweep``: a parameter sweep from a YAML spec, on worker processes or a Dask cluster, resumable.

The spec (every key but ``case`` and ``controllers`` optional)::

    case: 1                          # a case number or case file, as `vsadmit run --case`
    controllers: [ltasmc, asmc]      # names of drake_vsadmit.config.CONTROLLERS
    duration_s: 5.0                  # simulated time of every run (default: the case's)
    seeds: 3                         # a count (seeds 0, 1, 2) or a list of distinct seeds, e.g. [0, 7]
    grid:                            # full factorial over these fields (dotted configuration fields)
      admittance.rho: [100, 200, 400]
      admittance.k_j: [0.04, 0.08]
    zip:                             # fields that vary together: one more axis (lists of one length)
      saturation.tau_max_Nm: [[8, 8, 8, 8, 8, 8], [12, 12, 12, 12, 12, 12]]
      saturation.tau_min_Nm: [[-8, -8, -8, -8, -8, -8], [-12, -12, -12, -12, -12, -12]]
    random:                          # each field: one distribution and its number of draws (default 1)
      surface.stiffness_N_per_m: {loguniform: [5.0e3, 2.0e4], samples: 3}
      trajectory.force_N: {uniform: [8, 12], samples: 2}
      control.inertia_uncertainty: {normal: [0.0, 0.02]}
      asmc.law: {choice: [integral, static], samples: 2}
    random_seed: 0                   # seeds the draws of `random` (default 0)
    set:                             # fixed changes of every run
      camera.pixel_noise_std_px: 0.025

Runs: every combination of the grid values, the zip points and the random draws (each random field is one more
axis of its ``samples`` draws, crossed with the grid and the other random fields), for every controller and seed.  The
draws are made once, before any run, and shared by all controllers and seeds.  Seed rule: field F's draws come,
one after the other, from ``numpy.random.default_rng(SeedSequence([random_seed, int(sha256(F)[:8], 16)]))``,
so they depend only on ``random_seed``, F and the distribution: adding, removing or reordering other fields
does not change them, and asking for more samples keeps the first ones.  ``choice`` picks with replacement
(identical configurations then run once).

Every run's configuration is built (``config.replace``, the path of ``vsadmit run --set``) and validated
before the first run starts, so a typo anywhere is refused with one line and nothing is run or written.

Output in DIR: ``spec.yaml`` (the spec as given: a DIR holds one sweep), ``runs/<run_id>/`` per run
(``config.yaml``, ``metrics.json``, ``timeseries.npz`` only when asked for; the format of
drake_vsadmit.running.run_folder),
``summary.csv`` (one row per finished run, rebuilt from the run folders) and ``figures/``
(:mod:`drake_vsadmit.reports.sweep_figures`).  ``run_id`` is the start of the sha256 of the resolved
configuration's YAML.

Workers receive plain data (the configuration as YAML text) and build their own diagram (Drake objects do
not pickle); they return metrics and, when asked, the time series, and this process writes every run folder
(atomically, metrics.json last), so the workers of a cluster need no shared file system with it.  A rerun of
the same spec into the same DIR skips the runs whose metrics.json says ``ok`` and reruns failed and missing
ones; Ctrl-C (or SIGTERM) stops the workers, keeps every finished run and writes summary.csv.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import hashlib
import io
import itertools
import json
import logging
import math
import multiprocessing
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.config import Config, ConfigError, dump_config, load_config, replace, resolve_config
from drake_vsadmit.config import schema as yaml_schema
from drake_vsadmit.files.atomic import write_text_atomic
from drake_vsadmit.files.lock import LOCK_FILE, FolderLock
from drake_vsadmit.files.process import die_with_parent
from drake_vsadmit.running.dask_probe import check_dask_scheduler
from drake_vsadmit.running.run_folder import METRICS_FILE, STATUS_FAILED, STATUS_OK, RunRecord, load_metrics, write_run
from drake_vsadmit.running.signals import TIMESERIES_KEYS

#: Files and folders of a sweep folder.
SPEC_FILE = "spec.yaml"
SUMMARY_FILE = "summary.csv"
RUNS_DIR = "runs"
FIGURES_DIR = "figures"
#: Hex digits of sha256(config.yaml) that name a run (64 bits).
RUN_ID_LENGTH = 16

#: Keys of a spec: required, then optional.
REQUIRED_KEYS = ("case", "controllers")
OPTIONAL_KEYS = ("duration_s", "seeds", "grid", "zip", "random", "random_seed", "set")
SPEC_KEYS = REQUIRED_KEYS + OPTIONAL_KEYS
#: Distributions of ``random:`` and what their parameters are.
DISTRIBUTIONS = {
    "uniform": "[low, high] with low < high",
    "normal": "[mean, standard deviation] with standard deviation > 0",
    "loguniform": "[low, high] with 0 < low < high",
    "choice": "a non-empty list of values",
}
#: Configuration fields a spec sets through its own keys, not through grid, random or set.
OWN_KEYS = {"controller": "controllers", "seed": "seeds"}
#: Environment of every worker process: one thread each (numpy's BLAS would otherwise start one per core).
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: Columns of summary.csv around the swept fields and the metrics (METRICS, in its order, wall_time_s last).
ID_COLUMNS = ("run_id", "controller", "seed")
STATUS_COLUMNS = ("status", "error", "wall_time_s")
#: The most runs a plan may hold: each is a configuration built and validated up front (about 5 kB of YAML and a
#: Config) and a simulation of seconds to minutes, so 10**5 is hundreds of MB and weeks of computing.
MAX_PLAN_RUNS = 10**5
#: How long ``--dask-scheduler`` tries to reach the scheduler [s].
CONNECT_TIMEOUT_S = 10
#: ``failure["system"]`` of a run that raised in the sweep's own machinery (not in a block of the diagram).
SWEEP_SYSTEM = "sweep"


class SpecError(ConfigError):
    """The sweep spec is invalid; the message is one line naming the key, the value and what is allowed."""


# ----------------------------------------------------------------------------------------------------------
# The spec


@dataclass(frozen=True)
class RandomAxis:
    """One field of ``random:``: ``samples`` draws from a distribution, made once per sweep (module docstring)."""

    field: str
    distribution: str
    params: tuple
    samples: int = 1

    def draw(self, random_seed: int) -> list[object]:
        """The draws, one after the other from the field's own generator (the seed rule of the module)."""
        key = int(hashlib.sha256(self.field.encode()).hexdigest()[:8], 16)
        rng = np.random.default_rng(np.random.SeedSequence([random_seed, key]))
        out: list[object] = []
        for _ in range(self.samples):
            if self.distribution == "uniform":
                out.append(float(rng.uniform(*self.params)))
            elif self.distribution == "normal":
                out.append(float(rng.normal(*self.params)))
            elif self.distribution == "loguniform":
                lo, hi = self.params
                out.append(float(math.exp(rng.uniform(math.log(lo), math.log(hi)))))
            else:  # choice
                out.append(self.params[int(rng.integers(len(self.params)))])
        return out


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (module docstring); ``data`` is the parsed YAML (what two specs are compared by)."""

    case: str
    controllers: tuple[str, ...]
    seeds: tuple[int, ...] = (0,)
    duration_s: object | None = None
    grid: tuple[tuple[str, tuple], ...] = ()
    #: Fields that vary together: one axis whose i-th point takes the i-th value of every field.
    zip: tuple[tuple[str, tuple], ...] = ()
    random: tuple[RandomAxis, ...] = ()
    set: tuple[tuple[str, object], ...] = ()
    random_seed: int = 0
    text: str = ""
    data: dict = field(default_factory=dict)

    @property
    def swept_fields(self) -> tuple[str, ...]:
        """The dotted fields that vary between runs: the grid's, then the random ones (summary.csv columns)."""
        return tuple(f for f, _ in self.grid) + tuple(f for f, _ in self.zip) + tuple(a.field for a in self.random)


def _bad(where: str, key: str, value: object, allowed: str) -> SpecError:
    return SpecError(f"invalid sweep spec{where}: {key} = {value!r}; allowed: {allowed}")


def _is_int(x: object) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _as_number(x: object) -> float | None:
    """A finite number, also written as text (YAML 1.1 reads 5.0e3 as a string, as config fields allow); else
    None."""
    if isinstance(x, bool) or not isinstance(x, (int, float, str)):
        return None
    try:
        value = float(x)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _fields_mapping(data: dict, key: str, where: str) -> dict:
    value = data.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _bad(where, key, value, "a mapping of dotted configuration fields (e.g. admittance.rho)")
    for name in value:
        if not isinstance(name, str) or not name.strip():
            raise _bad(where, f"{key} key", name, "a dotted configuration field (e.g. admittance.rho)")
        if name in OWN_KEYS:
            raise _bad(where, f"{key}.{name}", value[name], f"the spec's own key `{OWN_KEYS[name]}` for {name}")
    return value


def _random_axis(name: str, value: object, where: str) -> RandomAxis:
    allowed = f"a mapping with one of {list(DISTRIBUTIONS)} and optionally samples (an integer >= 1)"
    if not isinstance(value, dict):
        raise _bad(where, f"random.{name}", value, allowed)
    dists = [k for k in value if k in DISTRIBUTIONS]
    unknown = [k for k in value if k not in DISTRIBUTIONS and k != "samples"]
    if unknown or len(dists) != 1:
        raise _bad(where, f"random.{name}", value, allowed)
    dist = dists[0]
    params = value[dist]
    samples = value.get("samples", 1)
    if not _is_int(samples) or not 1 <= samples <= MAX_PLAN_RUNS:
        raise _bad(where, f"random.{name}.samples", samples, f"an integer in [1, {MAX_PLAN_RUNS:,}] (the most runs a "
                   "sweep may plan)")  # fmt: skip
    if dist == "choice":
        ok = isinstance(params, list) and len(params) > 0
    else:
        numbers = [_as_number(p) for p in params] if isinstance(params, list) else []
        ok = len(numbers) == 2 and None not in numbers
        if ok:
            params = numbers
        if ok and dist in ("uniform", "loguniform"):
            ok = params[0] < params[1] and (dist == "uniform" or params[0] > 0)
        if ok and dist == "normal":
            ok = params[1] > 0
    if not ok:
        raise _bad(where, f"random.{name}.{dist}", value[dist], DISTRIBUTIONS[dist])
    return RandomAxis(name, dist, tuple(params), samples)


def parse_spec(text: str, where: str = "") -> SweepSpec:
    """Parse a spec's YAML text (``where``: " in FILE" for messages); shape and types only: the configuration
    fields and values are checked by :func:`plan_sweep`."""
    try:
        data = yaml_schema.load_yaml(text)
    except yaml_schema.SchemaError as e:
        raise SpecError(f"invalid sweep spec{where}: {e}") from None
    if not isinstance(data, dict):
        raise _bad(where, "<top level>", data, f"a mapping with the keys {list(SPEC_KEYS)}")
    for key in data:
        if key not in SPEC_KEYS:
            raise SpecError(f"invalid sweep spec{where}: unknown key {key!r}; the keys are {list(SPEC_KEYS)}")
    for key in REQUIRED_KEYS:
        if key not in data:
            raise SpecError(f"invalid sweep spec{where}: missing key {key!r}; required: {list(REQUIRED_KEYS)}")
    case = data["case"]
    if not (_is_int(case) and case >= 0) and not (isinstance(case, str) and case.strip()):
        raise _bad(where, "case", case, "a case number (cases/caseN.yaml) or a case file")
    controllers = data["controllers"]
    if (
        not isinstance(controllers, list)
        or not controllers
        or not all(isinstance(c, str) for c in controllers)
        or len(set(controllers)) != len(controllers)
    ):
        raise _bad(where, "controllers", controllers, "a non-empty list of distinct controller names")
    seeds_value = data.get("seeds", 1)
    if _is_int(seeds_value) and seeds_value > MAX_PLAN_RUNS:
        raise _bad(where, "seeds", seeds_value, f"at most {MAX_PLAN_RUNS:,} seeds (the most runs a sweep may plan)")
    if _is_int(seeds_value) and seeds_value >= 1:
        seeds = tuple(range(seeds_value))
    elif (
        isinstance(seeds_value, list)
        and seeds_value
        and all(_is_int(s) for s in seeds_value)
        and len(set(seeds_value)) == len(seeds_value)
    ):
        seeds = tuple(seeds_value)
    else:
        raise _bad(where, "seeds", seeds_value, "a count (an integer >= 1) or a non-empty list of distinct integers")
    random_seed = data.get("random_seed", 0)
    if not _is_int(random_seed) or not 0 <= random_seed < 2**32:
        raise _bad(where, "random_seed", random_seed, "an integer in [0, 2**32)")
    grid = _fields_mapping(data, "grid", where)
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise _bad(where, f"grid.{name}", values, "a non-empty list of values")
    zipped = _fields_mapping(data, "zip", where)
    lengths = set()
    for name, values in zipped.items():
        if not isinstance(values, list) or not values:
            raise _bad(where, f"zip.{name}", values, "a non-empty list of values")
        lengths.add(len(values))
    if len(lengths) > 1:
        raise _bad(where, "zip", {k: len(v) for k, v in zipped.items()}, "lists of one length (they vary together)")
    random = {name: _random_axis(name, v, where) for name, v in _fields_mapping(data, "random", where).items()}
    fixed = _fields_mapping(data, "set", where)
    seen: dict[str, str] = {}
    duration = data.get("duration_s")
    if duration is not None:
        seen["simulation.duration_s"] = "duration_s"
    for section, names in (("grid", grid), ("zip", zipped), ("random", random), ("set", fixed)):
        for name in names:
            if name in seen:
                raise SpecError(
                    f"invalid sweep spec{where}: {section}.{name} is also given in {seen[name]}; allowed: each field "
                    "in one place"
                )
            seen[name] = f"{section}.{name}"
    per_point = math.prod(len(v) for v in grid.values()) * math.prod(a.samples for a in random.values())
    size = len(controllers) * len(seeds) * per_point * next(iter(lengths), 1)
    if size > MAX_PLAN_RUNS:
        raise SpecError(
            f"invalid sweep spec{where}: it plans {size:,} runs (controllers x seeds x grid x zip x random samples); "
            f"allowed: at most {MAX_PLAN_RUNS:,}"
        )
    return SweepSpec(
        case=str(case),
        controllers=tuple(controllers),
        seeds=seeds,
        duration_s=duration,
        grid=tuple((name, tuple(values)) for name, values in grid.items()),
        zip=tuple((name, tuple(values)) for name, values in zipped.items()),
        random=tuple(random.values()),
        set=tuple(fixed.items()),
        random_seed=random_seed,
        text=text,
        data=data,
    )


def load_spec(path: Path | str) -> SweepSpec:
    """Read and parse a spec file (:func:`parse_spec`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(f"invalid sweep spec {str(path)!r}: no such file") from None
    except IsADirectoryError:
        raise SpecError(f"invalid sweep spec {str(path)!r}: it is a directory; allowed: a YAML file") from None
    except UnicodeDecodeError:
        raise SpecError(f"invalid sweep spec {str(path)!r}: not a text (UTF-8 YAML) file") from None
    except OSError as e:
        raise SpecError(f"invalid sweep spec {str(path)!r}: {e.strerror}") from None
    return parse_spec(text, f" {str(path)!r}")


# ----------------------------------------------------------------------------------------------------------
# The plan: every run's configuration, built and validated before anything runs


@dataclass(frozen=True)
class PlannedRun:
    """One run of a sweep: its id, controller, seed, swept values (as the configuration holds them)."""

    run_id: str
    controller: str
    seed: int
    point: tuple[tuple[str, object], ...]
    config: Config
    config_yaml: str


@dataclass
class SweepPlan:
    """The runs of a spec, in order (points, then controllers, then seeds); ``duplicates``: runs dropped because
    their configuration is another run's (a ``choice`` drawn twice, a grid value listed twice)."""

    spec: SweepSpec
    runs: list[PlannedRun]
    duplicates: int = 0


def run_id_of(config_yaml: str) -> str:
    """The id of a run: the first RUN_ID_LENGTH hex digits of the sha256 of its resolved configuration."""
    return hashlib.sha256(config_yaml.encode("utf-8")).hexdigest()[:RUN_ID_LENGTH]


def field_value(config: Config, dotted: str) -> object:
    """The value of a dotted configuration field, e.g. ``field_value(c, "admittance.rho")``."""
    value: object = config
    for part in dotted.split("."):
        value = getattr(value, part)
    return yaml_schema.plain(value)


def plan_sweep(spec: SweepSpec) -> SweepPlan:
    """Every run's configuration, built with ``config.replace`` and validated: a bad field, value, controller or
    seed raises :class:`~drake_vsadmit.config.ConfigError` with the message ``vsadmit run`` gives."""
    fixed: dict[str, object] = dict(spec.set)
    if spec.duration_s is not None:
        fixed["simulation.duration_s"] = spec.duration_s
    base = resolve_config(spec.case, fixed)
    # Controllers and seeds are checked once each (the messages of `vsadmit run --set controller=...`); each run
    # is then its point's configuration with them set, validated again as a whole.
    for controller in spec.controllers:
        replace(base, controller=controller)
    for seed in spec.seeds:
        replace(base, seed=seed)
    # Each axis is a list of points; a point is a tuple of (field, value) pairs (one pair but for zip).
    axes = [[((name, v),) for v in values] for name, values in spec.grid]
    if spec.zip:
        axes.append([tuple((name, values[i]) for name, values in spec.zip) for i in range(len(spec.zip[0][1]))])
    axes += [[((axis.field, v),) for v in axis.draw(spec.random_seed)] for axis in spec.random]
    runs: list[PlannedRun] = []
    seen: set[str] = set()
    duplicates = 0
    for combination in itertools.product(*axes):
        changes = dict(pair for point in combination for pair in point)
        point_config = replace(base, **changes) if changes else base
        point = tuple((name, field_value(point_config, name)) for name in spec.swept_fields)
        for controller in spec.controllers:
            for seed in spec.seeds:
                config = dataclasses.replace(point_config, controller=controller, seed=seed).validate()
                text = dump_config(config)
                run_id = run_id_of(text)
                if run_id in seen:
                    duplicates += 1
                    continue
                seen.add(run_id)
                runs.append(PlannedRun(run_id, controller, seed, point, config, text))
    return SweepPlan(spec, runs, duplicates)


# ----------------------------------------------------------------------------------------------------------
# What a worker does: plain data in, plain data out


def run_task(task: dict) -> dict:
    """Simulate one run in this process: ``task`` is ``{"run_id", "config_yaml", "save_timeseries"}``; returns
    ``{"run_id", "metrics", "timeseries"}`` (timeseries None unless asked for).  A run that raises is returned
    as a failed run (its error in ``metrics["failure"]``); Ctrl-C is not caught."""
    from drake_vsadmit.running.run_folder import run_case  # noqa: PLC0415 (pydrake's simulation only in workers)

    start = time.perf_counter()
    try:
        config = load_config(data=task["config_yaml"])
        record = run_case(config, None, plot=False)
    except Exception as e:  # recorded in the run's metrics.json; the sweep goes on
        metrics = failure_metrics(e, time.perf_counter() - start)
        return {"run_id": task["run_id"], "metrics": metrics, "timeseries": None}
    ts = record.timeseries
    keep = task["save_timeseries"] and all(k in ts for k in TIMESERIES_KEYS)
    return {"run_id": task["run_id"], "metrics": record.metrics, "timeseries": ts if keep else None}


def failure_metrics(error: BaseException, wall_time_s: float = math.nan) -> dict[str, object]:
    """metrics.json of a run that raised outside the simulation (or whose worker died)."""
    first = (str(error).strip().splitlines() or [""])[0]
    return {
        "status": STATUS_FAILED,
        "failure": {"reason": f"{type(error).__name__}: {first}", "system": SWEEP_SYSTEM, "kind": type(error).__name__},
        "warnings": [],
        "wall_time_s": wall_time_s,
    }


def _init_worker(parent_pid: int) -> None:
    """A pool worker: Ctrl-C is the parent's to handle (it stops the workers), the worker ends with its parent
    (even a SIGKILLed one); pydrake imported once, up front."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)
    import drake_vsadmit.running.run_folder  # noqa: F401, PLC0415
    import drake_vsadmit.running.simulate  # noqa: F401, PLC0415


# ----------------------------------------------------------------------------------------------------------
# Executors: each yields (task, result dict or the exception that lost it) as runs finish


class SerialExecutor:
    """Runs in this process, one after the other (``--workers 1``)."""

    description = "this process"

    def __enter__(self) -> SerialExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def results(self, tasks: list[dict], fn: Callable[[dict], dict] = run_task) -> Iterator[tuple[dict, object]]:
        """``(task, fn(task))`` for each task, as they finish."""
        for task in tasks:
            yield task, fn(task)


class ProcessExecutor:
    """A pool of ``workers`` spawned processes, reused across runs, one thread each (SINGLE_THREAD_ENV).

    At most two runs per worker are handed out at a time; a worker that dies (a crash in native code) fails
    the runs in flight and the pool is started again for the rest.  Leaving with an exception (Ctrl-C) stops
    the workers at once."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.description = f"{workers} worker processes"
        self._pool: ProcessPoolExecutor | None = None
        self._saved_env: dict[str, str | None] = {}

    def _start(self) -> ProcessPoolExecutor:
        context = multiprocessing.get_context("spawn")  # a fresh interpreter: no threads or Drake state forked
        return ProcessPoolExecutor(
            max_workers=self.workers, mp_context=context, initializer=_init_worker, initargs=(os.getpid(),)
        )

    def __enter__(self) -> ProcessExecutor:
        # Workers inherit the environment when they start (lazily, as runs are submitted): set it for the pool's life.
        self._saved_env = _environment()
        os.environ.update(SINGLE_THREAD_ENV)
        self._pool = self._start()
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        try:
            if self._pool is not None:
                if exc_type is None:
                    self._pool.shutdown(wait=True)
                else:
                    _stop_pool(self._pool)
        finally:
            _restore_environment(self._saved_env)

    def results(self, tasks: list[dict], fn: Callable[[dict], dict] = run_task) -> Iterator[tuple[dict, object]]:
        """``(task, fn(task))`` as runs finish, or ``(task, the exception)`` for a task that was lost; ``fn`` must
        be importable by name (a module-level function)."""
        pending = iter(tasks)
        inflight: dict[Future, dict] = {}

        def refill() -> None:
            while len(inflight) < 2 * self.workers:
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
                self._pool = self._start()
            refill()


def _environment() -> dict[str, str | None]:
    return {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}


def _restore_environment(saved: dict[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _stop_pool(pool: ProcessPoolExecutor) -> None:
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


class DaskExecutor:
    """Runs as Dask tasks (``pure=False``: every run computes): on an existing cluster (``address``) or on a
    LocalCluster on 127.0.0.1 with ``local_workers`` single-threaded worker processes."""

    def __init__(self, address: str | None = None, local_workers: int | None = None) -> None:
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

    def __enter__(self) -> DaskExecutor:
        from distributed import Client, LocalCluster  # noqa: PLC0415 (only for Dask sweeps)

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
        else:
            check_dask_scheduler(self.address)  # a listener that is not Dask: refused in seconds, saying what it is
            try:
                self._client = Client(self.address, timeout=f"{CONNECT_TIMEOUT_S}s")
            except (OSError, TimeoutError, ValueError, TypeError) as e:
                first = (str(e).strip().splitlines() or [type(e).__name__])[0]
                raise ConfigError(
                    f"invalid --dask-scheduler {self.address!r}: cannot connect ({first}); allowed: the address of a "
                    "running Dask scheduler, e.g. tcp://10.0.0.5:8786"
                ) from None
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        with contextlib.suppress(Exception):
            if exc_type is not None and self._futures:
                self._client.cancel(self._futures, force=True)
        with contextlib.suppress(Exception):
            self._client.close()
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close()
        _restore_environment(self._saved_env)

    def results(self, tasks: list[dict], fn: Callable[[dict], dict] = run_task) -> Iterator[tuple[dict, object]]:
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
    """The executor of ``vsadmit sweep``'s flags: a Dask cluster if asked for, else ``workers`` processes
    (default: the cores this process may use; 1: in this process)."""
    if dask_scheduler is not None:
        return DaskExecutor(address=dask_scheduler)
    if dask_local is not None:
        return DaskExecutor(local_workers=dask_local)
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return SerialExecutor() if workers <= 1 else ProcessExecutor(workers)


# ----------------------------------------------------------------------------------------------------------
# The sweep folder


def run_dir(out_dir: Path, run_id: str) -> Path:
    """The folder of one run in a sweep folder."""
    return Path(out_dir) / RUNS_DIR / run_id


def prepare_sweep_dir(out_dir: Path, spec: SweepSpec, write: bool = True) -> Path:
    """A new or empty folder (spec.yaml is written unless not ``write``: a check only), or one holding this same
    spec (to resume); anything else is refused with one line."""
    out_dir = Path(out_dir)
    spec_file = out_dir / SPEC_FILE
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(f"invalid --out {str(out_dir)!r}: it is a file; allowed: a folder (new, empty or a sweep's)")
    if spec_file.is_file():
        try:
            held = yaml_schema.load_yaml(spec_file.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml_schema.SchemaError):
            held = None
        if held != spec.data:
            raise ConfigError(
                f"invalid --out {str(out_dir)!r}: it holds another sweep (its {SPEC_FILE} differs from this spec); "
                "allowed: the same spec (to resume that sweep), or a new or empty folder"
            )
        return out_dir
    if out_dir.is_dir() and any(p.name != LOCK_FILE for p in out_dir.iterdir()):
        raise ConfigError(
            f"invalid --out {str(out_dir)!r}: the folder is not empty and holds no {SPEC_FILE}; allowed: a new or "
            "empty folder, or a sweep's folder to resume it"
        )
    if not write:
        return out_dir
    try:
        write_text_atomic(spec_file, spec.text)
    except OSError as e:
        raise ConfigError(f"invalid --out {str(out_dir)!r}: cannot write there ({e.strerror})") from None
    return out_dir


def _finished_ok(folder: Path) -> bool:
    if not (folder / METRICS_FILE).is_file():
        return False
    try:
        return load_metrics(folder).get("status") == STATUS_OK
    except ConfigError:  # a corrupt metrics.json: run it again
        return False


def write_result(out_dir: Path, run: PlannedRun, metrics: dict, timeseries: dict | None) -> Path:
    """Replace the run's folder with this result (an earlier failed attempt's files go first, metrics.json
    before the rest, so the folder never looks finished with old files)."""
    folder = run_dir(out_dir, run.run_id)
    if folder.exists():
        (folder / METRICS_FILE).unlink(missing_ok=True)
        shutil.rmtree(folder)
    metrics = {"case": run.config.case, "controller": run.controller, "seed": run.seed, **metrics}
    return write_run(folder, run.config, metrics, timeseries)


def error_text(metrics: dict, config: Config) -> str:
    """The one-line error of a failed run (empty for a run that is ok)."""
    failure = metrics.get("failure") or {}
    if metrics.get("status") == STATUS_OK:
        return ""
    if failure.get("time_s") is None or (isinstance(failure.get("time_s"), float) and math.isnan(failure["time_s"])):
        return f"{failure.get('system')}: {failure.get('reason')}"
    return RunRecord(config, metrics, {}).failure_message


def summary_columns(spec: SweepSpec) -> list[str]:
    """The columns of summary.csv."""
    metric_keys = [k for k in METRICS if k not in STATUS_COLUMNS]
    return [*ID_COLUMNS, *spec.swept_fields, *metric_keys, *STATUS_COLUMNS]


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def summary_rows(plan: SweepPlan, out_dir: Path) -> list[dict[str, object]]:
    """One row per planned run whose folder holds a metrics.json, in plan order (read from the folders)."""
    rows = []
    for run in plan.runs:
        folder = run_dir(out_dir, run.run_id)
        if not (folder / METRICS_FILE).is_file():
            continue
        try:
            metrics = load_metrics(folder)
        except ConfigError:
            continue
        row: dict[str, object] = {"run_id": run.run_id, "controller": run.controller, "seed": run.seed}
        row.update(dict(run.point))
        for key in METRICS:
            value = metrics.get(key)
            row[key] = value if isinstance(value, (int, float)) and not isinstance(value, bool) else None
        row["status"] = STATUS_OK if metrics.get("status") == STATUS_OK else STATUS_FAILED
        row["error"] = error_text(metrics, run.config)
        rows.append(row)
    return rows


def write_summary(plan: SweepPlan, out_dir: Path) -> tuple[Path, list[dict[str, object]]]:
    """Rebuild DIR/summary.csv from the run folders (atomically); returns its path and rows."""
    rows = summary_rows(plan, out_dir)
    columns = summary_columns(plan.spec)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return write_text_atomic(Path(out_dir) / SUMMARY_FILE, buf.getvalue()), rows


# ----------------------------------------------------------------------------------------------------------
# The sweep


@dataclass
class SweepResult:
    """What a sweep did: the plan, runs found finished, runs run now (and how many of them failed), the
    summary rows (every finished run, this time or before)."""

    plan: SweepPlan
    out_dir: Path
    skipped: int
    ran: int
    failed: int
    rows: list[dict[str, object]]
    figures: list[Path] = field(default_factory=list)

    @property
    def failed_rows(self) -> list[dict[str, object]]:
        return [r for r in self.rows if r["status"] != STATUS_OK]


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM stops the sweep as Ctrl-C does (finished runs kept, summary written)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _progress_bar(total: int, enabled: bool):
    from tqdm import tqdm  # noqa: PLC0415

    bar = tqdm(total=total, unit="run", desc="sweep", file=sys.stderr, disable=not enabled, dynamic_ncols=True)
    bar.set_postfix(failed=0, refresh=False)
    return bar


def run_sweep(
    spec_path: Path | str,
    out_dir: Path | str,
    executor: Executor | None = None,
    save_timeseries: bool = False,
    plot: bool = True,
    progress: bool = True,
    log: Callable[[str], None] = lambda m: print(m, file=sys.stderr, flush=True),
) -> SweepResult:
    """Run a sweep spec into ``out_dir`` (module docstring): validate every run, skip the finished ones, run the
    rest on ``executor`` (default: :func:`make_executor`'s), write each run folder as it arrives, then
    summary.csv (also on Ctrl-C or SIGTERM, which are re-raised as KeyboardInterrupt) and the figures."""
    spec = load_spec(spec_path)
    plan = plan_sweep(spec)  # every configuration validated: nothing is written for a bad spec
    out_dir = prepare_sweep_dir(Path(out_dir), spec, write=False)
    executor = executor or make_executor()
    by_id = {r.run_id: r for r in plan.runs}
    todo: list[PlannedRun] = []
    ran = failed = 0
    bar = None
    prepared = False
    lock: FolderLock | None = None
    with _sigterm_as_interrupt():
        try:
            with executor:  # a cluster that cannot be reached is refused here, before anything is written
                lock = FolderLock(out_dir).acquire()  # one sweep writes a folder at a time
                prepare_sweep_dir(out_dir, spec)
                prepared = True
                todo = [r for r in plan.runs if not _finished_ok(run_dir(out_dir, r.run_id))]
                note = f" ({plan.duplicates} duplicate configurations run once)" if plan.duplicates else ""
                log(
                    f"vsadmit sweep: {len(plan.runs)} runs{note}, {len(plan.runs) - len(todo)} already finished, "
                    f"{len(todo)} to run on {executor.description}"
                )
                tasks = [{"run_id": r.run_id, "config_yaml": r.config_yaml, "save_timeseries": save_timeseries}
                         for r in todo]  # fmt: skip
                bar = _progress_bar(len(todo), progress)
                for task, out in executor.results(tasks):
                    if isinstance(out, BaseException):
                        metrics, timeseries = failure_metrics(out), None
                    else:
                        metrics, timeseries = out["metrics"], out["timeseries"]
                    write_result(out_dir, by_id[task["run_id"]], metrics, timeseries)
                    ran += 1
                    failed += metrics.get("status") != STATUS_OK
                    bar.update(1)
                    bar.set_postfix(failed=failed, refresh=False)
        finally:  # the workers are stopped by now; what finished is in the summary (also on Ctrl-C)
            if bar is not None:
                bar.close()
            if prepared:
                _, rows = write_summary(plan, out_dir)
            if lock is not None:
                lock.release()
    skipped = len(plan.runs) - len(todo)
    result = SweepResult(plan, out_dir, skipped, ran, failed, rows)
    # ``plot``: the figures are drawn by the caller (drake_vsadmit.reports.sweep_figures imports this module, not the
    # reverse); SweepResult.figures stays empty here.
    del plot
    return result


def load_summary(out_dir: Path | str) -> tuple[SweepSpec, list[dict[str, str]]]:
    """A sweep folder's spec and summary.csv rows (as text, the columns of :func:`summary_columns`)."""
    out_dir = Path(out_dir)
    spec_file, summary_file = out_dir / SPEC_FILE, out_dir / SUMMARY_FILE
    for path in (spec_file, summary_file):
        if not path.is_file():
            raise ConfigError(
                f"invalid sweep folder {str(out_dir)!r}: {path.name} not found; allowed: a folder written by "
                "`vsadmit sweep`"
            )
    spec = parse_spec(spec_file.read_text(encoding="utf-8"), f" {str(spec_file)!r}")
    try:
        with summary_file.open(newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except (UnicodeDecodeError, csv.Error) as e:
        what = f"{SUMMARY_FILE} is not a CSV text file ({e})"
        raise ConfigError(f"invalid sweep folder {str(out_dir)!r}: {what}") from None
    return spec, rows
