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
  (c_x, c_y) pass unchanged (measured: tests/station/test_rendered_camera.py renders a sphere on the optical
  axis);
- a :class:`~drake_vsadmit.systems.feature_detector.FeatureDetector`, connected to the sensor and to the
  plant's body poses, with the latency and the lost frames of :class:`RenderedCameraParams` (the delivery rule
  of the analytic camera);
- with occlusions in ``RenderedCameraParams.faults``, one grey occluder sphere per occluded marker (perception
  role only), put by a :class:`~drake_vsadmit.systems.marker_occluders.MarkerOccluders` on the ray from the
  camera to its marker during the marker's windows and behind the camera otherwise: the detector itself
  loses the marker.

Before anything is added, :func:`drake_vsadmit.station.renderer_probe.check_renderer` makes sure the renderer
works on this machine (a render engine missing a system library can segfault the process).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    GeometryFrame,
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
from drake_vsadmit.model.faults import CameraFaults
from drake_vsadmit.station.renderer_probe import check_renderer
from drake_vsadmit.systems.feature_detector import DEPTH_SOURCES, FeatureDetector
from drake_vsadmit.systems.marker_occluders import MarkerOccluders, occluder_radius_m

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
    #: Remove the sphere's perspective bias from the centroids (sphere_image.correct_sphere_bias).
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
    #: Probe the renderer in a subprocess before building (drake_vsadmit.station.renderer_probe).
    check_renderer: bool = True
    #: Latency [s] from taking a frame to delivering it, at the first tick of ``delivery_period_s`` (the control
    #: period) at or after; dropped frames and outages of ``faults`` (drawn from ``seed``): the delivery rule the
    #: analytic camera has (drake_vsadmit.systems.frame_delivery).  The occlusions of ``faults`` are occluder
    #: spheres put between the camera and the marker (drake_vsadmit.systems.marker_occluders).
    latency_s: float = 0.0
    delivery_period_s: float = 1e-3
    faults: CameraFaults = field(default_factory=CameraFaults)
    seed: int = 0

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
        for k, _, _ in self.faults.occlusions:
            if not (float(k).is_integer() and 1 <= k <= num_markers):
                raise ValueError(f"RenderedCameraParams.faults.occlusions: marker {k} is not one of 1..{num_markers}")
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
    #: The occluders' pose source and their geometries (None and () without occlusions).
    occluders: MarkerOccluders | None
    occluder_geometry_ids: tuple[GeometryId, ...]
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
    """Add marker spheres at p_WA (N x 3, m), a VTK renderer, an RgbdSensor on ``camera_frame``, a
    FeatureDetector and, with occlusions in ``params.faults``, their occluders to ``builder`` (module docstring).
    ``plant`` must be finalized and ``scene_graph`` its SceneGraph, both in ``builder``; no context may have been
    created yet."""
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
    marker_ids = register_markers(scene_graph, source_id, p_WA, params)
    sensor = _add_rgbd_sensor(builder, plant, scene_graph, camera_frame, intrinsics, params)
    detector = builder.AddNamedSystem(f"{params.name}_detector", _detector(camera_frame, p_WA, intrinsics, params))
    builder.Connect(sensor.color_image_output_port(), detector.color_image_input)
    if params.depth_source == "depth_image":  # otherwise no depth image is ever rendered
        builder.Connect(sensor.depth_image_32F_output_port(), detector.depth_image_input)
    builder.Connect(plant.get_body_poses_output_port(), detector.body_poses_input)
    occluders, occluder_ids = _add_occluders(builder, plant, scene_graph, source_id, camera_frame, p_WA, params)
    port = detector.GetOutputPort
    return RenderedFeatureCamera(
        sensor=sensor,
        detector=detector,
        source_id=source_id,
        marker_geometry_ids=marker_ids,
        hidden_geometry_ids=hidden,
        occluders=occluders,
        occluder_geometry_ids=occluder_ids,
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


def _perception(rgb: Sequence[float], label: RenderLabel | None = None) -> PerceptionProperties:
    props = PerceptionProperties()
    props.AddProperty("phong", "diffuse", Rgba(*rgb, 1.0))
    if label is not None:
        props.AddProperty("label", "id", label)
    return props


def register_markers(
    scene_graph: SceneGraph, source_id: SourceId, p_WA: np.ndarray, params: RenderedCameraParams
) -> tuple[GeometryId, ...]:
    """One sphere per marker, anchored at p_WA[k], seen by the camera (label MARKER_LABEL_BASE + k) and by
    Meshcat, in the marker's colour; no proximity role."""
    ids = []
    for k, (p, rgb) in enumerate(zip(p_WA, params.marker_colors_rgb, strict=True)):
        name = f"{params.name}::A{k + 1}"
        gid = scene_graph.RegisterAnchoredGeometry(
            source_id, GeometryInstance(RigidTransform(p), Sphere(params.marker_radius_m), name)
        )
        scene_graph.AssignRole(source_id, gid, _perception(rgb, RenderLabel(MARKER_LABEL_BASE + k + 1)))
        illustration = IllustrationProperties()
        illustration.AddProperty("phong", "diffuse", Rgba(*rgb, 1.0))
        scene_graph.AssignRole(source_id, gid, illustration)
        ids.append(gid)
    return tuple(ids)


def _add_rgbd_sensor(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    camera_frame: Frame,
    intrinsics: PinholeIntrinsics,
    params: RenderedCameraParams,
) -> RgbdSensor:
    near, far = params.clipping_m
    core = RenderCameraCore(
        params.renderer_name, camera_info_of(intrinsics), ClippingRange(near, far), RigidTransform()
    )
    sensor = builder.AddNamedSystem(
        f"{params.name}_rgbd_sensor",
        RgbdSensor(
            parent_id=plant.GetBodyFrameIdOrThrow(camera_frame.body().index()),
            X_PB=camera_frame.GetFixedPoseInBodyFrame(),
            color_camera=ColorRenderCamera(core, False),
            depth_camera=DepthRenderCamera(core, DepthRange(*params.depth_range_m)),
        ),
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def _detector(
    camera_frame: Frame, p_WA: np.ndarray, intrinsics: PinholeIntrinsics, params: RenderedCameraParams
) -> FeatureDetector:
    return FeatureDetector(
        camera_body_index=int(camera_frame.body().index()),
        X_BC=camera_frame.GetFixedPoseInBodyFrame(),
        p_WA=p_WA,
        intrinsics=intrinsics,
        marker_colors_rgb=params.marker_colors_rgb,
        marker_radius_m=params.marker_radius_m,
        period_s=params.period_s,
        depth_source=params.depth_source,
        thresholds=params.thresholds,
        correct_sphere_bias=params.correct_sphere_bias,
        latency_s=params.latency_s,
        delivery_period_s=params.delivery_period_s,
        faults=params.faults,
        seed=params.seed,
    )


#: The occluders' colour: a mid grey, which no marker's colour test accepts.
OCCLUDER_RGB = (0.5, 0.5, 0.5)


def _add_occluders(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    source_id: SourceId,
    camera_frame: Frame,
    p_WA: np.ndarray,
    params: RenderedCameraParams,
) -> tuple[MarkerOccluders | None, tuple[GeometryId, ...]]:
    """One occluder sphere per marker that ``params.faults.occlusions`` hides, on a frame of the markers' source
    posed by a MarkerOccluders system; seen by the camera only (no illustration, no proximity role)."""
    markers = sorted({int(k) - 1 for k, _, _ in params.faults.occlusions})
    if not markers:
        return None, ()
    radius = occluder_radius_m(params.marker_radius_m)
    frame_ids, ids = [], []
    for k in markers:
        frame_id = scene_graph.RegisterFrame(source_id, GeometryFrame(f"{params.name}::occluder_A{k + 1}"))
        gid = scene_graph.RegisterGeometry(
            source_id, frame_id, GeometryInstance(RigidTransform(), Sphere(radius), f"{params.name}::occluder_A{k + 1}")
        )
        scene_graph.AssignRole(source_id, gid, _perception(OCCLUDER_RGB))
        frame_ids.append(frame_id)
        ids.append(gid)
    occluders = builder.AddNamedSystem(
        f"{params.name}_occluders",
        MarkerOccluders(
            camera_body_index=int(camera_frame.body().index()),
            X_BC=camera_frame.GetFixedPoseInBodyFrame(),
            p_WA=p_WA,
            frame_ids=frame_ids,
            markers=markers,
            occlusions=params.faults.occlusions,
        ),
    )
    builder.Connect(plant.get_body_poses_output_port(), occluders.body_poses_input)
    builder.Connect(occluders.GetOutputPort("geometry_pose"), scene_graph.get_source_pose_port(source_id))
    return occluders, tuple(ids)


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
