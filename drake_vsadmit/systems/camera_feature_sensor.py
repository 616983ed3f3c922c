"""CameraFeatureSensor: the eye-in-hand camera as a sampled point-feature sensor."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from drake_vsadmit.geometry.camera import PinholeIntrinsics, visibility_violations
from drake_vsadmit.model import kernels
from drake_vsadmit.model.faults import CameraFaults, FrameDrops, in_any_window, occluded_features
from drake_vsadmit.model.noise import CAMERA_STREAM, SeededNoise, tick_index

#: RigidTransform composition without pydrake's Python-side wrapper (which reshapes vector arguments): the same
#: C++ product, without the wrapper's cost on every call.
_compose = getattr(RigidTransform.multiply, "__wrapped__", RigidTransform.multiply)


class FeatureVisibilityError(RuntimeError):
    """A feature point left the image or went behind the camera."""


class CameraFeatureSensor(LeafSystem):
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
    :class:`CameraFaults`, all drawn from the seed):

    - ``latency_s`` > 0: a frame taken at t is delivered at the first tick of ``delivery_period_s`` (the control
      period) at or after t + latency_s; the pending frames are the block's abstract state.  At initialization
      the first frame is delivered at once, as taken at -latency_s (the arm is at rest before t = 0).
    - a dropped frame (probability per frame, or inside an outage window) is never delivered: the block holds
      the last frame and its ``frame_time_s``, so the age grows;
    - an occluded feature is reported invalid and holds its last delivered value.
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
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"CameraFeatureSensor: period_s must be > 0, got {period_s}")
        if not (latency_s >= 0 and delivery_period_s > 0):
            raise ValueError(
                f"CameraFeatureSensor: latency_s >= 0 and delivery_period_s > 0 needed, got {latency_s}, "
                f"{delivery_period_s}"
            )
        if not noise_std_px >= 0:
            raise ValueError(f"CameraFeatureSensor: noise_std_px must be >= 0, got {noise_std_px}")
        self._body_index = int(body_index)
        self._X_BC = X_BC
        self._p_WA = np.ascontiguousarray(np.asarray(p_WA, dtype=float).reshape(-1, 3))
        self._intr = intrinsics
        self._camera = (
            intrinsics.focal_length_px, intrinsics.cx_px, intrinsics.cy_px, float(intrinsics.width_px),
            float(intrinsics.height_px),
        )  # fmt: skip
        self._period = float(period_s)
        self._sigma = float(noise_std_px)
        n = len(self._p_WA)
        self._s_buf, self._Z_buf = np.empty(2 * n), np.empty(n)
        self._all_valid = np.ones(n)
        self._t_buf = np.empty(1)
        self._noise = SeededNoise(seed, CAMERA_STREAM, 2 * n)
        self._poses_port = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self._latency = float(latency_s)
        self._faults = faults or CameraFaults()
        self._drops = FrameDrops(self._faults.drop_probability, seed)
        self._s = self.DeclareDiscreteState(2 * n)
        self._s_true = self.DeclareDiscreteState(2 * n)
        self._Z = self.DeclareDiscreteState(n)
        self._valid = self.DeclareDiscreteState(np.ones(n))
        self._frame_time = self.DeclareDiscreteState(np.array([-self._latency]))
        self.DeclareStateOutputPort("s", self._s)
        self.DeclareStateOutputPort("s_true", self._s_true)
        self.DeclareStateOutputPort("Z", self._Z)
        self.DeclareStateOutputPort("valid", self._valid)
        self.DeclareStateOutputPort("frame_time_s", self._frame_time)
        if self._latency == 0.0:  # a frame is the held output from its sample on (the paper's camera)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._sample)
            self.DeclareInitializationDiscreteUpdateEvent(self._sample_first)
        else:  # frames wait in a ring buffer (discrete state) until they arrive
            self._delivery_period = float(delivery_period_s)
            # Rows [t, s (2N), s_true (2N), Z (N)]; as many as can be in flight, and two to spare.
            self._width = 1 + 5 * n
            self._capacity = int(np.ceil((self._latency + self._delivery_period) / self._period)) + 2
            self._ring = self.DeclareDiscreteState(self._capacity * self._width)
            self._ring_index = self.DeclareDiscreteState(2)  # [head, count]
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._enqueue)
            self.DeclarePeriodicDiscreteUpdateEvent(self._delivery_period, 0.0, self._deliver)
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize_delayed)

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

    def _frame(self, context: Context) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s (with noise), s_true, Z of a frame taken now (arrays the next call overwrites)."""
        X_WC = self.camera_pose(context)
        s_true, Z = self._s_buf, self._Z_buf
        if not kernels.camera_measure(X_WC.GetAsMatrix34(), self._p_WA, *self._camera, s_true, Z):
            t = context.get_time()
            problems = visibility_violations(s_true, Z, self._intr)
            raise FeatureVisibilityError(
                f"CameraFeatureSensor at t = {t:.4f} s (camera at {np.round(X_WC.translation(), 4).tolist()} m in "
                "world): " + "; ".join(problems)
            )
        s = s_true
        if self._sigma > 0.0:
            s = s_true + self._sigma * self._noise.sample(tick_index(context.get_time(), self._period))
        return s, s_true, Z

    def _lost(self, t: float, initializing: bool) -> bool:
        """Whether the frame of time t never arrives (a dropped frame, an outage; never the first one)."""
        if initializing:
            return False
        f = self._faults
        return self._drops.dropped(tick_index(t, self._period)) or in_any_window(t, f.outages_s)

    def _hold_hidden(self, t: float, s: np.ndarray, s_true: np.ndarray, Z: np.ndarray, held: tuple) -> tuple:
        """The frame with occluded features replaced by their held values, and its validity."""
        hidden = occluded_features(t, self._faults.occlusions, len(Z))
        if not hidden.any():
            return s, s_true, Z, self._all_valid
        s, s_true, Z = s.copy(), s_true.copy(), Z.copy()
        rows = np.repeat(hidden, 2)
        s[rows], s_true[rows], Z[hidden] = held[0][rows], held[1][rows], held[2][hidden]
        return s, s_true, Z, (~hidden).astype(float)

    def _sample_first(self, context: Context, discrete_state: DiscreteValues) -> None:
        self._sample(context, discrete_state, initializing=True)

    def _sample(self, context: Context, discrete_state: DiscreteValues, initializing: bool = False) -> None:
        t = context.get_time()
        if not self.has_faults:  # the paper's camera: every frame, every feature
            s, s_true, Z = self._frame(context)
            discrete_state.set_value(self._s, s)
            discrete_state.set_value(self._s_true, s_true)
            discrete_state.set_value(self._Z, Z)
            self._t_buf[0] = t
            discrete_state.set_value(self._frame_time, self._t_buf)
            return
        if self._lost(t, initializing):
            return  # no new frame: hold the last one
        held = tuple(context.get_discrete_state(i).value() for i in (self._s, self._s_true, self._Z))
        s, s_true, Z, valid = self._hold_hidden(t, *self._frame(context), held)
        discrete_state.set_value(self._s, s)
        discrete_state.set_value(self._s_true, s_true)
        discrete_state.set_value(self._Z, Z)
        discrete_state.set_value(self._valid, valid)
        discrete_state.set_value(self._frame_time, np.array([t]))

    @property
    def has_faults(self) -> bool:
        f = self._faults
        return bool(f.drop_probability > 0 or f.outages_s or f.occlusions)

    def _set_delivered(self, d: DiscreteValues, t_frame: float, s, s_true, Z, valid) -> None:
        d.set_value(self._s, s)
        d.set_value(self._s_true, s_true)
        d.set_value(self._Z, Z)
        d.set_value(self._valid, valid)
        self._t_buf[0] = t_frame
        d.set_value(self._frame_time, self._t_buf)

    def _initialize_delayed(self, context: Context, d: DiscreteValues) -> None:
        s, s_true, Z = self._frame(context)
        self._set_delivered(d, -self._latency, s, s_true, Z, self._all_valid)
        d.set_value(self._ring_index, np.zeros(2))

    # The two periodic events of one instant write into the same output ``d`` one after the other (Drake
    # dispatches a system's simultaneous discrete updates on one DiscreteValues); the ring is read from ``d``.
    def _enqueue(self, context: Context, d: DiscreteValues) -> None:
        t = context.get_time()
        if self._lost(t, initializing=False):
            return
        s, s_true, Z = self._frame(context)
        head, count = (int(x) for x in d.get_value(int(self._ring_index)))
        ring = d.get_mutable_value(int(self._ring)).reshape(self._capacity, self._width)
        if count == self._capacity:  # cannot happen with the capacity above; the oldest would go
            head, count = (head + 1) % self._capacity, count - 1
        n2 = len(s)
        row = ring[(head + count) % self._capacity]
        row[0], row[1 : 1 + n2], row[1 + n2 : 1 + 2 * n2], row[1 + 2 * n2 :] = t, s, s_true, Z
        d.get_mutable_value(int(self._ring_index))[:] = (head, count + 1)

    def _deliver(self, context: Context, d: DiscreteValues) -> None:
        t = context.get_time()
        head, count = (int(x) for x in d.get_value(int(self._ring_index)))
        ring = d.get_value(int(self._ring)).reshape(self._capacity, self._width)
        newest = None
        # Frames that have arrived by this tick (a small tolerance for the float grid of both clocks).
        while count and ring[head, 0] + self._latency <= t + 1e-9:
            newest = ring[head].copy()
            head, count = (head + 1) % self._capacity, count - 1
        if newest is None:
            return
        n2 = 2 * len(self._Z_buf)
        t_frame, s, s_true, Z = newest[0], newest[1 : 1 + n2], newest[1 + n2 : 1 + 2 * n2], newest[1 + 2 * n2 :]
        held = tuple(d.get_value(int(i)).copy() for i in (self._s, self._s_true, self._Z))
        s, s_true, Z, valid = self._hold_hidden(t_frame, s, s_true, Z, held)
        self._set_delivered(d, t_frame, s, s_true, Z, valid)
        d.get_mutable_value(int(self._ring_index))[:] = (head, count)
