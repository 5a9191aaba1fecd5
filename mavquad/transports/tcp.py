"""`tcpin:HOST:PORT`: a TCP server; every connected client is a peer from the moment it
connects (ArduPilot SITL's TCP port sends at once too) and is dropped when it closes or
resets. A client that stops reading loses whole packets once its buffer is full (each
client's outgoing queue is bounded: transports/stream.py, 64 KiB).

Bounds (transports/limits.py, the run options --tcp-max-clients and --tcp-idle-timeout): at
most `limits.tcp_max_clients` clients (one more is accepted and closed at once, with a log
line), and a client that has sent no valid MAVLink message for `limits.tcp_idle_timeout_s`
is closed (a log line too), so connections that never speak cannot hold every place.  A
read takes at most _RECV_BYTES, so one client's burst is parsed a piece at a time.
"""
from __future__ import annotations

import errno
import socket
import time
from typing import Hashable

from mavquad.transports.base import Link, Received
from mavquad.transports.limits import DEFAULT_LIMITS, LinkLimits
from mavquad.transports.stream import StreamWriter
from mavquad.transports.udp import _bind_error, _resolve
from mavquad.transports.url import LinkSpec

_RECV_BYTES = 4096          # a read at most ~1 ms of parsing (about 90 COMMAND_LONGs)


class _Client:
    def __init__(self, sock: socket.socket, addr, now_s: float):
        self.sock = sock
        self.addr = addr
        self.writer = StreamWriter(self._send_some)
        self.dead = False
        self.last_valid_s = now_s          # wall time of its last valid message (or connect)

    def _send_some(self, data: bytes) -> int:
        try:
            return self.sock.send(data)
        except (BlockingIOError, InterruptedError):
            return 0
        except OSError:
            self.dead = True
            return len(data)          # discard: the connection is gone


class TcpInLink(Link):
    stream = True

    def __init__(self, spec: LinkSpec, sysid: int, link_id: int = 0,
                 limits: LinkLimits = DEFAULT_LIMITS):
        super().__init__(spec, sysid, link_id, limits)
        addr = _resolve(spec.host, spec.port, spec.url or str(spec))
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.server.bind(addr)
            self.server.listen(8)
        except OSError as e:
            self.server.close()
            raise _bind_error(spec.url or str(spec), e) from None
        self.server.setblocking(False)
        self._clients: dict[Hashable, _Client] = {}
        self._by_fd: dict[int, Hashable] = {}
        self._next_id = 0
        self.clients_refused = 0           # connections closed at once: the limit was reached
        self.clients_idle_closed = 0

    def describe(self) -> str:
        host, port = self.server.getsockname()[:2]
        return f"tcpin:{host}:{port}"

    def fds(self) -> list:
        return [self.server] + [c.sock for c in self._clients.values()]

    def read(self, fd) -> list[Received]:
        if fd is self.server:
            self._accept()
            return []
        key = self._by_fd.get(fd.fileno())
        client = self._clients.get(key)
        if client is None:
            return []
        try:
            data = client.sock.recv(_RECV_BYTES)
        except (BlockingIOError, InterruptedError):
            return []
        except OSError:
            data = b""
        if not data:                       # orderly close or reset
            self._remove(key)
            return []
        msgs, errors = self._channels[key].decode(data)
        if msgs:
            client.last_valid_s = time.monotonic()
        return [Received(key, msgs, errors)]

    def _accept(self) -> None:
        while True:
            try:
                sock, addr = self.server.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError as e:
                if e.errno in (errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM):
                    return
                continue
            now = time.monotonic()
            if len(self._clients) >= self.limits.tcp_max_clients:
                sock.close()
                self.clients_refused += 1
                self._note("refuse", f"{self.limits.tcp_max_clients} TCP clients connected "
                           f"(--tcp-max-clients): refused {addr[0]}:{addr[1]} "
                           f"({self.clients_refused} refused so far)", now)
                continue
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            key = ("tcp", self._next_id, tuple(addr[:2]))
            self._next_id += 1
            self._clients[key] = _Client(sock, addr, now)
            self._by_fd[sock.fileno()] = key
            self.fd_version += 1
            self._add_peer(key)

    def _remove(self, key: Hashable) -> None:
        client = self._clients.pop(key, None)
        if client is None:
            return
        self._by_fd.pop(client.sock.fileno(), None)
        self.fd_version += 1
        try:
            client.sock.close()
        except OSError:
            pass
        self._drop_peer(key)

    def _write(self, key: Hashable, data: bytes) -> None:
        client = self._clients.get(key)
        if client is None:
            return
        before = client.writer.dropped
        client.writer.write(data)
        self.bytes_dropped += client.writer.dropped - before
        if client.dead:
            self._remove(key)

    def flush(self) -> None:
        for key, client in list(self._clients.items()):
            if client.writer.pending:
                client.writer.flush()
            if client.dead:
                self._remove(key)

    def housekeeping(self) -> None:
        self.flush()
        timeout_s = self.limits.tcp_idle_timeout_s
        if timeout_s > 0:
            now = time.monotonic()
            for key, client in list(self._clients.items()):
                if now - client.last_valid_s >= timeout_s:
                    self.clients_idle_closed += 1
                    self._note("idle", f"closed TCP client {client.addr[0]}:{client.addr[1]}: "
                               f"no MAVLink message for {timeout_s:g} s (--tcp-idle-timeout)", now, 0.0)
                    self._remove(key)

    def close(self) -> None:
        for key in list(self._clients):
            self._remove(key)
        self.server.close()
