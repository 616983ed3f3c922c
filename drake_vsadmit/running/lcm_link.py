"""What both LCM processes share: the bus from the configuration, arrival records, waiting, the peer's loss.

The bus is Drake's: :func:`make_bus` applies the ``lcm`` section with ``ApplyLcmBusConfig`` (one bus,
``default``), so the simulator pumps it while it advances, and the loops of
:mod:`drake_vsadmit.running.lcm_cell` and :mod:`drake_vsadmit.running.lcm_control` pump it between ticks.
:class:`Arrivals` records the stamps of a channel's messages and the wall time each was seen: what the
real-time figures are computed from.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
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


#: A sender whose link has faults publishes on ``channel + RAW_SUFFIX``; its FaultyLink forwards to ``channel``.
RAW_SUFFIX = "__SENT"


class FaultyLink:
    """The network between one sender and the bus, for one channel: message n (n = 0, 1, ... as sent) is lost
    with ``drop_probability``, from (seed, stream, n) alone (:class:`~drake_vsadmit.model.faults.FrameDrops`), and
    the others arrive ``delay_s`` later (of the cell's time; divided by the real-time rate on the wall clock).

    It listens on ``channel + RAW_SUFFIX`` with its own DrakeLcm on the same URL and republishes on ``channel``;
    :meth:`pump` forwards what is due (the process loops call it while they wait)."""

    def __init__(self, url: str, channel: str, *, drop_probability: float, delay_s: float, seed: int, stream: int,
                 realtime_rate: float = 1.0):  # fmt: skip
        from pydrake.lcm import DrakeLcm  # noqa: PLC0415

        from drake_vsadmit.model.faults import FrameDrops  # noqa: PLC0415

        self.lcm, self.channel = DrakeLcm(url), channel
        self._drops = FrameDrops(drop_probability, seed, stream)
        self._delay_wall_s = delay_s / realtime_rate
        self._queue: deque = deque()
        self.received = self.dropped = self.forwarded = 0
        self.lcm.Subscribe(channel + RAW_SUFFIX, self._on_message)

    def _on_message(self, data: bytes) -> None:
        n, self.received = self.received, self.received + 1
        if n > 0 and self._drops.dropped(n):  # the first message, the handshake's, is never lost
            self.dropped += 1
            return
        self._queue.append((time.perf_counter() + self._delay_wall_s, data))

    def pump(self) -> None:
        self.lcm.HandleSubscriptions(0)
        now = time.perf_counter()
        while self._queue and self._queue[0][0] <= now:
            self.lcm.Publish(self.channel, self._queue.popleft()[1])
            self.forwarded += 1

    @property
    def pending(self) -> int:
        return len(self._queue)

    def counts(self) -> dict[str, int]:
        return {"sent": self.received, "dropped": self.dropped, "forwarded": self.forwarded}


def flush(lcm, watch: Arrivals, links: tuple[FaultyLink, ...], timeout_s: float = 2.0) -> None:
    """Forward what the links still hold (the delayed messages of the last ticks) before the process ends."""
    give_up = time.perf_counter() + timeout_s
    while any(link.pending for link in links) and time.perf_counter() < give_up:
        pump_until(lcm, watch, lambda: False, time.perf_counter() + 1e-3, links=links)


def pump_until(
    lcm, watch: Arrivals, done, deadline_wall_s: float, poll_s: float = 2e-5, links: tuple[FaultyLink, ...] = ()
) -> bool:
    """Handle messages until ``done()`` or the wall clock passes ``deadline_wall_s``; whether ``done()``.

    Polls (HandleSubscriptions takes whole milliseconds as its timeout) with short sleeps, and waits in
    1 ms steps while the deadline is far (0.1 ms with ``links``, whose delayed messages it forwards); ``watch``
    is polled in every round."""
    while True:
        for link in links:
            link.pump()
        lcm.HandleSubscriptions(0)
        watch.poll()  # every time: the simulator's own pump may have handled a message while it advanced
        if done():
            return True
        remaining = deadline_wall_s - time.perf_counter()
        if remaining <= 0:
            return False
        if remaining > 2e-3 and not links:
            lcm.HandleSubscriptions(1)
        else:
            time.sleep(poll_s)


def faulty_channels(config: Config, url: str | None, channels: object, field: str, *, drop_probability: float,
                    delay_s: float, stream: int) -> tuple:
    """``channels`` with its ``field`` channel sent through a :class:`FaultyLink` when the faults ask for one
    (the sender publishes on ``channel + RAW_SUFFIX``, the link republishes on ``channel``): (channels, links)."""
    if not (drop_probability or delay_s):
        return channels, ()
    channel = getattr(channels, field)
    link = FaultyLink(url or config.lcm.url, channel, drop_probability=drop_probability, delay_s=delay_s,
                      seed=config.seed, stream=stream,
                      realtime_rate=config.simulation.simulator.target_realtime_rate or 1.0)  # fmt: skip
    return dataclasses.replace(channels, **{field: channel + RAW_SUFFIX}), (link,)
