"""CameraFeatureSensor: the eye-in-hand camera as a sampled point-feature sensor."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context

from drake_vsadmit.geometry.camera import PinholeIntrinsics, visibility_violations
from drake_vsadmit.model import kernels
from drake_vsadmit.model.faults import CameraFaults, occluded_features
from drake_vsadmit.model.noise import CAMERA_STREAM, SeededNoise, tick_index
from drake_vsadmit.systems.frame_delivery import FrameDelivery, FrameField

#: RigidTransform composition without pydrake's Python-side wrapper (which reshapes vector arguments): the same
#: C++ product, without the wrapper's cost on every call.
_compose = getattr(RigidTransform.multiply, "__wrapped__", RigidTransform.multiply)


class FeatureVisibilityError(RuntimeError):
    """A feature point left the image or went behind the camera."""


class CameraFeatureSensor(FrameDelivery):
    """Pinhole projection of world point features from the pose of a camera frame on a plant body.

    .. pydrake_system::

        name: CameraFeatureSensor
        input_ports:
        - body_poses
        output_ports:
        - s
        - s_true
        - Z
        - valid
        - frame_time_s

    ``body_poses`` is a MultibodyPlant's body-poses port (std::vector<RigidTransform>).  Every
    ``period_s`` (and at initialization) the sensor computes X_WC = X_WB X_BC, the camera-frame points
    p_CP, the noise-free features ``s_true`` (2N, px; paper eq. 6 uses these), the depths ``Z`` (N, m;
    from the kinematics, "all transforms perfectly known") and the measured features ``s`` = s_true +
    sigma N(0, 1) (2N, px), and holds them until the next sample: a measurement reaches a discrete
    controller one sample after it is taken.  Noise is drawn from (seed, tick), so runs repeat exactly.

    A point behind the camera or outside the image stops the run with :class:`FeatureVisibilityError`
    naming the point, the time and where it was.

    ``valid`` (N; 1 or 0) says which features the held frame saw, ``frame_time_s`` (1, s) when that frame was
    taken: a controller's feature age is t - frame_time_s.  Latency and faults (``faults``, a
    :class:`CameraFaults`, all drawn from the seed) follow the delivery rule of
    :class:`~drake_vsadmit.systems.frame_delivery.FrameDelivery`, which this sensor shares with the rendered
    camera's detector: ``latency_s`` > 0 delays each frame to the first tick of ``delivery_period_s`` at or after
    t + latency_s; a dropped frame, or one in an outage, is never taken (the outputs and ``frame_time_s`` hold);
    a feature occluded at the frame's time is reported invalid and holds its last delivered ``s``, ``s_true``
    and ``Z``.  The first frame sees every feature.
    """

    def __init__(
        self,
        *,
        body_index: int,
        X_BC: RigidTransform,
        p_WA: np.ndarray,
        intrinsics: PinholeIntrinsics,
        period_s: float = 1e-3,
        noise_std_px: float = 0.0,
        seed: int = 0,
        latency_s: float = 0.0,
        delivery_period_s: float = 1e-3,
        faults: CameraFaults | None = None,
    ):
        if not noise_std_px >= 0:
            raise ValueError(f"CameraFeatureSensor: noise_std_px must be >= 0, got {noise_std_px}")
        n = len(np.asarray(p_WA).reshape(-1, 3))
        super().__init__(
            fields=(
                FrameField("s", np.zeros(2 * n), held=True),
                FrameField("s_true", np.zeros(2 * n), held=True),
                FrameField("Z", np.zeros(n), held=True),
                FrameField("valid", np.ones(n)),
            ),
            period_s=period_s,
            latency_s=latency_s,
            delivery_period_s=delivery_period_s,
            faults=faults,
            seed=seed,
        )
        self._body_index = int(body_index)
        self._X_BC = X_BC
        self._p_WA = np.ascontiguousarray(np.asarray(p_WA, dtype=float).reshape(-1, 3))
        self._intr = intrinsics
        self._camera = (
            intrinsics.focal_length_px, intrinsics.cx_px, intrinsics.cy_px, float(intrinsics.width_px),
            float(intrinsics.height_px),
        )  # fmt: skip
        self._sigma = float(noise_std_px)
        self._s_buf, self._Z_buf = np.empty(2 * n), np.empty(n)
        self._all_valid = np.ones(n)
        self._noise = SeededNoise(seed, CAMERA_STREAM, 2 * n)
        self._poses_port = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))

    def camera_pose(self, context: Context) -> RigidTransform:
        """X_WC from the body poses input."""
        X_WB = self._poses_port.Eval(context)[self._body_index]
        return _compose(X_WB, self._X_BC)

    def measure(self, X_WC: RigidTransform) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free features s (2N, px) and depths Z (N, m) seen from camera pose X_WC (NaN features for
        points behind the camera): points_in_camera and project of drake_vsadmit.geometry.camera, compiled."""
        s, Z = np.empty_like(self._s_buf), np.empty_like(self._Z_buf)
        kernels.camera_measure(X_WC.GetAsMatrix34(), self._p_WA, *self._camera, s, Z)
        return s, Z

    def _take_frame(self, context: Context, initializing: bool) -> tuple[np.ndarray, ...]:
        """s (with noise), s_true, Z, valid of a frame taken now (arrays the next call overwrites)."""
        X_WC = self.camera_pose(context)
        s_true, Z = self._s_buf, self._Z_buf
        t = context.get_time()
        if not kernels.camera_measure(X_WC.GetAsMatrix34(), self._p_WA, *self._camera, s_true, Z):
            problems = visibility_violations(s_true, Z, self._intr)
            raise FeatureVisibilityError(
                f"CameraFeatureSensor at t = {t:.4f} s (camera at {np.round(X_WC.translation(), 4).tolist()} m in "
                "world): " + "; ".join(problems)
            )
        s = s_true
        if self._sigma > 0.0:
            s = s_true + self._sigma * self._noise.sample(tick_index(t, self.period_s))
        valid = self._all_valid
        if self.faults.occlusions and not initializing:  # the first frame sees every feature
            valid = (~occluded_features(t, self.faults.occlusions, len(Z))).astype(float)
        return s, s_true, Z, valid
