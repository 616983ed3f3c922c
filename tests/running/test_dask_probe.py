"""The --dask-scheduler probe against real listeners on 127.0.0.1: silent, chatty, closed, and a real scheduler."""

from __future__ import annotations

import asyncio
import socket
import threading
import time

import pytest

from drake_vsadmit.config import ConfigError
from drake_vsadmit.running.dask_probe import check_dask_scheduler, looks_like_dask_greeting, split_tcp_address


class _Listener:
    """A TCP server on 127.0.0.1 that is not Dask: on each connection it sends ``reply`` (None: nothing, it
    just holds the connection open) and, with ``close``, hangs up."""

    def __init__(self, reply: bytes | None, close: bool = False) -> None:
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.reply, self.close = reply, close
        self._held: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            if self.reply:
                conn.sendall(self.reply)
            if self.close:
                conn.close()
            else:
                self._held.append(conn)

    def stop(self) -> None:
        self.sock.close()
        for c in self._held:
            c.close()


@pytest.mark.parametrize(
    ("reply", "close", "said"),
    [
        (None, False, "accepted the connection but sent nothing in 1 s"),
        (b"SSH-2.0-OpenSSH_9.2p1 Debian\r\n", False, "answered 'SSH-2.0-OpenSSH_9.2p1 Debian..'"),
        (b"\xff" * 64, False, "which is not a Dask scheduler's greeting"),  # a huge "frame length" for Dask
        (None, True, "accepted the connection and closed it without a word"),
    ],
    ids=["silent", "ssh", "garbage", "hangs up"],
)
def test_a_listener_that_is_not_dask_fails_in_seconds_saying_what_answered(reply, close, said):
    listener = _Listener(reply, close)
    try:
        start = time.monotonic()
        with pytest.raises(ConfigError) as e:
            check_dask_scheduler(f"tcp://127.0.0.1:{listener.port}", timeout_s=1.0)
        assert time.monotonic() - start < 3.0
        assert said in str(e.value) and f"127.0.0.1:{listener.port}" in str(e.value)
    finally:
        listener.stop()


def test_nothing_listening_and_malformed_addresses():
    with socket.create_server(("127.0.0.1", 0)) as s:
        port = s.getsockname()[1]  # closed on leaving: nothing listens there afterwards
    with pytest.raises(ConfigError, match="Connection refused"):
        check_dask_scheduler(f"tcp://127.0.0.1:{port}", timeout_s=1.0)
    for bad in ("tcp://127.0.0.1", "127.0.0.1:http", "tcp://h:70000"):
        with pytest.raises(ConfigError, match="allowed: tcp://HOST:PORT"):
            split_tcp_address(bad)
    assert split_tcp_address("tls://h:1") is None and split_tcp_address("h:8786") == ("h", 8786)


def test_a_real_scheduler_passes():
    from distributed import Scheduler  # noqa: PLC0415

    async def probe() -> bytes:
        async with Scheduler(host="127.0.0.1", port=0, dashboard_address=None) as scheduler:
            await asyncio.get_running_loop().run_in_executor(None, check_dask_scheduler, scheduler.address, 5.0)
            host, port = scheduler.address.removeprefix("tcp://").split(":")
            reader, writer = await asyncio.open_connection(host, int(port))
            data = await asyncio.wait_for(reader.read(256), 5)
            writer.close()
            return data

    assert looks_like_dask_greeting(asyncio.run(probe()))
