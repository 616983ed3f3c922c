"""The on-disk format of ONE run, and the one function that simulates a configuration and saves it.

A run folder holds:

- ``config.yaml``: the resolved configuration (loadable with ``vsadmit run --case FILE``);
- ``metrics.json``: ``status`` ("ok" or "failed", with ``failure``: reason, time, block), the health
  monitor's ``warnings``, the metrics of :func:`drake_vsadmit.analysis.metrics.compute_metrics` (names, labels and units
  in :data:`drake_vsadmit.analysis.metrics.METRICS`; ``not_covered`` says why a metric is null) and the run statistics
  (wall and simulated time, integrator, steps), non-finite values as ``null``;
- ``timeseries.npz``: the logged signals, keys, units and sample instants in :mod:`drake_vsadmit.running.signals`
  (only when asked for: a batch saves the time series of its representative runs);
- ``stability.json``: the stability check of LTASMC runs (:mod:`drake_vsadmit.analysis.stability`), where made;
- PNG figures (:mod:`drake_vsadmit.analysis.plots`) and ``replay.html`` (:mod:`drake_vsadmit.reports.replay`),
  where made.

Every file is written atomically (:mod:`drake_vsadmit.files.atomic`).  Writing, loading, replay, the batch runner
and the report all go through this module.
"""

from __future__ import annotations

import json
import math
import signal
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_vsadmit.config import Config, ConfigError, dump_config, load_config
from drake_vsadmit.files.atomic import savez_atomic, write_json_atomic, write_text_atomic
from drake_vsadmit.files.code_version import code_fingerprint
from drake_vsadmit.files.lock import LOCK_FILE
from drake_vsadmit.files.process import Terminated, interrupt_received
from drake_vsadmit.running.signals import TIMESERIES_KEYS

CONFIG_FILE = "config.yaml"
METRICS_FILE = "metrics.json"
TIMESERIES_FILE = "timeseries.npz"
STABILITY_FILE = "stability.json"
REPLAY_FILE = "replay.html"
#: The rendered camera's frames with detected (rings) and desired (squares) features, ``--camera-video``.
CAMERA_VIDEO_FILE = "camera.gif"


@dataclass
class RunRecord:
    """What one run produced: its configuration, metrics (with run statistics and status) and time series."""

    config: Config
    metrics: dict[str, object]
    timeseries: dict[str, np.ndarray]

    @property
    def ok(self) -> bool:
        return self.metrics.get("status") == STATUS_OK

    @property
    def failure_message(self) -> str:
        """One line: why the run failed (empty for a run that completed)."""
        if self.ok:
            return ""
        f = self.metrics.get("failure") or {}
        t = f.get("time_s")
        when = f" at t = {t:.4f} s" if isinstance(t, (int, float)) else ""
        return f"{f.get('system', 'run')}{when}: {f.get('reason', 'failed')}"


#: ``metrics.json["status"]``: the run reached its end (and, with ``--strict``, raised no warning) or not.
STATUS_OK = "ok"
STATUS_FAILED = "failed"
#: ``failure["system"]`` of a run whose diagram could not be built (nothing was simulated).
BUILD_SYSTEM = "build"
#: Our own mark on every run folder (written first): what ``--overwrite`` needs to see before it removes anything.
RUN_MARKER_FILE = ".vsadmit-run"
RUN_MARKER = {"format": "drake_vsadmit run folder", "version": 1}
#: The marker's key for the fingerprint of the code that wrote the folder (drake_vsadmit.files.code_version).
CODE_KEY = "code"
#: Figures of drake_vsadmit.analysis.plots.write_case_figures.
FIGURE_FILES = (
    "fig4_image_errors_torques.png", "fig5_force.png", "image_plane.png", "position_errors.png",
    "joint_torques.png", "force.png", "adaptive_gains.png", "auxiliary_state.png",
)  # fmt: skip
#: Every file a run folder of ours may hold: all that ``--overwrite`` removes (anything else in it is kept).
RUN_FOLDER_FILES = (
    RUN_MARKER_FILE, CONFIG_FILE, METRICS_FILE, TIMESERIES_FILE, STABILITY_FILE, REPLAY_FILE, CAMERA_VIDEO_FILE,
    *FIGURE_FILES,
)  # fmt: skip
#: Hidden files of ours that do not make a folder non-empty (the folder lock).
_IGNORED_FILES = (LOCK_FILE,)


def written_by_this_code(folder: Path) -> bool:
    """Whether the folder's marker names the code running now (a folder of other code, or of no marker, does
    not: its numbers may differ from what this code computes)."""
    try:
        marker = json.loads((Path(folder) / RUN_MARKER_FILE).read_text())
    except (OSError, ValueError):
        return False
    return isinstance(marker, dict) and marker.get(CODE_KEY) == code_fingerprint()


def is_run_folder(folder: Path) -> bool:
    """Whether ``folder`` is a run folder of ours: it holds our marker file, or (a folder written before the
    marker existed) both config.yaml and a metrics.json whose ``status`` is ours."""
    folder = Path(folder)
    if (folder / RUN_MARKER_FILE).is_file():
        return True
    try:
        status = json.loads((folder / METRICS_FILE).read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        return False
    return status in (STATUS_OK, STATUS_FAILED) and (folder / CONFIG_FILE).is_file()


def _contents(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if p.name not in _IGNORED_FILES] if folder.is_dir() else []


def check_out_dir(out_dir: Path, overwrite: bool = False) -> Path:
    """Check an output folder before anything is simulated, touching nothing: a new path, an empty folder, or
    (with ``overwrite``) a run folder of ours (:func:`is_run_folder`); raise ConfigError naming it otherwise."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(f"invalid --out {str(out_dir)!r}: it is a file; allowed: a folder (new or empty)")
    if _contents(out_dir):
        if not overwrite:
            raise ConfigError(
                f"invalid --out {str(out_dir)!r}: the folder is not empty; allowed: a new or empty folder, or "
                "--overwrite to replace the run in it"
            )
        if not is_run_folder(out_dir):
            raise ConfigError(
                f"invalid --out {str(out_dir)!r}: --overwrite clears only a run folder (one written by vsadmit, "
                f"with its {RUN_MARKER_FILE}), and this one is not"
            )
    return out_dir


def check_writable(out_dir: Path, flag: str = "--out") -> Path:
    """Create ``out_dir`` if needed and prove that a file can be written in it; ConfigError naming it if not."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out_dir, prefix=".write-test.", delete=True)
        probe.close()
    except OSError as e:
        raise ConfigError(f"invalid {flag} {str(out_dir)!r}: cannot write there ({e.strerror})") from None
    return out_dir


def clear_run_folder(out_dir: Path) -> None:
    """Remove what a run folder of ours holds (RUN_FOLDER_FILES and our temporary files); keep the rest."""
    for child in _contents(Path(out_dir)):
        ours = child.name in RUN_FOLDER_FILES or (child.name.startswith(".") and child.name.endswith(".tmp"))
        if ours and (child.is_file() or child.is_symlink()):
            child.unlink()


def prepare_out_dir(out_dir: Path, overwrite: bool = False) -> Path:
    """:func:`check_out_dir` then :func:`check_writable`; with ``overwrite``, the run in it is removed only later,
    when the new run starts (:func:`run_case`)."""
    return check_writable(check_out_dir(out_dir, overwrite))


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
    # The marker first: a folder with any file of a run in it is recognisably ours.
    write_json_atomic(out_dir / RUN_MARKER_FILE, {**RUN_MARKER, CODE_KEY: code_fingerprint()})
    write_text_atomic(out_dir / CONFIG_FILE, dump_config(config))
    if timeseries is not None:
        savez_atomic(out_dir / TIMESERIES_FILE, {k: timeseries[k] for k in TIMESERIES_KEYS})
    if stability is not None:
        write_json_atomic(out_dir / STABILITY_FILE, stability)
    # metrics.json last: a folder with metrics.json has the other files of its run.
    write_json_atomic(out_dir / METRICS_FILE, metrics)
    return out_dir


def write_stability(out_dir: Path, report: dict) -> Path:
    """stability.json of a run folder (drake_vsadmit.analysis.stability's report, made JSON-safe)."""
    return write_json_atomic(Path(out_dir) / STABILITY_FILE, report)


def load_config_of(run_dir: Path) -> Config:
    """The resolved configuration saved in a run folder."""
    return load_config(_require(Path(run_dir), CONFIG_FILE))


def load_metrics(run_dir: Path) -> dict[str, object]:
    """metrics.json of a run folder, ``null`` values back as NaN."""
    path = _require(Path(run_dir), METRICS_FILE)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise ConfigError(f"invalid run folder {str(run_dir)!r}: {METRICS_FILE} is corrupt ({e})") from None
    return {k: (math.nan if v is None else v) for k, v in data.items()}


def load_timeseries(run_dir: Path) -> dict[str, np.ndarray]:
    """timeseries.npz of a run folder as a dict of arrays (keys as drake_vsadmit.running.signals lists them)."""
    path = _require(Path(run_dir), TIMESERIES_FILE)
    try:
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        what = f"{TIMESERIES_FILE} is truncated or corrupt ({e})"
        raise ConfigError(f"invalid run folder {str(run_dir)!r}: {what}") from None


def _require(run_dir: Path, name: str) -> Path:
    path = run_dir / name
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: is {run_dir} a run folder written by `vsadmit run`?")
    return path


def _unfinished(
    config: Config, out_dir: Path | None, error: BaseException, warnings: list[dict], built: bool
) -> RunRecord:
    """The record of a run stopped outside its simulation (its diagram could not be built, Ctrl-C while building),
    written to ``out_dir`` unless a run of ours is there."""
    reason = (str(error).strip().splitlines() or [type(error).__name__])[0]
    if isinstance(error, KeyboardInterrupt):  # str() is "SIGTERM" for files.process.Terminated, "" for Ctrl-C
        reason, system = f"interrupted ({str(error) or 'Ctrl-C'}) before the simulation started", "user"
    else:
        system = "simulator" if built else BUILD_SYSTEM
    metrics: dict[str, object] = {
        "status": STATUS_FAILED,
        "failure": {"reason": reason, "time_s": 0.0, "system": system, "kind": type(error).__name__},
        "case": config.case, "controller": config.controller, "seed": config.seed, "rho": config.admittance.rho,
        "warnings": warnings,
    }  # fmt: skip
    if out_dir is not None and not is_run_folder(out_dir):
        write_run(out_dir, config, metrics)
    return RunRecord(config=config, metrics=metrics, timeseries={})


def run_case(
    config: Config,
    out_dir: Path | None = None,
    plot: bool = True,
    tag: str = "",
    strict: bool = False,
    overwrite: bool = False,
    meshcat: object | None = None,
    camera_video: bool = False,
) -> RunRecord:
    """Simulate ``config`` and, into ``out_dir`` (unless None), write its run folder and figures.

    The folder is checked before simulating (:func:`prepare_out_dir`); with ``overwrite``, the run in it is
    removed (:func:`clear_run_folder`) only once the new diagram is built.  A diagram that cannot be built is a
    failed run (``failure["system"]`` "build"), written only where it replaces no run.  A run that stops early (an
    error in a block, a feature leaving the image, Ctrl-C or SIGTERM) still writes its time series up to that
    moment and a metrics.json with ``"status": "failed"`` and the reason, time and block; a completed run whose health
    monitor (:mod:`drake_vsadmit.analysis.health`) warns is ``"ok"`` with its ``"warnings"``, or ``"failed"`` with
    ``strict``.  Ctrl-C is re-raised after the folder is written.  ``meshcat``: a ``pydrake.geometry.Meshcat``
    to show the run in live; ``camera_video``: write the rendered camera's frames to CAMERA_VIDEO_FILE.
    """
    if out_dir is not None:
        out_dir = prepare_out_dir(Path(out_dir), overwrite=overwrite)
    started = []

    def start() -> None:  # the new run is built: only now may the old one go
        if out_dir is not None and overwrite:
            clear_run_folder(out_dir)
        started.append(True)

    warnings = []
    try:
        from drake_vsadmit.analysis import health  # noqa: PLC0415 (pydrake only when running)
        from drake_vsadmit.analysis.metrics import compute_metrics  # noqa: PLC0415
        from drake_vsadmit.running.simulate import run_simulation  # noqa: PLC0415
        from drake_vsadmit.station.renderer_probe import RendererUnavailableError  # noqa: PLC0415

        warnings = health.before_run(config, config.simulation.duration_s)
        try:
            result = run_simulation(config, meshcat=meshcat, camera_video=camera_video, on_start=start)
        except RendererUnavailableError as e:  # the machine, not the run: bad environment
            raise ConfigError(str(e)) from None
    except ConfigError:
        raise
    except (Exception, KeyboardInterrupt) as e:  # not built (or not collected): an earlier run left as it was
        if not isinstance(e, KeyboardInterrupt) and interrupt_received() is not None:
            # The error of a signal cut in (an import it stopped: "ImportError: initialization failed"): the
            # interruption, not a failure of the run.
            e = Terminated() if interrupt_received() == signal.SIGTERM else KeyboardInterrupt()
        record = _unfinished(config, out_dir, e, [w.to_dict() for w in warnings], built=bool(started))
        if isinstance(e, KeyboardInterrupt):
            raise
        return record
    ts = result.timeseries
    metrics: dict[str, object] = {"status": STATUS_OK}
    if len(ts["t"]):
        metrics.update(compute_metrics(ts, config))
        warnings += health.after_run(ts, config, result.effort_limits_Nm)
    metrics.update(result.run_statistics())
    metrics.update(case=config.case, controller=config.controller, seed=config.seed, rho=config.admittance.rho)
    metrics["warnings"] = [w.to_dict() for w in warnings]
    if result.failure is not None:
        f = result.failure
        metrics["status"] = STATUS_FAILED
        metrics["failure"] = {"reason": f.reason, "time_s": f.time_s, "system": f.system, "kind": f.kind}
    elif strict and warnings:
        metrics["status"] = STATUS_FAILED
        w = warnings[0]
        metrics["failure"] = {
            "reason": f"--strict: {w.message}",
            "time_s": result.sim_time_s,
            "system": "health monitor",
            "kind": w.code,
        }
    record = RunRecord(config=config, metrics=metrics, timeseries=ts)
    if out_dir is not None:
        write_run(out_dir, config, metrics, ts)
        if result.camera_frames is not None and result.camera_frames.num_frames:
            result.camera_frames.write(out_dir / CAMERA_VIDEO_FILE)
        if plot and record.ok:
            from drake_vsadmit.analysis.plots import write_case_figures  # noqa: PLC0415

            write_case_figures(ts, config, out_dir, tag=tag)
    if result.failure is not None and result.failure.interrupted:
        raise Terminated if "SIGTERM" in result.failure.reason else KeyboardInterrupt
    return record
