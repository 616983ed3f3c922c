"""The faults of a real cell as plain functions of time and of the seed (configured under ``faults:``).

The sensor and actuator blocks call these; what they decide is visible in the logs (``valid``, the frame age,
the force sensor's validity).  Every random draw is counter-based (:mod:`drake_vsadmit.model.noise`): whether frame n
is dropped depends only on (seed, FAULT_STREAM, n).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from drake_vsadmit.config import Config
from drake_vsadmit.model.noise import FAULT_STREAM, SeededNoise


def camera_can_fail(config: Config) -> bool:
    """Whether the configured camera can be late, drop frames or lose features: then the controllers get the
    camera-loss inputs ``valid`` and ``frame_time_s`` (the paper's camera never fails, and its controllers do
    not pay for inputs they would not use).  The one test of it, for the cell and the controllers."""
    f = config.faults
    return bool(config.camera.latency_s > 0 or f.camera_drop_probability > 0 or f.camera_outages_s or f.occlusions)


@dataclass(frozen=True)
class CameraFaults:
    """What goes wrong with a camera: lost frames (probability per frame), outages and occlusions (windows as in
    drake_vsadmit.config.FaultsConfig)."""

    drop_probability: float = 0.0
    outages_s: tuple[tuple[float, float], ...] = ()
    occlusions: tuple[tuple[float, float, float], ...] = ()


@dataclass(frozen=True)
class ForceFaults:
    """What goes wrong with a force sensor: a bias, a drift, dropout windows."""

    bias_N: float = 0.0
    drift_N_per_s: float = 0.0
    dropouts_s: tuple[tuple[float, float], ...] = field(default_factory=tuple)

    @property
    def any(self) -> bool:
        return bool(self.bias_N or self.drift_N_per_s or self.dropouts_s)


def in_any_window(t: float, windows: Sequence[Sequence[float]]) -> bool:
    """Whether t lies in one of the windows [start_s, duration_s] (start included, end excluded)."""
    return any(w[-2] <= t < w[-2] + w[-1] for w in windows)


def occluded_features(t: float, occlusions: Sequence[Sequence[float]], num_features: int) -> np.ndarray:
    """(N,) bool: feature k (numbered 1..N) is hidden at t by one of the occlusions [k, start_s, duration_s]."""
    hidden = np.zeros(num_features, dtype=bool)
    for k, start, duration in occlusions:
        if start <= t < start + duration:
            hidden[int(k) - 1] = True
    return hidden


def force_offset_N(t: float, bias_N: float, drift_N_per_s: float) -> float:
    """What an uncalibrated, drifting force sensor adds to the true force at t [N]."""
    return bias_N + drift_N_per_s * t


class FrameDrops:
    """Which camera frames (or, on another ``stream``, messages) are lost: frame n with probability p,
    independently, from (seed, stream, n) alone."""

    def __init__(self, probability: float, seed: int, stream: int = FAULT_STREAM):
        if not 0.0 <= probability < 1.0:
            raise ValueError(f"FrameDrops: probability must be in [0, 1), got {probability}")
        self._p = float(probability)
        self._noise = SeededNoise(seed, stream, 1)

    def dropped(self, frame_index: int) -> bool:
        if self._p == 0.0:
            return False
        z = float(self._noise.sample(frame_index)[0])
        uniform = 0.5 * math.erfc(-z / math.sqrt(2.0))  # Φ(z): a standard normal draw mapped to U(0, 1)
        return uniform < self._p
