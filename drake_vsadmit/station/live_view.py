"""What a user sees while a run goes: the run live in Meshcat, and the rendered camera's frames for a video.

:func:`AddLiveView` adds a ``MeshcatVisualizer`` of the simulated scene (illustration role: arm, tool,
surface patch, and the marker spheres of the rendered camera), the four world features as spheres, and the
eye-in-hand camera's viewing pyramid, moved with the camera frame by a small publish-only system.
:func:`AddCameraVideo` adds a :class:`~drake_vsadmit.station.camera_video.CameraFrameRecorder` on the rendered
camera's colour image, with the detected and the desired features, for ``vsadmit run --camera-video``.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, DiagramBuilder, EventStatus, LeafSystem

from drake_vsadmit.config import Config, ConfigError
from drake_vsadmit.geometry.camera import frustum_segments
from drake_vsadmit.model.robot import RobotHandles
from drake_vsadmit.station.camera_video import CameraFrameRecorder
from drake_vsadmit.station.cell import CellSensors
from drake_vsadmit.station.control import VisionAdmittanceControl

#: Meshcat scene-tree prefix of what this module draws besides the plant's geometry.
PREFIX = "live"


class CameraPoseToMeshcat(LeafSystem):
    """Moves a Meshcat path with the camera frame's pose X_WC (publish only, at ``period_s``).

    .. pydrake_system::

        name: CameraPoseToMeshcat
        input_ports:
        - body_poses
    """

    def __init__(self, *, meshcat: Meshcat, path: str, body_index: int, X_BC: RigidTransform, period_s: float):
        super().__init__()
        from pydrake.common.value import AbstractValue  # noqa: PLC0415

        self._meshcat, self._path, self._body, self._X_BC = meshcat, path, int(body_index), X_BC
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    def _publish(self, context: Context) -> EventStatus:
        X_WC = self._poses.Eval(context)[self._body] @ self._X_BC
        self._meshcat.SetTransform(self._path, X_WC, context.get_time())
        return EventStatus.Succeeded()


def AddLiveView(
    builder: DiagramBuilder,
    *,
    meshcat: Meshcat,
    robot: RobotHandles,
    config: Config,
    publish_period_s: float = 1.0 / 30.0,
) -> MeshcatVisualizer:
    """The run live in ``meshcat``: scene, features, camera frustum (module docstring)."""
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder,
        robot.scene_graph,
        meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix="visualizer", publish_period=publish_period_s),
    )
    for i, p in enumerate(config.camera.features_W_m):
        path = f"{PREFIX}/features/A{i + 1}"
        meshcat.SetObject(path, Sphere(0.006), Rgba(0.95, 0.8, 0.1, 1.0))
        meshcat.SetTransform(path, RigidTransform(np.asarray(p, dtype=float)))
    cam = config.camera
    depth = float(np.median([robot.plane_height_m - p[2] for p in cam.features_W_m])) + 0.2
    start, end = frustum_segments(cam.focal_length_px, cam.principal_point_px, cam.image_size_px, depth)
    meshcat.SetLineSegments(f"{PREFIX}/frustum/pyramid", start, end, 2.0, Rgba(0.2, 0.2, 0.9, 1.0))
    frame = robot.camera_frame
    mover = builder.AddNamedSystem(
        "live_camera_frustum",
        CameraPoseToMeshcat(
            meshcat=meshcat,
            path=f"{PREFIX}/frustum",
            body_index=int(frame.body().index()),
            X_BC=frame.GetFixedPoseInBodyFrame(),
            period_s=publish_period_s,
        ),
    )
    builder.Connect(robot.plant.get_body_poses_output_port(), mover.GetInputPort("body_poses"))
    return visualizer


def AddCameraVideo(
    builder: DiagramBuilder,
    *,
    cell: CellSensors,
    control: VisionAdmittanceControl,
    config: Config,
    max_frames: int = 300,
) -> CameraFrameRecorder:
    """A frame recorder on the rendered camera (``camera.mode: rendered``), with detected and desired features."""
    if cell.rendered_camera is None:
        raise ConfigError("invalid --camera-video: it records the rendered camera; allowed with camera.mode: rendered")
    recorder = builder.AddNamedSystem(
        "camera_video",
        CameraFrameRecorder(
            period_s=config.camera.sample_period_s,
            num_markers=len(config.camera.features_W_m),
            max_frames=max_frames,
        ),
    )
    builder.Connect(cell.rendered_camera.color_image, recorder.color_image_input)
    builder.Connect(cell.camera.GetOutputPort("s"), recorder.s_input)
    builder.Connect(cell.camera.GetOutputPort("valid"), recorder.valid_input)
    builder.Connect(control.desired_trajectory.GetOutputPort("s_d"), recorder.s_desired_input)
    return recorder
