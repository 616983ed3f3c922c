"""FrameDelivery: the rule by which a sampled feature camera's frames reach the controller.

Both feature cameras derive from :class:`FrameDelivery`: the analytic
:class:`~drake_vsadmit.systems.camera_feature_sensor.CameraFeatureSensor` and the rendered camera's
:class:`~drake_vsadmit.systems.feature_detector.FeatureDetector`.  Each says how it takes a frame (its
``_take_frame``); this class says which frames the controller gets and when, so that a controller sees the same
``valid`` and ``frame_time_s`` from either camera.  The rule (docs/modelling.md, "Sampling and latency" and
"Faults"):

- a frame is taken every ``period_s`` from t = 0 (and at initialization);
- with ``latency_s`` = L > 0, a frame taken at t is delivered at the first tick of ``delivery_period_s`` (the
  control period) at or after t + L; the frames in flight wait in a ring buffer in discrete state.  With L = 0 it
  is the held output from its sample on;
- a frame that is dropped (probability per frame, drawn from (seed, frame index)) or falls in an outage window is
  never taken: the outputs and ``frame_time_s`` hold, so the feature age t - frame_time_s grows;
- a feature the delivered frame reports invalid (``valid`` = 0: occluded, or not found by a detector) keeps its
  last delivered value in the fields marked ``held``;
- the first frame (initialization) is never lost; it is delivered at once, as taken at -L (the arm is at rest
  before t = 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from drake_vsadmit.model.faults import CameraFaults, FrameDrops, in_any_window
from drake_vsadmit.model.noise import tick_index

#: Tolerance [s] for "arrived by this tick": the camera's and the controller's clocks are both float grids.
ARRIVAL_TOLERANCE_S = 1e-9


@dataclass(frozen=True)
class FrameField:
    """One output of a feature camera: its port name, initial value and whether an invalid feature holds it."""

    name: str
    initial: np.ndarray
    #: True: the entries of a feature the frame reports invalid keep their last delivered value.
    held: bool = False


def hold_invalid_features(new: np.ndarray, last: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """``new`` with the entries of invalid features (valid[k] <= 0.5) taken from ``last``; each feature owns
    len(new) / len(valid) consecutive entries (2 for image points [u, v], 1 for depths)."""
    hidden = np.repeat(np.asarray(valid) <= 0.5, len(new) // len(valid))
    if not hidden.any():
        return new
    out = np.array(new, dtype=float)
    out[hidden] = last[hidden]
    return out


class FrameDelivery(LeafSystem):
    """Base of the feature cameras: sampling, latency, lost frames and held features (module docstring).

    A subclass passes its output fields (one of them named ``valid``, N entries of 1.0 or 0.0) and implements
    ``_take_frame(context, initializing)``, which returns the frame taken now, one array per field in order.  The
    outputs are the fields, then ``frame_time_s`` (1, s: when the delivered frame was taken).
    """

    def __init__(
        self,
        *,
        fields: Sequence[FrameField],
        period_s: float,
        latency_s: float = 0.0,
        delivery_period_s: float = 1e-3,
        faults: CameraFaults | None = None,
        seed: int = 0,
    ):
        super().__init__()
        name = type(self).__name__
        if not period_s > 0:
            raise ValueError(f"{name}: period_s must be > 0, got {period_s}")
        if not (latency_s >= 0 and delivery_period_s > 0):
            raise ValueError(
                f"{name}: latency_s >= 0 and delivery_period_s > 0 needed, got {latency_s}, {delivery_period_s}"
            )
        names = [f.name for f in fields]
        if names.count("valid") != 1:
            raise ValueError(f"{name}: exactly one field must be named 'valid', got {names}")
        self._fields = tuple(fields)
        self._valid_index = names.index("valid")
        self._period = float(period_s)
        self._latency = float(latency_s)
        self._faults = faults or CameraFaults()
        self._drops = FrameDrops(self._faults.drop_probability, seed)
        self._can_lose = bool(self._faults.drop_probability > 0 or self._faults.outages_s)
        self._states = [self.DeclareDiscreteState(np.asarray(f.initial, dtype=float)) for f in self._fields]
        self._frame_time = self.DeclareDiscreteState(np.array([-self._latency]))
        for f, state in zip(self._fields, self._states, strict=True):
            self.DeclareStateOutputPort(f.name, state)
        self.DeclareStateOutputPort("frame_time_s", self._frame_time)
        self._t_buf = np.empty(1)
        if self._latency == 0.0:
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._sample)
            self.DeclareInitializationDiscreteUpdateEvent(self._sample_first)
            return
        # Frames in flight: rows [t, field 1, field 2, ...]; as many as can be in flight, and two to spare.
        self._delivery_period = float(delivery_period_s)
        self._offsets = np.cumsum([1] + [len(f.initial) for f in self._fields])
        self._width = int(self._offsets[-1])
        self._capacity = int(np.ceil((self._latency + self._delivery_period) / self._period)) + 2
        self._ring = self.DeclareDiscreteState(self._capacity * self._width)
        self._ring_index = self.DeclareDiscreteState(2)  # [head, count]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._enqueue)
        self.DeclarePeriodicDiscreteUpdateEvent(self._delivery_period, 0.0, self._deliver)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize_delayed)

    # What a subclass provides ------------------------------------------------------------------------------

    def _take_frame(self, context: Context, initializing: bool) -> tuple[np.ndarray, ...]:
        raise NotImplementedError

    # ------------------------------------------------------------------------------------------------------

    @property
    def period_s(self) -> float:
        return self._period

    @property
    def latency_s(self) -> float:
        return self._latency

    @property
    def faults(self) -> CameraFaults:
        return self._faults

    def frame_lost(self, t: float) -> bool:
        """Whether the frame of time t is never taken (dropped, or in an outage window)."""
        if not self._can_lose:
            return False
        return self._drops.dropped(tick_index(t, self._period)) or in_any_window(t, self._faults.outages_s)

    def _set_delivered(self, d: DiscreteValues, t_frame: float, frame: Sequence[np.ndarray]) -> None:
        """Write a frame to the outputs, invalid features holding their last delivered values."""
        valid = frame[self._valid_index]
        all_valid = bool(np.min(valid) > 0.5)
        for f, state, value in zip(self._fields, self._states, frame, strict=True):
            held = f.held and not all_valid
            d.set_value(state, hold_invalid_features(value, d.get_value(int(state)), valid) if held else value)
        self._t_buf[0] = t_frame
        d.set_value(self._frame_time, self._t_buf)

    def _sample_first(self, context: Context, d: DiscreteValues) -> None:
        self._set_delivered(d, context.get_time(), self._take_frame(context, True))

    def _sample(self, context: Context, d: DiscreteValues) -> None:
        t = context.get_time()
        if self.frame_lost(t):
            return  # no new frame: hold the last one
        self._set_delivered(d, t, self._take_frame(context, False))

    def _initialize_delayed(self, context: Context, d: DiscreteValues) -> None:
        self._set_delivered(d, -self._latency, self._take_frame(context, True))
        d.set_value(self._ring_index, np.zeros(2))

    # The two periodic events of one instant write into the same output ``d`` one after the other (Drake
    # dispatches a system's simultaneous discrete updates on one DiscreteValues); the ring is read from ``d``.
    def _enqueue(self, context: Context, d: DiscreteValues) -> None:
        t = context.get_time()
        if self.frame_lost(t):
            return
        frame = self._take_frame(context, False)
        head, count = (int(x) for x in d.get_value(int(self._ring_index)))
        ring = d.get_mutable_value(int(self._ring)).reshape(self._capacity, self._width)
        if count == self._capacity:  # cannot happen with the capacity above; the oldest would go
            head, count = (head + 1) % self._capacity, count - 1
        row = ring[(head + count) % self._capacity]
        row[0] = t
        for value, start, stop in zip(frame, self._offsets[:-1], self._offsets[1:], strict=True):
            row[start:stop] = value
        d.get_mutable_value(int(self._ring_index))[:] = (head, count + 1)

    def _deliver(self, context: Context, d: DiscreteValues) -> None:
        t = context.get_time()
        head, count = (int(x) for x in d.get_value(int(self._ring_index)))
        ring = d.get_value(int(self._ring)).reshape(self._capacity, self._width)
        newest = None
        while count and ring[head, 0] + self._latency <= t + ARRIVAL_TOLERANCE_S:  # arrived by this tick
            newest = ring[head].copy()
            head, count = (head + 1) % self._capacity, count - 1
        if newest is None:
            return
        frame = [newest[start:stop] for start, stop in zip(self._offsets[:-1], self._offsets[1:], strict=True)]
        self._set_delivered(d, newest[0], frame)
        d.get_mutable_value(int(self._ring_index))[:] = (head, count)
