"""MarkerOccluders: real geometry between the rendered camera and a marker, during the occlusion windows."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import FrameId, FramePoseVector
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, InputPort, LeafSystem

from drake_vsadmit.model.faults import occluded_features

#: Where an occluder sits on the ray from the camera centre to its marker's centre (0: camera, 1: marker).
OCCLUDER_FRACTION = 0.5
#: An occluder's angular radius seen from the camera centre, in units of its marker's: 2 covers the marker with a
#: margin of its own size, and keeps clear of the other markers (tens of marker radii away in the image).
OCCLUDER_COVER = 2.0
#: Where a parked occluder waits: this far behind the camera centre along its optical axis [m] (no camera sees
#: behind itself, whatever its clipping range).
PARKED_BEHIND_CAMERA_M = 1.0


def occluder_radius_m(marker_radius_m: float) -> float:
    """Radius of a sphere at OCCLUDER_FRACTION of the way to a marker that subtends OCCLUDER_COVER times the
    marker's angle from the camera centre: r = cover * fraction * R (similar triangles)."""
    return OCCLUDER_COVER * OCCLUDER_FRACTION * marker_radius_m


def occluder_position_W(p_WC: np.ndarray, R_WC: np.ndarray, p_WA: np.ndarray, hiding: bool) -> np.ndarray:
    """Centre of an occluder [m, world]: on the ray from the camera centre p_WC to the marker p_WA, at
    OCCLUDER_FRACTION of the way, while it hides the marker; else parked behind the camera (R_WC its rotation)."""
    if hiding:
        return p_WC + OCCLUDER_FRACTION * (np.asarray(p_WA) - p_WC)
    return p_WC - PARKED_BEHIND_CAMERA_M * np.asarray(R_WC)[:, 2]


class MarkerOccluders(LeafSystem):
    """Poses of the occluders that hide markers from the rendered camera (``faults.occlusions``).

    .. pydrake_system::

        name: MarkerOccluders
        input_ports:
        - body_poses
        output_ports:
        - geometry_pose

    ``body_poses`` is the plant's body-poses port; ``geometry_pose`` (FramePoseVector) goes to SceneGraph's pose
    input of the source that registered the occluders' frames ``frame_ids``, one per occluded marker
    ``markers[i]`` (0-based).  At time t, with X_WC = X_WB X_BC the camera pose, the occluder of marker k is a
    sphere (radius :func:`occluder_radius_m`) centred on the ray from the camera centre to p_WA[k] while t lies
    in one of k's windows [k + 1, start_s, duration_s] of ``occlusions`` (the windows of
    :func:`drake_vsadmit.model.faults.occluded_features`, as the analytic camera applies them), and parked behind
    the camera otherwise (:func:`occluder_position_W`).  The detector then finds the marker hidden by what it
    renders.
    """

    def __init__(
        self,
        *,
        camera_body_index: int,
        X_BC: RigidTransform,
        p_WA: np.ndarray,
        frame_ids: Sequence[FrameId],
        markers: Sequence[int],
        occlusions: Sequence[Sequence[float]],
    ):
        super().__init__()
        if len(frame_ids) != len(markers):
            raise ValueError(f"MarkerOccluders: {len(frame_ids)} frames for {len(markers)} markers")
        self._p_WA = np.asarray(p_WA, dtype=float).reshape(-1, 3)
        self._body_index = int(camera_body_index)
        self._X_BC = X_BC
        self._frames = tuple(zip(frame_ids, (int(k) for k in markers), strict=True))
        self._occlusions = tuple(tuple(w) for w in occlusions)
        self.body_poses_input: InputPort = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self.DeclareAbstractOutputPort(
            "geometry_pose", lambda: AbstractValue.Make(FramePoseVector()), self._calc_poses
        )

    def _calc_poses(self, context: Context, output: AbstractValue) -> None:
        X_WC = self.body_poses_input.Eval(context)[self._body_index] @ self._X_BC
        hidden = occluded_features(context.get_time(), self._occlusions, len(self._p_WA))
        poses = output.get_mutable_value()
        poses.clear()
        p_WC, R_WC = X_WC.translation(), X_WC.rotation().matrix()
        for frame_id, k in self._frames:
            poses.set_value(frame_id, RigidTransform(occluder_position_W(p_WC, R_WC, self._p_WA[k], hidden[k])))
