"""The on-disk format of ONE run, and the one function that simulates a configuration and saves it.

A run folder holds:

- ``config.yaml``: the resolved configuration (loadable with ``vsadmit run --case FILE``);
- ``metrics.json``: the metrics of :func:`drake_vsadmit.metrics.compute_metrics` (names, labels and units in
  :data:`drake_vsadmit.metrics.METRICS`) and the run statistics (wall and simulated time, integrator, steps),
  non-finite values as ``null``;
- ``timeseries.npz``: the logged signals, keys, units and sample instants in :mod:`drake_vsadmit.signals`
  (only when asked for: a batch saves the time series of its representative runs);
- ``stability.json``: the stability check of LTASMC runs (:mod:`drake_vsadmit.stability`), where made;
- PNG figures (:mod:`drake_vsadmit.plots`) and ``replay.html`` (:mod:`drake_vsadmit.replay`), where made.

Every file is written atomically (:mod:`drake_vsadmit.fileio`).  Writing, loading, replay, the batch runner
and the report all go through this module.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_vsadmit.config import Config, dump_config, load_config
from drake_vsadmit.fileio import savez_atomic, write_json_atomic, write_text_atomic
from drake_vsadmit.signals import TIMESERIES_KEYS

CONFIG_FILE = "config.yaml"
METRICS_FILE = "metrics.json"
TIMESERIES_FILE = "timeseries.npz"
STABILITY_FILE = "stability.json"
REPLAY_FILE = "replay.html"


@dataclass
class RunRecord:
    """What one run produced: its configuration, metrics (with run statistics) and time series."""

    config: Config
    metrics: dict[str, object]
    timeseries: dict[str, np.ndarray]


def write_run(
    out_dir: Path,
    config: Config,
    metrics: dict[str, object],
    timeseries: dict[str, np.ndarray] | None = None,
    stability: dict | None = None,
) -> Path:
    """Write a run folder: config.yaml, metrics.json, and timeseries.npz / stability.json when given."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out_dir / CONFIG_FILE, dump_config(config))
    if timeseries is not None:
        savez_atomic(out_dir / TIMESERIES_FILE, {k: timeseries[k] for k in TIMESERIES_KEYS})
    if stability is not None:
        write_json_atomic(out_dir / STABILITY_FILE, stability)
    # metrics.json last: a folder with metrics.json has the other files of its run.
    write_json_atomic(out_dir / METRICS_FILE, metrics)
    return out_dir


def write_stability(out_dir: Path, report: dict) -> Path:
    """stability.json of a run folder (drake_vsadmit.stability's report, made JSON-safe)."""
    return write_json_atomic(Path(out_dir) / STABILITY_FILE, report)


def load_config_of(run_dir: Path) -> Config:
    """The resolved configuration saved in a run folder."""
    return load_config(_require(Path(run_dir), CONFIG_FILE))


def load_metrics(run_dir: Path) -> dict[str, object]:
    """metrics.json of a run folder, ``null`` values back as NaN."""
    data = json.loads(_require(Path(run_dir), METRICS_FILE).read_text())
    return {k: (math.nan if v is None else v) for k, v in data.items()}


def load_timeseries(run_dir: Path) -> dict[str, np.ndarray]:
    """timeseries.npz of a run folder as a dict of arrays (keys as drake_vsadmit.signals lists them)."""
    with np.load(_require(Path(run_dir), TIMESERIES_FILE)) as data:
        return {k: data[k] for k in data.files}


def _require(run_dir: Path, name: str) -> Path:
    path = run_dir / name
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: is {run_dir} a run folder written by `vsadmit run`?")
    return path


def run_case(config: Config, out_dir: Path | None = None, plot: bool = True, tag: str = "") -> RunRecord:
    """Simulate ``config`` and, into ``out_dir`` (unless None), write its run folder and figures."""
    from drake_vsadmit.metrics import compute_metrics  # noqa: PLC0415 (pydrake only when running)
    from drake_vsadmit.simulate import run_simulation  # noqa: PLC0415

    result = run_simulation(config)
    ts = result.timeseries
    metrics: dict[str, object] = dict(compute_metrics(ts, config))
    metrics.update(result.run_statistics())
    metrics.update(case=config.case, controller=config.controller, seed=config.seed, rho=config.admittance.rho)
    if out_dir is not None:
        write_run(Path(out_dir), config, metrics, ts)
        if plot:
            from drake_vsadmit.plots import write_case_figures  # noqa: PLC0415

            write_case_figures(ts, config, Path(out_dir), tag=tag)
    return RunRecord(config=config, metrics=metrics, timeseries=ts)
