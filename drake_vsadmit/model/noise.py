"""Seeded, counter-based Gaussian noise: sample k of a stream depends only on (seed, stream, k).

Systems draw their noise from the tick index of a periodic event instead of a generator object that
carries state, so a simulation is repeatable for a seed whatever else is evaluated, re-run or logged.
"""

from __future__ import annotations

import numpy as np

#: Stream identifiers, so that sensors with the same seed draw independent noise.
CAMERA_STREAM = 1
FORCE_STREAM = 2
TORQUE_STREAM = 3
FAULT_STREAM = 4
#: The LCM links' message losses (faults.status_drop_probability, faults.command_drop_probability).
STATUS_LOSS_STREAM = 5
COMMAND_LOSS_STREAM = 6
#: The force sensor's tangential axes (a 6-axis sensor's reading along the plane).
FORCE_TANGENTIAL_STREAM = 7


class SeededNoise:
    """Standard-normal vectors of size ``dim`` indexed by a tick counter k >= 0.

    Draws are generated in chunks of ``chunk`` ticks from ``numpy.random.default_rng([seed, stream, c])``
    and cached, so sample k costs an array lookup.
    """

    def __init__(self, seed: int, stream: int, dim: int, chunk: int = 4096):
        if seed < 0 or stream < 0 or dim <= 0 or chunk <= 0:
            raise ValueError(
                f"SeededNoise needs seed >= 0, stream >= 0, dim > 0, chunk > 0; got "
                f"seed={seed}, stream={stream}, dim={dim}, chunk={chunk}"
            )
        self._key = (int(seed), int(stream))
        self._dim = dim
        self._chunk = chunk
        self._cache: dict[int, np.ndarray] = {}

    def sample(self, k: int) -> np.ndarray:
        """The standard-normal vector of tick k (a read-only view)."""
        if k < 0:
            raise ValueError(f"noise tick must be >= 0, got {k}")
        c, i = divmod(int(k), self._chunk)
        block = self._cache.get(c)
        if block is None:
            rng = np.random.default_rng([*self._key, c])
            block = rng.standard_normal((self._chunk, self._dim))
            block.flags.writeable = False
            if len(self._cache) > 64:  # long runs: keep memory bounded
                self._cache.clear()
            self._cache[c] = block
        return block[i]


def tick_index(t: float, period: float) -> int:
    """The index k of the periodic event at time t = k * period (rounded, robust to float error)."""
    return int(round(t / period))
