"""FeatureDetector: point features measured from a rendered colour (and depth) image of coloured markers."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, DiscreteValues, InputPort, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from drake_vsadmit.config import DEPTH_SOURCES
from drake_vsadmit.geometry.camera import PinholeIntrinsics, points_in_camera, project
from drake_vsadmit.geometry.markers import (
    STATUS_CODES,
    STATUSES,
    ImageSizeError,
    SegmentationThresholds,
    check_image_size,
    correct_sphere_bias,
    depth_at,
    detect_markers,
    expected_sphere_area_px,
    mark_partial,
    sphere_center_depth,
)


class FeatureDetector(LeafSystem):
    """Sampled marker detector: image features s, depths Z and validity flags from camera images.

    .. pydrake_system::

        name: FeatureDetector
        input_ports:
        - color_image
        - depth_image
        - body_poses
        output_ports:
        - s
        - Z
        - valid
        - s_true
        - Z_true
        - status
        - frame_time_s

    ``color_image`` (ImageRgba8U) and ``depth_image`` (ImageDepth32F) come from an RgbdSensor whose
    camera is the frame C with pose X_BC on body ``camera_body_index``; ``body_poses`` is the plant's
    body-poses port.  Every ``period_s`` (and at initialization) the detector

    1. computes the ground truth from the kinematics: X_WC = X_WB X_BC, p_CA = X_WC⁻¹ p_WA, ``s_true`` =
       the pinhole projection of the marker centres (2N, px) and ``Z_true`` = their depths (N, m);
    2. finds the markers A_1..A_N by colour in the colour image
       (:func:`drake_vsadmit.geometry.markers.detect_markers`: one connected blob per colour, sub-pixel
       centroid, status per marker);
    3. measures the depth of each marker centre: with ``depth_source="depth_image"`` the depth image,
       bilinear at the centroid, is the depth of the sphere's front surface and Z = z + R d_z
       (:func:`~drake_vsadmit.geometry.markers.sphere_center_depth`); with ``"kinematics"`` Z = Z_true
       ("all transforms perfectly known", as :class:`CameraFeatureSensor`) and the depth image is not read;
    4. rejects a blob with fewer pixels than ``min_area_fraction`` of the area a whole sphere at that depth
       would cover ("partial": partly occluded);
    5. removes the sphere's perspective bias (the centroid of a sphere's image is the centre of an
       ellipse, not the projection of the sphere's centre) with the known radius and the measured Z
       (:func:`~drake_vsadmit.geometry.markers.correct_sphere_bias`) unless ``correct_sphere_bias=False``.

    It then holds until the next sample: ``s`` (2N, px) with, for a marker that is not "ok", its last
    valid value (``initial_s``, NaN by default, until it has been seen once); ``Z`` (N, m) likewise (with
    ``"kinematics"``: always the kinematic depth); ``valid`` (N, 1.0 where the marker was measured at this
    sample, else 0.0); ``s_true``, ``Z_true``; ``status`` (N, codes of
    :data:`~drake_vsadmit.geometry.markers.STATUSES`: 0 ok, 1 missing, 2 split, 3 ambiguous, 4 truncated,
    5 partial, 6 no_depth); ``frame_time_s`` (1, s): when the held frame was taken (a controller's feature
    age is t - frame_time_s).

    An image whose size differs from the intrinsics raises :class:`ImageSizeError` at the sample.
    """

    def __init__(
        self,
        *,
        camera_body_index: int,
        X_BC: RigidTransform,
        p_WA: np.ndarray,
        intrinsics: PinholeIntrinsics,
        marker_colors_rgb: Sequence[Sequence[float]],
        marker_radius_m: float,
        period_s: float = 1.0 / 30.0,
        depth_source: str = "depth_image",
        thresholds: SegmentationThresholds | None = None,
        correct_sphere_bias: bool = True,
        initial_s: np.ndarray | None = None,
    ):
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"FeatureDetector: period_s must be > 0, got {period_s}")
        if depth_source not in DEPTH_SOURCES:
            raise ValueError(f"FeatureDetector: depth_source must be one of {DEPTH_SOURCES}, got {depth_source!r}")
        if not marker_radius_m >= 0:
            raise ValueError(f"FeatureDetector: marker_radius_m must be >= 0, got {marker_radius_m}")
        self._p_WA = np.asarray(p_WA, dtype=float).reshape(-1, 3)
        n = len(self._p_WA)
        self._colors = np.asarray(marker_colors_rgb, dtype=float)
        if self._colors.shape[0] != n:
            raise ValueError(f"FeatureDetector: {n} markers in p_WA but {self._colors.shape[0]} marker colours")
        self._body_index = int(camera_body_index)
        self._X_BC = X_BC
        self._intr = intrinsics
        self._radius = float(marker_radius_m)
        self._period = float(period_s)
        self._depth_source = depth_source
        self._thresholds = thresholds or SegmentationThresholds()
        self._correct = bool(correct_sphere_bias)
        self._n = n
        s0 = np.full(2 * n, np.nan) if initial_s is None else np.asarray(initial_s, dtype=float).reshape(-1)
        if s0.shape != (2 * n,):
            raise ValueError(f"FeatureDetector: initial_s must have {2 * n} entries, got {s0.shape}")

        self.color_image_input: InputPort = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U())
        )
        self.depth_image_input: InputPort = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F())
        )
        self.body_poses_input: InputPort = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self._s = self.DeclareDiscreteState(s0)
        self._Z = self.DeclareDiscreteState(np.full(n, np.nan))
        self._valid = self.DeclareDiscreteState(np.zeros(n))
        self._s_true = self.DeclareDiscreteState(np.full(2 * n, np.nan))
        self._Z_true = self.DeclareDiscreteState(np.full(n, np.nan))
        self._status = self.DeclareDiscreteState(np.full(n, STATUS_CODES["missing"]))
        self._frame_time = self.DeclareDiscreteState(np.zeros(1))
        self.DeclareStateOutputPort("s", self._s)
        self.DeclareStateOutputPort("Z", self._Z)
        self.DeclareStateOutputPort("valid", self._valid)
        self.DeclareStateOutputPort("s_true", self._s_true)
        self.DeclareStateOutputPort("Z_true", self._Z_true)
        self.DeclareStateOutputPort("status", self._status)
        self.DeclareStateOutputPort("frame_time_s", self._frame_time)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)

    # ------------------------------------------------------------------------------------------------------

    @property
    def num_markers(self) -> int:
        return self._n

    @property
    def period_s(self) -> float:
        return self._period

    @property
    def depth_source(self) -> str:
        return self._depth_source

    @staticmethod
    def status_names(codes: np.ndarray) -> list[str]:
        """Status strings of a ``status`` output value."""
        return [STATUSES[int(c)] for c in np.asarray(codes)]

    def camera_pose(self, context: Context) -> RigidTransform:
        """X_WC from the body poses input."""
        return self.body_poses_input.Eval(context)[self._body_index] @ self._X_BC

    def ground_truth(self, X_WC: RigidTransform) -> tuple[np.ndarray, np.ndarray]:
        """s_true (2N, px; NaN behind the camera) and Z_true (N, m) of the marker centres from X_WC."""
        p = points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), self._p_WA)
        Z = p[:, 2].copy()
        s = np.full(2 * self._n, np.nan)
        front = Z > 0
        s[np.repeat(front, 2)] = project(p[front], self._intr)
        return s, Z

    def measure(self, color: np.ndarray, depth: np.ndarray | None, Z_kinematic: np.ndarray):
        """One detection from image arrays: (centroids (N, 2) px, Z (N,) m, MarkerDetections).

        ``depth`` is the (H, W[, 1]) depth image (ignored with depth_source="kinematics");
        ``Z_kinematic`` the kinematic depths (used with "kinematics").  Centroids are bias-corrected when
        configured; rows of invalid markers are NaN.
        """
        check_image_size(color, self._intr, "color image")
        det = detect_markers(color, self._colors, self._thresholds)
        raw = det.centroids_px
        if self._depth_source == "kinematics":
            Z = np.asarray(Z_kinematic, dtype=float).copy()
        else:
            check_image_size(depth, self._intr, "depth image")
            Z = self._depth_of(depth, raw, det)
            for k in np.flatnonzero(det.valid & ~np.isfinite(Z)):
                det = det.with_status(int(k), "no_depth")
        det = mark_partial(det, expected_sphere_area_px(raw, Z, self._radius, self._intr), self._thresholds)
        c = det.centroids_px.copy()
        if self._correct and self._radius > 0:
            c = correct_sphere_bias(c, Z, self._radius, self._intr)
            if self._depth_source == "depth_image":
                # Look the depth up again on the ray through the corrected centre (exact for a sphere).
                Z2 = self._depth_of(depth, c, det)
                Z = np.where(np.isfinite(Z2), Z2, Z)
        c[~det.valid] = np.nan
        return c, Z, det

    def _depth_of(self, depth: np.ndarray, uv: np.ndarray, det) -> np.ndarray:
        z = np.full(self._n, np.nan)
        for k in np.flatnonzero(det.valid):
            z[k] = depth_at(depth, uv[k])
        return sphere_center_depth(z, uv, self._radius, self._intr)

    def _sample(self, context: Context, discrete_state: DiscreteValues) -> None:
        s_true, Z_true = self.ground_truth(self.camera_pose(context))
        color = self.color_image_input.Eval(context).data
        depth = self.depth_image_input.Eval(context).data if self._depth_source == "depth_image" else None
        try:
            c, Z, det = self.measure(color, depth, Z_true)
        except ImageSizeError as e:
            raise ImageSizeError(f"FeatureDetector at t = {context.get_time():.4f} s: {e}") from None
        s = context.get_discrete_state(self._s).CopyToVector()
        Z_held = context.get_discrete_state(self._Z).CopyToVector()
        ok = det.valid
        s.reshape(-1, 2)[ok] = c[ok]
        if self._depth_source == "kinematics":
            Z_held = Z_true
        else:
            Z_held[ok] = Z[ok]
        discrete_state.get_mutable_vector(self._s).SetFromVector(s)
        discrete_state.get_mutable_vector(self._Z).SetFromVector(Z_held)
        discrete_state.get_mutable_vector(self._valid).SetFromVector(ok.astype(float))
        discrete_state.get_mutable_vector(self._s_true).SetFromVector(s_true)
        discrete_state.get_mutable_vector(self._Z_true).SetFromVector(Z_true)
        discrete_state.get_mutable_vector(self._status).SetFromVector(det.status_codes)
        discrete_state.get_mutable_vector(self._frame_time).SetAtIndex(0, context.get_time())
