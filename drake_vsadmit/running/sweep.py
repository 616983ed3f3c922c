"""``vsadmit sweep``: a parameter sweep from a YAML spec, on worker processes or a Dask cluster, resumable.

The spec's format and its plan (every run's configuration, validated before the first run) are in
:mod:`drake_vsadmit.running.sweep_spec`; the workers, the progress bar and the resume rule in
:mod:`drake_vsadmit.running.batch`.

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

import csv
import io
import json
import math
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.config import Config, ConfigError, load_config
from drake_vsadmit.config import schema as yaml_schema
from drake_vsadmit.files.atomic import write_text_atomic
from drake_vsadmit.files.lock import LOCK_FILE, FolderLock
from drake_vsadmit.files.process import sigterm_as_interrupt
from drake_vsadmit.running.batch import Executor, finished_ok, make_executor, run_batch
from drake_vsadmit.running.run_folder import METRICS_FILE, STATUS_FAILED, STATUS_OK, RunRecord, load_metrics, write_run
from drake_vsadmit.running.signals import TIMESERIES_KEYS
from drake_vsadmit.running.sweep_spec import PlannedRun, SweepPlan, SweepSpec, load_spec, parse_spec, plan_sweep

#: Files and folders of a sweep folder.
SPEC_FILE = "spec.yaml"
SUMMARY_FILE = "summary.csv"
RUNS_DIR = "runs"
FIGURES_DIR = "figures"
#: Columns of summary.csv around the swept fields and the metrics (METRICS, in its order, wall_time_s last).
ID_COLUMNS = ("run_id", "controller", "seed")
STATUS_COLUMNS = ("status", "error", "wall_time_s")
#: ``failure["system"]`` of a run that raised in the sweep's own machinery (not in a block of the diagram).
SWEEP_SYSTEM = "sweep"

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


def run_sweep(
    spec_path: Path | str,
    out_dir: Path | str,
    executor: Executor | None = None,
    save_timeseries: bool = False,
    progress: bool = True,
    log: Callable[[str], None] = lambda m: print(m, file=sys.stderr, flush=True),
) -> SweepResult:
    """Run a sweep spec into ``out_dir`` (module docstring): validate every run, skip the finished ones
    (:func:`~drake_vsadmit.running.batch.finished_ok`), run the rest on ``executor`` (default:
    :func:`~drake_vsadmit.running.batch.make_executor`'s), write each run folder as it arrives, then summary.csv
    (also on Ctrl-C or SIGTERM, which are re-raised; SIGTERM as :class:`~drake_vsadmit.files.process.Terminated`).
    The figures are the caller's (:mod:`drake_vsadmit.reports.sweep_figures`)."""
    spec = load_spec(spec_path)
    plan = plan_sweep(spec)  # every configuration validated: nothing is written for a bad spec
    out_dir = prepare_sweep_dir(Path(out_dir), spec, write=False)
    executor = executor or make_executor()
    by_id = {r.run_id: r for r in plan.runs}
    todo: list[PlannedRun] = []
    counts = {"ran": 0, "failed": 0}
    prepared = False
    lock: FolderLock | None = None

    def on_result(task: dict, out: object) -> tuple[bool, None]:
        if isinstance(out, BaseException):
            metrics, timeseries = failure_metrics(out), None
        else:
            metrics, timeseries = out["metrics"], out["timeseries"]
        write_result(out_dir, by_id[task["run_id"]], metrics, timeseries)
        failed = metrics.get("status") != STATUS_OK
        counts["ran"] += 1
        counts["failed"] += failed
        return failed, None

    with sigterm_as_interrupt():
        try:
            with executor:  # a cluster that cannot be reached is refused here, before anything is written
                lock = FolderLock(out_dir).acquire()  # one sweep writes a folder at a time
                prepare_sweep_dir(out_dir, spec)
                prepared = True
                todo = [r for r in plan.runs if not finished_ok(run_dir(out_dir, r.run_id), r.config_yaml)]
                note = f" ({plan.duplicates} duplicate configurations run once)" if plan.duplicates else ""
                log(
                    f"vsadmit sweep: {len(plan.runs)} runs{note}, {len(plan.runs) - len(todo)} already finished, "
                    f"{len(todo)} to run on {executor.description}"
                )
                tasks = [{"run_id": r.run_id, "config_yaml": r.config_yaml, "save_timeseries": save_timeseries}
                         for r in todo]  # fmt: skip
                run_batch(tasks, run_task, executor, on_result, bar=progress)
        finally:  # the workers are stopped by now; what finished is in the summary (also on Ctrl-C)
            if prepared:
                _, rows = write_summary(plan, out_dir)
            if lock is not None:
                lock.release()
    return SweepResult(plan, out_dir, len(plan.runs) - len(todo), counts["ran"], counts["failed"], rows)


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
