"""`MemoryLink`: a link with no socket, for a client in the same process (the lockstep
connection, mavquad/api/lockstep.py).

It is a stream link with exactly one peer, connected from the start (as a serial port or a
TCP client is): bytes the client writes are queued with `feed()` and decoded by the peer's
`Channel` when the runtime reads them (pymavlink's parser: CRC, signing and sequence checks
as on a wire), and every packet the vehicle sends is appended, packed, to `outbox`.  Nothing
blocks and there is nothing to select on: the host calls `read(self)` itself.
"""
from __future__ import annotations

from typing import Hashable

from mavquad.transports.base import Link, Received
from mavquad.transports.url import LinkSpec

PEER = "client"           # the one peer's key


class MemoryLink(Link):
    stream = True

    def __init__(self, sysid: int, link_id: int = 0):
        super().__init__(LinkSpec(kind="memory", url="memory:"), sysid, link_id)
        self._inbox: list[bytes] = []
        self.outbox = bytearray()          # packed output, the client takes it from here
        self._add_peer(PEER)

    def feed(self, data: bytes) -> None:
        """Bytes from the client, decoded at the runtime's next `read()`."""
        if data:
            self._inbox.append(bytes(data))

    @property
    def pending(self) -> bool:
        return bool(self._inbox)

    def fds(self) -> list:
        return []                         # nothing to select on

    def read(self, fd=None) -> list[Received]:
        if not self._inbox:
            return []
        data = b"".join(self._inbox)
        self._inbox.clear()
        msgs, errors = self._channels[PEER].decode(data)
        return [Received(PEER, msgs, errors)]

    def _write(self, key: Hashable, data: bytes) -> None:
        self.outbox += data
        self.bytes_out += len(data)

    def describe(self) -> str:
        return "memory:"

    def close(self) -> None:
        self._inbox.clear()
