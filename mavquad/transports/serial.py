"""Serial links through pyserial (`/dev/ttyUSB0,57600`, `serial:/dev/ttyUSB0:57600`).

pyserial opens and configures the port (raw mode, baud rate); reads and writes then go to
its file descriptor directly, because pyserial's zero-timeout write spins on EAGAIN and
the run loop must never block. One peer: whatever sits on the other end of the wire.
If the device goes away (USB unplugged, pty closed) the link goes quiet instead of failing.
"""
from __future__ import annotations

import os
from typing import Hashable

import serial as pyserial

from mavquad.transports.base import Link, LinkError, Received
from mavquad.transports.stream import StreamWriter
from mavquad.transports.url import LinkSpec

_PEER = "serial"
_READ_BYTES = 4096


class SerialLink(Link):
    stream = True

    def __init__(self, spec: LinkSpec, sysid: int, link_id: int = 0):
        super().__init__(spec, sysid, link_id)
        url = spec.url or str(spec)
        try:
            self.port = pyserial.Serial(spec.device, spec.baud, timeout=0, write_timeout=0,
                                        exclusive=True)
        except (pyserial.SerialException, OSError, ValueError) as e:
            reason = getattr(e, "strerror", None)
            if isinstance(e, pyserial.SerialException) and e.errno is not None:
                reason = os.strerror(e.errno)
            raise LinkError(f"{url}: cannot open serial device {spec.device!r}"
                            f" ({(reason or str(e)).strip()})") from None
        self.fd = self.port.fileno()
        self.dead = False
        self.writer = StreamWriter(self._write_some)
        self._add_peer(_PEER)

    def describe(self) -> str:
        return f"serial:{self.spec.device}:{self.spec.baud}"

    def fds(self) -> list:
        return [] if self.dead else [self.fd]

    def _gone(self) -> None:
        if not self.dead:
            self.dead = True
            self.fd_version += 1
            self._drop_peer(_PEER)

    def read(self, fd) -> list[Received]:
        try:
            data = os.read(self.fd, _READ_BYTES)
        except (BlockingIOError, InterruptedError):
            return []
        except OSError:           # EIO: the other end of a pty closed, a USB adapter left
            self._gone()
            return []
        if not data:
            return []
        msgs, errors = self._channels[_PEER].decode(data) if _PEER in self._channels else ([], 0)
        return [Received(_PEER, msgs, errors)]

    def _write_some(self, data: bytes) -> int:
        if self.dead:
            return len(data)
        try:
            return os.write(self.fd, data)
        except (BlockingIOError, InterruptedError):
            return 0
        except OSError:
            self._gone()
            return len(data)

    def _write(self, key: Hashable, data: bytes) -> None:
        before = self.writer.dropped
        self.writer.write(data)
        self.bytes_dropped += self.writer.dropped - before

    def flush(self) -> None:
        if self.writer.pending:
            self.writer.flush()

    def housekeeping(self) -> None:
        self.flush()

    def close(self) -> None:
        try:
            self.port.close()
        except (pyserial.SerialException, OSError):
            pass
