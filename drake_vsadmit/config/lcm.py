"""The ``lcm`` section: the bus, the channels and the timing of the two processes (docs/deploy.md).

Used only by ``vsadmit cell`` and ``vsadmit control``; a one-process run (``vsadmit run``) ignores it.
"""

import ipaddress
from dataclasses import dataclass

from drake_vsadmit.config.checks import nonnegative, positive, require

#: The providers of LCM's URLs (provider://address?options); LCM takes any other string without a word and
#: then hears nothing, so that the two processes wait for each other until their start timeout.
LCM_PROVIDERS = ("udpm", "mpudpm", "memq", "file", "tcpq")


def check_lcm_url(name: str, url: str) -> None:
    """ConfigError naming ``name`` unless ``url`` is of one of LCM_PROVIDERS, and for UDP multicast (udpm,
    mpudpm) unless its address is an IPv4 multicast group and its port one of 1..65535: LCM takes any other
    address without a word too (udpm://300.1.1.1:1 waited its start timeout, then blamed the other process)."""
    provider = url.split("://", 1)[0] if isinstance(url, str) and "://" in url else None
    allowed = f"an LCM URL, provider://address with a provider of {list(LCM_PROVIDERS)}"
    require(provider in LCM_PROVIDERS, name, url, allowed)
    if provider not in ("udpm", "mpudpm"):
        return
    address = url.split("://", 1)[1].split("?", 1)[0]
    if not address:  # LCM's default group and port
        return
    host, _, port = address.rpartition(":")
    try:
        group_ok = ipaddress.IPv4Address(host).is_multicast
    except ValueError:
        group_ok = False
    port_ok = port.isdigit() and 1 <= int(port) <= 65535
    require(group_ok and port_ok, name, url, f"{provider}://GROUP:PORT with GROUP an IPv4 multicast address "
            "(224.0.0.0 to 239.255.255.255) and PORT in 1..65535, e.g. udpm://239.255.76.67:7667?ttl=0")  # fmt: skip


@dataclass
class LcmConfig:
    """The LCM bus the cell and the controller meet on, and how long each waits for the other."""

    #: The bus (Drake's default: UDP multicast on this host only, ttl=0); ``--lcm-url`` overrides it.
    url: str = "udpm://239.255.76.67:7667?ttl=0"
    status_channel: str = "VSADMIT_STATUS"
    command_channel: str = "VSADMIT_COMMAND"
    wrench_channel: str = "VSADMIT_WRENCH"
    features_channel: str = "VSADMIT_FEATURES"
    #: The cell's watchdog: a command older than this [s] makes the driver hold the arm (gravity compensation
    #: plus joint damping), as drake-iiwa-driver does after 50 ms and drake-franka-driver after 100 ms.
    command_expiry_s: float = 0.05
    #: The hold's joint damping D [Nm s/rad], the same for every joint: τ_hold = g(q) - D v.
    hold_damping_Nm_s_per_rad: float = 2.0
    #: In real time, how long after a tick's status the cell waits for the command of that tick [s] before it
    #: simulates the period with the newest command it has (libfranka gives the user's loop about 300 µs).
    command_wait_s: float = 3e-4
    #: How long each process waits for the other to start [s].
    start_timeout_s: float = 30.0
    #: After the start: no message from the other process for this long [s] means it is gone (the controller
    #: then stops with exit 1; the cell, in lockstep, too; in real time the cell's driver holds the arm).
    peer_timeout_s: float = 1.0

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        for name in ("url", "status_channel", "command_channel", "wrench_channel", "features_channel"):
            value = getattr(self, name)
            require(isinstance(value, str) and bool(value), f"lcm.{name}", value, "a non-empty string")
        check_lcm_url("lcm.url", self.url)
        channels = [self.status_channel, self.command_channel, self.wrench_channel, self.features_channel]
        require(len(set(channels)) == 4, "lcm.*_channel", channels, "four different channel names")
        for name in ("command_expiry_s", "command_wait_s", "start_timeout_s", "peer_timeout_s"):
            positive(f"lcm.{name}", getattr(self, name))
        nonnegative("lcm.hold_damping_Nm_s_per_rad", self.hold_damping_Nm_s_per_rad)
