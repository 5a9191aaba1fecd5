"""Non-blocking writes for byte streams (TCP, serial): whole packets or nothing.

A MAVLink stream must never carry half a packet followed by another, so what the kernel
does not take at once is kept (up to a cap) and written on the next flush; past the cap
new packets are dropped whole, as a saturated radio drops them.
"""
from __future__ import annotations

from typing import Callable

MAX_PENDING_BYTES = 64 * 1024


class StreamWriter:
    """Buffer for one stream; `write_some(data) -> bytes written` does the system call."""

    def __init__(self, write_some: Callable[[bytes], int], cap: int = MAX_PENDING_BYTES):
        self._write_some = write_some
        self._cap = cap
        self._pending = bytearray()
        self.dropped = 0          # bytes of whole packets dropped
        self.written = 0

    @property
    def pending(self) -> int:
        return len(self._pending)

    def write(self, packet: bytes) -> None:
        if self._pending:
            self.flush()
        if self._pending:
            if len(self._pending) + len(packet) > self._cap:
                self.dropped += len(packet)
            else:
                self._pending += packet
            return
        n = self._write_some(packet)
        self.written += n
        if n < len(packet):
            self._pending += packet[n:]

    def flush(self) -> None:
        if not self._pending:
            return
        n = self._write_some(bytes(self._pending))
        self.written += n
        del self._pending[:n]
