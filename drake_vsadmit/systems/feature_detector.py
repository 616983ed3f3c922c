"""FeatureDetector: point features measured from a rendered colour (and depth) image of coloured markers."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, InputPort
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from drake_vsadmit.config import DEPTH_SOURCES
from drake_vsadmit.geometry.camera import PinholeIntrinsics, points_in_camera, project
from drake_vsadmit.geometry.markers import (
    STATUS_CODES,
    STATUSES,
    ImageSizeError,
    SegmentationThresholds,
    check_image_size,
    depth_at,
    detect_markers,
    mark_partial,
)
from drake_vsadmit.geometry.sphere_image import correct_sphere_bias, expected_sphere_area_px, sphere_center_depth
from drake_vsadmit.model.faults import CameraFaults
from drake_vsadmit.systems.frame_delivery import FrameDelivery, FrameField


class MarkersNotFoundError(RuntimeError):
    """The detector's first frame did not find every marker, so it has no feature to give the controller."""


class FeatureDetector(FrameDelivery):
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
    body-poses port.  Every ``period_s`` (and at initialization) the detector takes a frame:

    1. the ground truth from the kinematics: X_WC = X_WB X_BC, p_CA = X_WC⁻¹ p_WA, ``s_true`` =
       the pinhole projection of the marker centres (2N, px) and ``Z_true`` = their depths (N, m);
    2. the markers A_1..A_N found by colour in the colour image
       (:func:`drake_vsadmit.geometry.markers.detect_markers`: one connected blob per colour, sub-pixel
       centroid, status per marker);
    3. the depth of each marker centre: with ``depth_source="depth_image"`` the depth image,
       bilinear at the centroid, is the depth of the sphere's front surface and Z = z + R d_z
       (:func:`~drake_vsadmit.geometry.sphere_image.sphere_center_depth`); with ``"kinematics"`` Z = Z_true
       ("all transforms perfectly known", as :class:`CameraFeatureSensor`) and the depth image is not read;
    4. a blob with fewer pixels than ``min_area_fraction`` of the area a whole sphere at that depth
       would cover is rejected ("partial": partly occluded);
    5. the sphere's perspective bias (the centroid of a sphere's image is the centre of an ellipse, not the
       projection of the sphere's centre) is removed with the known radius and the measured Z
       (:func:`~drake_vsadmit.geometry.sphere_image.correct_sphere_bias`) unless ``correct_sphere_bias=False``.

    The frame reaches the outputs by the delivery rule it shares with the analytic camera
    (:class:`~drake_vsadmit.systems.frame_delivery.FrameDelivery`: ``latency_s``, dropped frames and outages of
    ``faults``, drawn from ``seed``; a lost frame is not rendered).  Held until the next delivery: ``s`` (2N, px)
    with, for a marker that is not "ok", its last delivered value (``initial_s`` until it has been seen);
    ``Z`` (N, m) likewise (with ``"kinematics"``: always the kinematic depth); ``valid`` (N, 1.0 where the
    marker was measured in the delivered frame, else 0.0); ``s_true``, ``Z_true``; ``status`` (N, codes of
    :data:`~drake_vsadmit.geometry.markers.STATUSES`: 0 ok, 1 missing, 2 split, 3 ambiguous, 4 truncated,
    5 partial, 6 no_depth); ``frame_time_s`` (1, s): when the delivered frame was taken (a controller's feature
    age is t - frame_time_s).  Occlusions of ``faults`` are not applied here: the rendered camera puts real
    geometry in front of the marker and this detector finds it hidden.

    A marker not found in the first frame (initialization) with no ``initial_s`` to hold stops the run with
    :class:`MarkersNotFoundError` naming the marker, its status and the image area it should have had.  An image
    whose size differs from the intrinsics raises :class:`ImageSizeError` at the sample.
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
        latency_s: float = 0.0,
        delivery_period_s: float = 1e-3,
        faults: CameraFaults | None = None,
        seed: int = 0,
    ):
        if depth_source not in DEPTH_SOURCES:
            raise ValueError(f"FeatureDetector: depth_source must be one of {DEPTH_SOURCES}, got {depth_source!r}")
        if not marker_radius_m >= 0:
            raise ValueError(f"FeatureDetector: marker_radius_m must be >= 0, got {marker_radius_m}")
        p_WA = np.asarray(p_WA, dtype=float).reshape(-1, 3)
        n = len(p_WA)
        colors = np.asarray(marker_colors_rgb, dtype=float)
        if colors.shape[0] != n:
            raise ValueError(f"FeatureDetector: {n} markers in p_WA but {colors.shape[0]} marker colours")
        s0 = np.full(2 * n, np.nan) if initial_s is None else np.asarray(initial_s, dtype=float).reshape(-1)
        if s0.shape != (2 * n,):
            raise ValueError(f"FeatureDetector: initial_s must have {2 * n} entries, got {s0.shape}")
        super().__init__(
            fields=(
                FrameField("s", s0, held=True),
                FrameField("Z", np.full(n, np.nan), held=depth_source == "depth_image"),
                FrameField("valid", np.zeros(n)),
                FrameField("s_true", np.full(2 * n, np.nan)),
                FrameField("Z_true", np.full(n, np.nan)),
                FrameField("status", np.full(n, STATUS_CODES["missing"])),
            ),
            period_s=period_s,
            latency_s=latency_s,
            delivery_period_s=delivery_period_s,
            faults=faults,
            seed=seed,
        )
        self._p_WA = p_WA
        self._n = n
        self._colors = colors
        self._body_index = int(camera_body_index)
        self._X_BC = X_BC
        self._intr = intrinsics
        self._radius = float(marker_radius_m)
        self._depth_source = depth_source
        self._thresholds = thresholds or SegmentationThresholds()
        self._correct = bool(correct_sphere_bias)
        self._has_initial_s = initial_s is not None

        self.color_image_input: InputPort = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U())
        )
        self.depth_image_input: InputPort = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F())
        )
        self.body_poses_input: InputPort = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )

    # ------------------------------------------------------------------------------------------------------

    @property
    def num_markers(self) -> int:
        return self._n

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

    def _take_frame(self, context: Context, initializing: bool) -> tuple[np.ndarray, ...]:
        """s, Z, valid, s_true, Z_true, status of a frame taken now (the images are rendered on this Eval)."""
        t = context.get_time()
        s_true, Z_true = self.ground_truth(self.camera_pose(context))
        color = self.color_image_input.Eval(context).data
        depth = self.depth_image_input.Eval(context).data if self._depth_source == "depth_image" else None
        try:
            c, Z, det = self.measure(color, depth, Z_true)
        except ImageSizeError as e:
            raise ImageSizeError(f"FeatureDetector at t = {t:.4f} s: {e}") from None
        if initializing and not det.valid.all() and not self._has_initial_s:
            raise MarkersNotFoundError(f"FeatureDetector at t = {t:.4f} s: " + self._not_found(det, s_true, Z_true))
        if self._depth_source == "kinematics":
            Z = Z_true
        return c.reshape(-1), Z, det.valid.astype(float), s_true, Z_true, det.status_codes

    def _not_found(self, det, s_true: np.ndarray, Z_true: np.ndarray) -> str:
        """Which markers the first frame lacks, their status and the image area a whole marker would have."""
        area = expected_sphere_area_px(s_true.reshape(-1, 2), Z_true, self._radius, self._intr)
        lost = [
            f"A{k + 1} {det.status[k]} (expected {area[k]:.3g} px² at "
            f"({s_true[2 * k]:.1f}, {s_true[2 * k + 1]:.1f}) px, found {int(det.pixel_counts[k])} px)"
            for k in np.flatnonzero(~det.valid)
        ]
        w, h = self._intr.width_px, self._intr.height_px
        return (
            f"markers not found in the first frame ({w} x {h} px image, markers of radius {self._radius:g} m), so "
            "no feature for the controller: " + "; ".join(lost)
        )
