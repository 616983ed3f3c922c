"""Before a Dask client connects to ``--dask-scheduler``: is a Dask scheduler what answers there?

Dask's client waits for the scheduler's handshake with no bound of its own on what it reads: a TCP listener
that is not Dask (an SSH server, a web server, a port forwarder) can keep it waiting for minutes, and bytes that
are not Dask's are read as a frame length (``MemoryError: Unable to allocate 3.07 EiB``).  A Dask scheduler
greets first: on ``accept`` it writes its handshake (a length-prefixed msgpack frame holding
``pickle-protocol``) without waiting for the client.  :func:`check_dask_scheduler` opens a plain socket with a
timeout, reads what comes within ``timeout_s`` and says what answered: nothing listening, a listener that says
nothing, or the first bytes of whatever it said.  Only ``tcp://`` addresses (and bare ``host:port``) are
probed; other protocols (``tls://``, ``ucx://``) are left to Dask's own timeout.
"""

from __future__ import annotations

import socket
import struct
import time

from drake_vsadmit.config import ConfigError

#: How long the probe waits for the TCP connection and then for the scheduler's greeting [s].
PROBE_TIMEOUT_S = 5.0
#: The most a handshake may announce [bytes]: Dask's is about 60; anything beyond 1 MiB is not a handshake.
MAX_HANDSHAKE_BYTES = 1 << 20
#: A key of Dask's handshake (distributed.comm.core): its presence says the greeting is Dask's.
HANDSHAKE_KEY = b"pickle-protocol"


def split_tcp_address(address: str) -> tuple[str, int] | None:
    """(host, port) of a ``tcp://host:port`` or ``host:port`` address; None for another protocol."""
    rest = address.strip()
    if "://" in rest:
        scheme, rest = rest.split("://", 1)
        if scheme != "tcp":
            return None
    host, sep, port = rest.rpartition(":")
    if not sep or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"invalid --dask-scheduler {address!r}: allowed: tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786")
    return host.strip("[]") or "127.0.0.1", int(port)


def _shown(data: bytes) -> str:
    """The first bytes of a reply, readable in one line."""
    text = data[:40].decode("ascii", errors="replace")
    return "".join(c if c.isprintable() else "." for c in text)


def looks_like_dask_greeting(data: bytes) -> bool:
    """Whether ``data`` (the first bytes a server sent) starts like a Dask handshake: an 8-byte total length and
    a frame count, both small, and the handshake's key in the first frames."""
    if len(data) < 16:
        return False
    total, frames = struct.unpack("<QQ", data[:16])
    return 0 < total <= MAX_HANDSHAKE_BYTES and 0 < frames <= 64 and HANDSHAKE_KEY in data


def check_dask_scheduler(address: str, timeout_s: float = PROBE_TIMEOUT_S) -> None:
    """Raise ConfigError (one line saying what answered at ``address``) unless a Dask scheduler greets there."""
    where = split_tcp_address(address)
    if where is None:
        return
    host, port = where
    allowed = "allowed: the address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786"
    try:
        sock = socket.create_connection((host, port), timeout=timeout_s)
    except socket.gaierror as e:
        raise ConfigError(f"invalid --dask-scheduler {address!r}: cannot resolve {host!r} ({e.strerror})") from None
    except TimeoutError:
        raise ConfigError(
            f"invalid --dask-scheduler {address!r}: no answer to the TCP connection in {timeout_s:g} s; {allowed}"
        ) from None
    except OSError as e:
        why = e.strerror or e
        raise ConfigError(f"invalid --dask-scheduler {address!r}: cannot connect ({why}); {allowed}") from None
    data, closed = b"", False
    with sock:
        deadline = time.monotonic() + timeout_s
        while len(data) < 256 and not looks_like_dask_greeting(data):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            sock.settimeout(left)
            try:
                chunk = sock.recv(4096)
            except TimeoutError:
                break
            except OSError as e:
                raise ConfigError(f"invalid --dask-scheduler {address!r}: the connection failed ({e.strerror})") from e
            if not chunk:
                closed = True
                break
            data += chunk
    if looks_like_dask_greeting(data):
        return
    if not data and closed:
        said = "accepted the connection and closed it without a word"
    elif not data:
        said = f"accepted the connection but sent nothing in {timeout_s:g} s (a Dask scheduler greets at once)"
    else:
        said = f"answered {_shown(data)!r}, which is not a Dask scheduler's greeting"
    raise ConfigError(f"invalid --dask-scheduler {address!r}: something at {host}:{port} {said}; {allowed}")
