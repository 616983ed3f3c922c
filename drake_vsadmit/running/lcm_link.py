"""What both LCM processes share: the bus from the configuration, arrival records, waiting, the peer's loss.

The bus is Drake's: :func:`make_bus` applies the ``lcm`` section with ``ApplyLcmBusConfig`` (one bus,
``default``), so the simulator pumps it while it advances, and the loops of
:mod:`drake_vsadmit.running.lcm_cell` and :mod:`drake_vsadmit.running.lcm_control` pump it between ticks.
:class:`Arrivals` records the stamps of a channel's messages and the wall time each was seen: what the
real-time figures are computed from.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.lcm import DrakeLcmInterface, DrakeLcmParams
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import ApplyLcmBusConfig

from drake_vsadmit.config import Config


class PeerGoneError(RuntimeError):
    """The other process sent nothing for longer than the configured timeout."""


def make_bus(builder: DiagramBuilder, config: Config, url: str | None, who: str) -> DrakeLcmInterface:
    """The configuration's LCM bus (``url`` overrides ``lcm.url``) added to ``builder`` by ApplyLcmBusConfig."""
    params = DrakeLcmParams()
    params.lcm_url = url or config.lcm.url
    buses = ApplyLcmBusConfig({"default": params}, builder)
    return buses.Find(who, "default")


@dataclass
class Arrivals:
    """The stamps of one channel as they arrive, read off its Drake subscriber and the receiver's time output
    (pydrake's bus of ApplyLcmBusConfig takes no Python subscriptions): each :meth:`poll` makes the subscriber
    take its newest message and records the stamp [s] and the wall time (``time.perf_counter``) when it changed.
    Two messages between polls are seen as one (the newer)."""

    subscriber: object
    stamp_port: object
    root_context: object
    stamps_s: list[float] = field(default_factory=list)
    walls_s: list[float] = field(default_factory=list)
    _last: float | None = None

    def __post_init__(self) -> None:
        self._last = self._read()  # the subscriber's default message: not an arrival

    def _read(self) -> float:
        self.subscriber.ExecuteForcedEvents(self.subscriber.GetMyMutableContextFromRoot(self.root_context), False)
        port = self.stamp_port
        return float(port.Eval(port.get_system().GetMyContextFromRoot(self.root_context))[0])

    def poll(self) -> bool:
        """Whether a message with a new stamp arrived since the last poll."""
        stamp = self._read()
        if stamp == self._last:
            return False
        self._last = stamp
        self.stamps_s.append(stamp)
        self.walls_s.append(time.perf_counter())
        return True

    @property
    def count(self) -> int:
        return len(self.stamps_s)

    @property
    def newest_s(self) -> float:
        """The newest stamp seen [s] (-inf before the first): of the last few, as UDP may reorder."""
        return max(self.stamps_s[-8:]) if self.stamps_s else -math.inf

    def seen(self, t_s: float) -> bool:
        """Whether a message stamped t_s or later arrived."""
        return self.newest_s >= t_s

    def arrays(self) -> dict[str, np.ndarray]:
        return {"stamp_s": np.array(self.stamps_s), "wall_s": np.array(self.walls_s)}


def pump_until(lcm, watch: Arrivals, done, deadline_wall_s: float, poll_s: float = 2e-5) -> bool:
    """Handle messages until ``done()`` or the wall clock passes ``deadline_wall_s``; whether ``done()``.

    Polls (HandleSubscriptions takes whole milliseconds as its timeout) with short sleeps, and waits in
    1 ms steps while the deadline is far; ``watch`` is polled in every round."""
    while True:
        lcm.HandleSubscriptions(0)
        watch.poll()  # every time: the simulator's own pump may have handled a message while it advanced
        if done():
            return True
        remaining = deadline_wall_s - time.perf_counter()
        if remaining <= 0:
            return False
        if remaining > 2e-3:
            lcm.HandleSubscriptions(1)
        else:
            time.sleep(poll_s)
