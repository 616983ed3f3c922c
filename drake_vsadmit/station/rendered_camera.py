"""A rendered eye-in-hand camera: marker spheres, a VTK renderer, an RgbdSensor and a FeatureDetector.

:func:`AddRenderedFeatureCamera` (Drake's AddToBuilder style) adds to a builder holding a finalized
MultibodyPlant and its SceneGraph:

- a ``RenderEngineVtk`` (``RenderEngineVtkParams(backend="EGL")``: headless, no X display);
- one sphere per feature point p_WA, anchored to the world, with a perception role (for the camera) and an
  illustration role (for Meshcat) but no proximity role (the arm cannot touch them), each in its own
  colour (:class:`RenderedCameraParams`);
- the perception role of the plant's geometry named "surface_visual" removed: the camera sees through
  the surface patch as the analytic sensor does (the markers lie 0.1 m under the plane).  The arm and the
  tool keep theirs, so they can occlude a marker, which the detector then reports;
- an ``RgbdSensor`` fixed to the camera frame's body at the camera frame's pose, whose ``CameraInfo`` is
  built from our intrinsics.  Pixel convention: RenderEngineVtk puts pixel (i, j)'s centre at
  (j + 0.5, i + 0.5) in CameraInfo's (u, v), the convention of drake_vsadmit.geometry.camera, so
  (c_x, c_y) pass unchanged (measured: tests/test_rendered_camera.py renders a sphere on the optical axis);
- a :class:`~drake_vsadmit.systems.feature_detector.FeatureDetector`, connected to the sensor and to the
  plant's body poses.

Before anything is added, :func:`check_renderer` makes sure the renderer works on this machine: a render
engine that cannot load its system libraries either raises or, worse, segfaults the process, so a tiny
render runs in a subprocess first (once per process and backend), and a failure becomes one clear line
naming the missing library and its Debian package (:class:`RendererUnavailableError`).

System libraries (Debian 12 / Ubuntu; the drake wheel bundles none of them): headless EGL rendering needs
``libegl1`` (glvnd's libEGL.so.1; it pulls in ``libegl-mesa0``, Mesa's EGL vendor, and libgbm1,
libglapi-mesa, the xcb libraries) and ``libgl1-mesa-dri`` (the swrast/llvmpipe driver swrast_dri.so and
libLLVM): ``apt-get install libegl1 libgl1-mesa-dri``, besides what ``import pydrake`` itself needs
(``libglib2.0-0``).  Neither libGL.so.1 (GLX) nor libX11 is needed for EGL.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    GeometryId,
    GeometryInstance,
    IllustrationProperties,
    MakeRenderEngineVtk,
    PerceptionProperties,
    RenderCameraCore,
    RenderEngineVtkParams,
    RenderLabel,
    Rgba,
    Role,
    SceneGraph,
    SourceId,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from drake_vsadmit.geometry.camera import PinholeIntrinsics
from drake_vsadmit.geometry.markers import SegmentationThresholds
from drake_vsadmit.systems.feature_detector import DEPTH_SOURCES, FeatureDetector

#: The label image shows marker A_k as RenderLabel(MARKER_LABEL_BASE + k) (the plant labels its geometry
#: with body indices, so small labels are taken).
MARKER_LABEL_BASE = 1000

#: Marker colours A1..A4: red, green, blue, magenta (hues 0, 120, 240, 300 deg; the arm's orange is 28 deg).
DEFAULT_MARKER_COLORS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 1.0))


@dataclass(frozen=True)
class RenderedCameraParams:
    """Parameters of :func:`AddRenderedFeatureCamera`."""

    #: Camera sampling period [s] (the detector's periodic update; one render per sample).
    period_s: float = 1.0 / 30.0
    #: Radius of the marker spheres [m]: 10 mm is about 17 px at the paper's 0.6 m, 1024² and f = 1000 px.
    marker_radius_m: float = 0.01
    #: One RGB colour (0..1) per marker, A1..AN; they must differ in hue by more than 2 hue tolerances.
    marker_colors_rgb: tuple[tuple[float, float, float], ...] = DEFAULT_MARKER_COLORS
    #: Colour test and component rules of the detector.
    thresholds: SegmentationThresholds = field(default_factory=SegmentationThresholds)
    #: "depth_image": Z from the rendered depth image; "kinematics": Z from the camera pose (as the
    #: analytic sensor) and no depth image is rendered.
    depth_source: str = "depth_image"
    #: Remove the sphere's perspective bias from the centroids (markers.correct_sphere_bias).
    correct_sphere_bias: bool = True
    #: Names of SceneGraph geometries whose perception role is removed (the camera sees through them).
    hide_from_camera: tuple[str, ...] = ("surface_visual",)
    #: Name of the systems, of the SceneGraph source of the markers and the prefix of their names.
    name: str = "feature_camera"
    #: Renderer name in SceneGraph (added if absent; an existing one of that name is reused).
    renderer_name: str = "feature_camera_vtk"
    #: RenderEngineVtkParams.backend: "EGL" (headless) or "GLX" (needs an X display).
    backend: str = "EGL"
    #: Near and far clipping planes [m] and the depth camera's valid range [m] (0 closer, +inf farther).
    clipping_m: tuple[float, float] = (0.01, 10.0)
    depth_range_m: tuple[float, float] = (0.02, 5.0)
    #: Probe the renderer in a subprocess before building (see check_renderer).
    check_renderer: bool = True

    def validate(self, num_markers: int) -> None:
        if not self.period_s > 0:
            raise ValueError(f"RenderedCameraParams.period_s must be > 0, got {self.period_s}")
        if not self.marker_radius_m > 0:
            raise ValueError(f"RenderedCameraParams.marker_radius_m must be > 0, got {self.marker_radius_m}")
        if len(self.marker_colors_rgb) != num_markers:
            raise ValueError(
                f"RenderedCameraParams.marker_colors_rgb has {len(self.marker_colors_rgb)} colours for "
                f"{num_markers} markers"
            )
        if self.depth_source not in DEPTH_SOURCES:
            raise ValueError(
                f"RenderedCameraParams.depth_source must be one of {DEPTH_SOURCES}, got {self.depth_source!r}"
            )
        near, far = self.clipping_m
        lo, hi = self.depth_range_m
        if not (0 < near <= lo < hi <= far):
            raise ValueError(
                f"RenderedCameraParams: need 0 < near <= depth min < depth max <= far, got clipping {self.clipping_m}"
                f" and depth range {self.depth_range_m}"
            )


@dataclass(frozen=True)
class RenderedFeatureCamera:
    """What :func:`AddRenderedFeatureCamera` added, and the detector's output ports."""

    sensor: RgbdSensor
    detector: FeatureDetector
    source_id: SourceId
    marker_geometry_ids: tuple[GeometryId, ...]
    hidden_geometry_ids: tuple[GeometryId, ...]
    renderer_name: str
    s: OutputPort
    Z: OutputPort
    valid: OutputPort
    s_true: OutputPort
    Z_true: OutputPort
    status: OutputPort
    color_image: OutputPort
    depth_image: OutputPort


def camera_info_of(intrinsics: PinholeIntrinsics) -> CameraInfo:
    """Drake CameraInfo with our intrinsics; the principal point passes unchanged (module docstring)."""
    f = intrinsics.focal_length_px
    return CameraInfo(intrinsics.width_px, intrinsics.height_px, f, f, intrinsics.cx_px, intrinsics.cy_px)


def AddRenderedFeatureCamera(
    builder: DiagramBuilder,
    *,
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    camera_frame: Frame,
    p_WA: np.ndarray,
    intrinsics: PinholeIntrinsics,
    params: RenderedCameraParams | None = None,
) -> RenderedFeatureCamera:
    """Add marker spheres at p_WA (N x 3, m), a VTK renderer, an RgbdSensor on ``camera_frame`` and a
    FeatureDetector to ``builder`` (module docstring).  ``plant`` must be finalized and ``scene_graph`` its
    SceneGraph, both in ``builder``; no context may have been created yet."""
    params = params or RenderedCameraParams()
    p_WA = np.asarray(p_WA, dtype=float).reshape(-1, 3)
    params.validate(len(p_WA))
    if not plant.is_finalized():
        raise ValueError("AddRenderedFeatureCamera: the plant must be finalized (its body frames must exist)")
    if params.check_renderer:
        check_renderer(params.backend)

    if not scene_graph.HasRenderer(params.renderer_name):
        scene_graph.AddRenderer(
            params.renderer_name, MakeRenderEngineVtk(RenderEngineVtkParams(backend=params.backend))
        )
    hidden = hide_from_perception(scene_graph, params.hide_from_camera)

    inspector = scene_graph.model_inspector()
    if any(inspector.GetName(sid) == params.name for sid in inspector.GetAllSourceIds()):
        raise ValueError(
            f"AddRenderedFeatureCamera: SceneGraph already has a source named {params.name!r}; give a second "
            "camera another RenderedCameraParams.name"
        )
    source_id = scene_graph.RegisterSource(params.name)
    ids = []
    for k, (p, rgb) in enumerate(zip(p_WA, params.marker_colors_rgb, strict=True)):
        gid = scene_graph.RegisterAnchoredGeometry(
            source_id, GeometryInstance(RigidTransform(p), Sphere(params.marker_radius_m), f"{params.name}::A{k + 1}")
        )
        color = Rgba(*rgb, 1.0)
        perception = PerceptionProperties()
        perception.AddProperty("phong", "diffuse", color)
        perception.AddProperty("label", "id", RenderLabel(MARKER_LABEL_BASE + k + 1))
        scene_graph.AssignRole(source_id, gid, perception)
        illustration = IllustrationProperties()
        illustration.AddProperty("phong", "diffuse", color)
        scene_graph.AssignRole(source_id, gid, illustration)
        ids.append(gid)

    near, far = params.clipping_m
    core = RenderCameraCore(
        params.renderer_name, camera_info_of(intrinsics), ClippingRange(near, far), RigidTransform()
    )
    body = camera_frame.body()
    sensor = builder.AddNamedSystem(
        f"{params.name}_rgbd_sensor",
        RgbdSensor(
            parent_id=plant.GetBodyFrameIdOrThrow(body.index()),
            X_PB=camera_frame.GetFixedPoseInBodyFrame(),
            color_camera=ColorRenderCamera(core, False),
            depth_camera=DepthRenderCamera(core, DepthRange(*params.depth_range_m)),
        ),
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    detector = builder.AddNamedSystem(
        f"{params.name}_detector",
        FeatureDetector(
            camera_body_index=int(body.index()),
            X_BC=camera_frame.GetFixedPoseInBodyFrame(),
            p_WA=p_WA,
            intrinsics=intrinsics,
            marker_colors_rgb=params.marker_colors_rgb,
            marker_radius_m=params.marker_radius_m,
            period_s=params.period_s,
            depth_source=params.depth_source,
            thresholds=params.thresholds,
            correct_sphere_bias=params.correct_sphere_bias,
        ),
    )
    builder.Connect(sensor.color_image_output_port(), detector.color_image_input)
    if params.depth_source == "depth_image":  # otherwise no depth image is ever rendered
        builder.Connect(sensor.depth_image_32F_output_port(), detector.depth_image_input)
    builder.Connect(plant.get_body_poses_output_port(), detector.body_poses_input)
    port = detector.GetOutputPort
    return RenderedFeatureCamera(
        sensor=sensor,
        detector=detector,
        source_id=source_id,
        marker_geometry_ids=tuple(ids),
        hidden_geometry_ids=hidden,
        renderer_name=params.renderer_name,
        s=port("s"),
        Z=port("Z"),
        valid=port("valid"),
        s_true=port("s_true"),
        Z_true=port("Z_true"),
        status=port("status"),
        color_image=sensor.color_image_output_port(),
        depth_image=sensor.depth_image_32F_output_port(),
    )


def hide_from_perception(scene_graph: SceneGraph, names: Sequence[str]) -> tuple[GeometryId, ...]:
    """Remove the perception role of every geometry named one of ``names`` (also "scope::name").

    Raises ValueError naming the geometries that exist if a name matches none.
    """
    inspector = scene_graph.model_inspector()
    all_ids = inspector.GetAllGeometryIds()
    sources = inspector.GetAllSourceIds()
    hidden = []
    for name in names:
        matches = [g for g in all_ids if inspector.GetName(g) == name or inspector.GetName(g).endswith("::" + name)]
        if not matches:
            known = sorted({inspector.GetName(g) for g in all_ids})
            raise ValueError(f"hide_from_perception: no geometry named {name!r}; geometries: {known}")
        for gid in matches:
            if inspector.GetPerceptionProperties(gid) is None:
                continue
            owner = next(sid for sid in sources if inspector.BelongsToSource(gid, sid))
            scene_graph.RemoveRole(owner, gid, Role.kPerception)
            hidden.append(gid)
    return tuple(hidden)


# ----------------------------------------------------------------------------------------------------------
# Is the renderer usable here?


class RendererUnavailableError(RuntimeError):
    """The render engine cannot render on this machine (a system library is missing, or it crashed)."""


#: Shared-library names (as dlopen reports them) -> Debian 12 package.
DEBIAN_PACKAGES = {
    "libEGL.so.1": "libegl1",
    "libGLdispatch.so.0": "libglvnd0",
    "libEGL_mesa.so.0": "libegl-mesa0",
    "50_mesa.json": "libegl-mesa0",
    "libgbm.so.1": "libgbm1",
    "libglapi.so.0": "libglapi-mesa",
    "swrast_dri.so": "libgl1-mesa-dri",
    "libLLVM-15.so.1": "libllvm15",
    "libdrm.so.2": "libdrm2",
    "libexpat.so.1": "libexpat1",
    "libwayland-server.so.0": "libwayland-server0",
    "libwayland-client.so.0": "libwayland-client0",
    "libxcb.so.1": "libxcb1",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libxcb-randr.so.0": "libxcb-randr0",
    "libxcb-dri2.so.0": "libxcb-dri2-0",
    "libxcb-dri3.so.0": "libxcb-dri3-0",
    "libxcb-present.so.0": "libxcb-present0",
    "libxcb-sync.so.1": "libxcb-sync1",
    "libxcb-xfixes.so.0": "libxcb-xfixes0",
    "libxshmfence.so.1": "libxshmfence1",
    "libelf.so.1": "libelf1",
    "libsensors.so.5": "libsensors5",
    "libzstd.so.1": "libzstd1",
    "libz.so.1": "zlib1g",
    "libglib-2.0.so.0": "libglib2.0-0",
    "libGL.so.1": "libgl1",
    "libX11.so.6": "libx11-6",
}

# A 16 x 16 colour and depth render of one sphere, exactly the code path AddRenderedFeatureCamera uses.
_PROBE = r"""
import sys
from pydrake.geometry import (ClippingRange, ColorRenderCamera, DepthRange, DepthRenderCamera, GeometryInstance,
    MakeRenderEngineVtk, PerceptionProperties, RenderCameraCore, RenderEngineVtkParams, Rgba, SceneGraph, Sphere)
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor
builder = DiagramBuilder()
sg = builder.AddSystem(SceneGraph())
sg.AddRenderer("probe", MakeRenderEngineVtk(RenderEngineVtkParams(backend=sys.argv[1])))
src = sg.RegisterSource("probe")
gid = sg.RegisterAnchoredGeometry(src, GeometryInstance(RigidTransform([0.0, 0.0, 1.0]), Sphere(0.2), "ball"))
props = PerceptionProperties()
props.AddProperty("phong", "diffuse", Rgba(1.0, 0.0, 0.0, 1.0))
sg.AssignRole(src, gid, props)
core = RenderCameraCore("probe", CameraInfo(16, 16, 16.0, 16.0, 8.0, 8.0), ClippingRange(0.1, 10.0), RigidTransform())
cam = builder.AddSystem(RgbdSensor(SceneGraph.world_frame_id(), RigidTransform(), ColorRenderCamera(core, False),
    DepthRenderCamera(core, DepthRange(0.2, 5.0))))
builder.Connect(sg.get_query_output_port(), cam.query_object_input_port())
diagram = builder.Build()
ctx = cam.GetMyContextFromRoot(diagram.CreateDefaultContext())
rgb = cam.color_image_output_port().Eval(ctx).data
depth = cam.depth_image_32F_output_port().Eval(ctx).data
assert rgb[8, 8, 0] > 100 and rgb[8, 8, 1] < 50, rgb[8, 8]
assert 0.7 < depth[8, 8, 0] < 0.9, depth[8, 8]
print("RENDER_OK")
"""

# Which of EGL's libraries fail to load (dlopen names the missing dependency), without initialising EGL.
_DIAGNOSE = r"""
import ctypes, glob, json, os, sys
problems = []
def load(name):
    try:
        ctypes.CDLL(name)
        return True
    except OSError as e:
        problems.append(str(e))
        return False
if load("libEGL.so.1"):
    files = [f for f in os.environ.get("__EGL_VENDOR_LIBRARY_FILENAMES", "").split(":") if f]
    if not files:
        dirs = [d for d in os.environ.get("__EGL_VENDOR_LIBRARY_DIRS", "").split(":") if d] or [
            "/etc/glvnd/egl_vendor.d", "/usr/share/glvnd/egl_vendor.d", "/usr/local/share/glvnd/egl_vendor.d"]
        files = sorted(f for d in dirs for f in glob.glob(os.path.join(d, "*.json")))
    if not files:
        problems.append("50_mesa.json: no EGL vendor file (glvnd egl_vendor.d/*.json) found")
    mesa = False
    for f in files:
        try:
            lib = json.load(open(f))["ICD"]["library_path"]
        except Exception as e:
            problems.append(f"{os.path.basename(f)}: unreadable EGL vendor file ({type(e).__name__})")
            continue
        mesa = mesa or "mesa" in lib.lower()
        load(lib)
    if mesa:
        dirs = [d for d in os.environ.get("LIBGL_DRIVERS_PATH", "").split(":") if d] or sorted(
            set(glob.glob("/usr/lib/*/dri") + ["/usr/lib64/dri", "/usr/lib/dri"]))
        found = [os.path.join(d, "swrast_dri.so") for d in dirs if os.path.exists(os.path.join(d, "swrast_dri.so"))]
        if found:
            load(found[0])
        else:
            problems.append("swrast_dri.so: Mesa's software rasteriser (the driver when there is no GPU) not found")
print(json.dumps(problems))
"""


def _missing_library(problem: str) -> str:
    """The library a dlopen error is about: "libgbm.so.1: cannot open ..." -> "libgbm.so.1"."""
    return os.path.basename(problem.split(":", 1)[0].strip())


def _describe_failure(backend: str, how: str, stderr: str) -> str:
    try:
        out = subprocess.run(
            [sys.executable, "-c", _DIAGNOSE],
            check=False,
            capture_output=True,
            text=True,
            timeout=60,
            env=os.environ.copy(),
        )
        problems = json.loads(out.stdout.strip().splitlines()[-1]) if out.stdout.strip() else []
    except (subprocess.TimeoutExpired, json.JSONDecodeError, IndexError):
        problems = []
    head = f"RenderEngineVtk ({backend}) cannot render on this machine"
    if problems:
        libs = list(dict.fromkeys(_missing_library(p) for p in problems))
        pkgs = list(dict.fromkeys(DEBIAN_PACKAGES.get(lib, f"the package holding {lib}") for lib in libs))
        return (
            f"{head}: {', '.join(libs)} missing or unloadable (Debian package {', '.join(pkgs)}; headless rendering "
            f"needs `apt-get install libegl1 libgl1-mesa-dri`); the probe {how}"
        )
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
    last = lines[-1].strip() if lines else "no output"
    return f"{head}: the probe {how}: {last}"


@functools.cache
def renderer_status(backend: str = "EGL") -> tuple[bool, str]:
    """(usable, message) for RenderEngineVtk with ``backend``, from a tiny render in a subprocess.

    The subprocess protects this process: a renderer missing a system library can segfault.  The result is
    cached for the life of the process (about 1-2 s for the first call).
    """
    cmd = [sys.executable, "-c", _PROBE, backend]
    try:
        out = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=180, env=os.environ.copy())
    except subprocess.TimeoutExpired:
        return False, _describe_failure(backend, "timed out after 180 s", "")
    if out.returncode == 0 and "RENDER_OK" in out.stdout:
        return True, f"RenderEngineVtk ({backend}) renders"
    if out.returncode < 0:
        try:
            how = f"died with {signal.Signals(-out.returncode).name}"
        except ValueError:
            how = f"died with signal {-out.returncode}"
    else:
        how = f"failed (exit code {out.returncode})"
    return False, _describe_failure(backend, how, out.stderr)


def check_renderer(backend: str = "EGL") -> None:
    """Raise :class:`RendererUnavailableError` (one line, naming what is missing) unless RenderEngineVtk works."""
    ok, message = renderer_status(backend)
    if not ok:
        raise RendererUnavailableError(message)
