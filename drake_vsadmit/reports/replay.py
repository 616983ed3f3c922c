"""Replay a saved run as a self-contained Meshcat HTML page.

Usage::

    vsadmit replay DIR --html FILE          # DIR is a run folder written by ``vsadmit run --out DIR``

or from Python::

    from drake_vsadmit.reports.replay import write_replay
    write_replay(Path("results/mine"), Path("mine.html"), fps=30)

The run folder must hold ``config.yaml`` (the resolved configuration) and ``timeseries.npz`` (keys ``t``,
``q``, ``p_tool``, ``p_d``, ``X_WC``, ``Z``, ...; see :mod:`drake_vsadmit.running.run_folder` and
:mod:`drake_vsadmit.running.signals`).
Nothing is simulated: a visualization-only diagram (the plant and scene graph of
:func:`drake_vsadmit.model.robot.add_robot_and_surface` and a ``MeshcatVisualizer``, illustration role) is posed at
the logged joint positions, subsampled to ``fps`` frames per second, and recorded into a Meshcat animation.
Drawn on top of the arm and the surface patch:

- ``replay/features/A1`` ... ``A4``: the four world point features (``camera.features_W_m``), small spheres;
- ``replay/desired_path``: p_d(t) over the whole run (green polyline);
- ``replay/tool_path``: the tool tip p_tool(t) actually followed (red polyline);
- ``replay/tool_marker``: a small sphere on the tool tip, animated;
- ``replay/frustum``: the eye-in-hand camera's viewing pyramid (apex at the optical centre, base = the four
  image corners back-projected at the run's median feature depth), animated with X_WC.

The page (``Meshcat.StaticHtml``) inlines Meshcat's JavaScript and the whole scene, so it opens from disk
without a server or network.  The only remote address inside the inlined bundle, the three.js WebXR
controller-model CDN (fetched only when a VR controller connects), is blanked out (``CDN_URLS``).
"""

from __future__ import annotations

import gc
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from drake_vsadmit.config import ConfigError
from drake_vsadmit.geometry.camera import frustum_segments
from drake_vsadmit.model.robot import add_robot_and_surface
from drake_vsadmit.running.run_folder import (
    METRICS_FILE,
    TIMESERIES_FILE,
    RunRecord,
    load_config_of,
    load_metrics,
    load_timeseries,
)

__all__ = ["frame_indices", "frustum_segments", "recording_times", "write_replay"]

#: Meshcat scene-tree prefix of everything this module draws besides the plant's geometry.
PREFIX = "replay"
#: Remote addresses in Drake's inlined Meshcat bundle that would be fetched at run time; blanked out.
CDN_URLS = ("https://cdn.jsdelivr.net/npm/@webxr-input-profiles/assets@1.0/dist/profiles",)
#: At most this many vertices per drawn path (the 1 kHz logs are decimated).
MAX_PATH_POINTS = 4000


def frame_indices(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices into the logged times ``t`` nearest to a ``fps`` grid from t[0] to t[-1] (the last sample
    always included), and the grid times themselves."""
    t = np.asarray(t, dtype=float)
    n_frames = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    times = t[0] + np.arange(n_frames) / fps
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    left = np.clip(idx - 1, 0, len(t) - 1)
    idx = np.where(np.abs(t[left] - times) <= np.abs(t[idx] - times), left, idx)
    if idx[-1] != len(t) - 1:
        idx = np.append(idx, len(t) - 1)
        times = np.append(times, t[-1])
    return idx, times


def recording_times(n_frames: int, fps: float) -> np.ndarray:
    """Times in the recording of frames 0 .. n_frames - 1.  Meshcat's animation maps a time to the frame
    floor(time * fps), so k / fps would land in frame k - 1 for some k (rounding); nudge each time into its
    frame."""
    return (np.arange(n_frames) + 1e-6) / fps


def _decimate(points: np.ndarray, max_points: int = MAX_PATH_POINTS) -> np.ndarray:
    """(N, 3) -> (3, M) with M <= max_points, first and last point kept, non-finite rows dropped."""
    points = np.asarray(points, dtype=float)
    points = points[np.all(np.isfinite(points), axis=1)]
    step = max(1, int(np.ceil(len(points) / max_points)))
    kept = points[::step]
    if len(points) and not np.array_equal(kept[-1], points[-1]):
        kept = np.vstack((kept, points[-1]))
    return np.ascontiguousarray(kept.T)


def _strip_network_urls(html: str) -> str:
    for url in CDN_URLS:
        html = html.replace(url, "")
    return html


def _default_camera(meshcat: Meshcat, config, p_tool: np.ndarray) -> None:
    """An oblique view from the front-left, looking at the middle of surface patch and arm."""
    top = np.asarray(config.surface.top_center_W_m, dtype=float)
    finite = p_tool[np.all(np.isfinite(p_tool), axis=1)]
    tip = finite.mean(axis=0) if len(finite) else top
    target = np.array([0.5 * (top[0] + tip[0]), 0.5 * (top[1] + tip[1]), 0.5 * (top[2] + tip[2])])
    meshcat.SetCameraPose(target + np.array([0.45, -0.6, 0.4]), target)


def _record(config, ts: dict[str, np.ndarray], meshcat: Meshcat, fps: float) -> str:
    """Draw the scene into ``meshcat``, record the run and return the page (network URLs blanked)."""
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, config)
    MeshcatVisualizer.AddToBuilder(
        builder,
        robot.scene_graph,
        meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix="visualizer", delete_on_initialization_event=False),
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = robot.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)

    # Static objects.
    for i, p in enumerate(config.camera.features_W_m):
        path = f"{PREFIX}/features/A{i + 1}"
        meshcat.SetObject(path, Sphere(0.008), Rgba(0.95, 0.8, 0.1, 1.0))
        meshcat.SetTransform(path, RigidTransform(np.asarray(p, dtype=float)))
    meshcat.SetLine(f"{PREFIX}/desired_path", _decimate(ts["p_d"]), 3.0, Rgba(0.1, 0.75, 0.2, 1.0))
    meshcat.SetLine(f"{PREFIX}/tool_path", _decimate(ts["p_tool"]), 2.0, Rgba(0.85, 0.1, 0.1, 1.0))
    Z = ts.get("Z")
    depth = float(np.nanmedian(Z)) if Z is not None and np.any(np.isfinite(Z)) else 0.3
    cam = config.camera
    start, end = frustum_segments(cam.focal_length_px, cam.principal_point_px, cam.image_size_px, depth)
    meshcat.SetLineSegments(f"{PREFIX}/frustum/pyramid", start, end, 2.0, Rgba(0.2, 0.2, 0.9, 1.0))
    meshcat.SetObject(f"{PREFIX}/tool_marker", Sphere(0.006), Rgba(0.85, 0.1, 0.1, 1.0))
    _default_camera(meshcat, config, ts["p_tool"])

    idx, times = frame_indices(ts["t"], fps)
    q, X_WC, p_tool = ts["q"], ts["X_WC"], ts["p_tool"]

    def pose(i: int, t: float, time_in_recording: float | None) -> None:
        context.SetTime(t)
        plant.SetPositions(plant_context, robot.arm, q[i])
        diagram.ForcedPublish(context)
        kwargs = {} if time_in_recording is None else {"time_in_recording": time_in_recording}
        meshcat.SetTransform(f"{PREFIX}/frustum", RigidTransform(X_WC[i]), **kwargs)
        meshcat.SetTransform(f"{PREFIX}/tool_marker", RigidTransform(p_tool[i]), **kwargs)

    # The initial pose, for the scene as loaded (before the animation plays).
    pose(int(idx[0]), float(times[0]), None)
    meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=False)
    # The visualizer records at the context time, so the context time is the time in the recording (which
    # starts at 0 even if the log does not).
    rec_times = recording_times(len(times), fps)
    for i, t in zip(idx, rec_times, strict=True):
        pose(int(i), float(t), float(t))
    meshcat.StopRecording()
    meshcat.PublishRecording()
    return _strip_network_urls(meshcat.StaticHtml())


def write_replay(run_dir: Path, html_path: Path, fps: float = 30.0, meshcat: Meshcat | None = None) -> Path:
    """Write a self-contained HTML page replaying the run saved in ``run_dir`` to ``html_path``; return it.

    ``fps``: frames per second of the animation (the logs are subsampled to it).  ``meshcat``: an existing
    Meshcat to draw into (its scene is what gets saved, so pass a fresh one); by default a private one is
    created on localhost and closed at the end.
    """
    run_dir, html_path = Path(run_dir), Path(html_path)
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    config = load_config_of(run_dir)
    if not (run_dir / TIMESERIES_FILE).is_file() and (run_dir / METRICS_FILE).is_file():
        why = RunRecord(config, load_metrics(run_dir), {}).failure_message or f"no {TIMESERIES_FILE} was saved"
        raise ConfigError(f"invalid run folder {str(run_dir)!r}: nothing to replay, it logged no signal ({why})")
    ts = load_timeseries(run_dir)
    missing = [k for k in ("t", "q", "p_tool", "p_d", "X_WC") if k not in ts]
    if missing:
        raise KeyError(f"{run_dir / TIMESERIES_FILE} lacks {missing}")
    if len(ts["t"]) > 1:
        log_rate = (len(ts["t"]) - 1) / float(ts["t"][-1] - ts["t"][0])  # frames beyond the log repeat its rows
        if fps > log_rate * (1 + 1e-9):
            raise ConfigError(f"invalid --fps {fps:g}: allowed: at most the log's rate, {log_rate:.6g} rows per second")
    if len(ts["t"]) == 0:
        why = RunRecord(config, load_metrics(run_dir), {}).failure_message if (run_dir / METRICS_FILE).is_file() else ""
        raise ConfigError(f"invalid run folder {str(run_dir)!r}: nothing to replay, it logged no row ({why})")

    own_meshcat = meshcat is None
    if own_meshcat:
        # Loopback only (Drake's default host "*" listens on every interface).
        meshcat = Meshcat(MeshcatParams(host="localhost"))
    try:
        html = _record(config, ts, meshcat, fps)
    finally:
        if own_meshcat:
            # The diagram built in _record and the Meshcat reference each other through pybind11 keep-alives;
            # collect them now so that the server thread and its port are released.
            del meshcat
            gc.collect()
    html_path.parent.mkdir(parents=True, exist_ok=True)
    html_path.write_text(html, encoding="utf-8")
    return html_path
