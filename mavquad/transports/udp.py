"""UDP links: `udpout` (the vehicle speaks first to a station that listens) and `udpin`
(the vehicle listens and answers every peer that writes, several at once).

A datagram is decoded on its own; a sender becomes a peer only with a valid message
(garbage and UNKNOWN_n ids never make one). On Linux an ICMP port-unreachable for a udpin
peer (its socket closed) removes it at once through the socket error queue; a peer silent
for `PEER_TIMEOUT_S` is forgotten too, so a client that goes away costs nothing.

A udpin link serves at most `limits.udp_max_peers` peers (telemetry goes to each, so this
bounds what the vehicle sends): a new sender past the limit takes the place of the peer
silent longest if that one has been silent `limits.udp_evict_idle_s` or more, else it is
refused (its messages dropped, a log line every few seconds).  On Linux the kernel's count
of datagrams dropped for a full receive buffer comes with each datagram (SO_RXQ_OVFL) and
is kept in `kernel_drops` (the run loop reads only what its input budget allows; the
kernel buffer holds the rest).
"""
from __future__ import annotations

import errno
import socket
import struct
import sys
import time
from typing import Hashable, Iterator

from mavquad.transports.base import Link, LinkError, Received
from mavquad.transports.limits import DEFAULT_LIMITS, LinkLimits
from mavquad.transports.url import LinkSpec

_IP_RECVERR = 11            # Linux <linux/in.h>; not exported by Python's socket module
_SO_RXQ_OVFL = 40           # Linux <asm-generic/socket.h>: a uint32 count of dropped datagrams
_CMSG_SPACE = 64            # room for that one control message
_MAX_DATAGRAM = 65535
PEER_TIMEOUT_S = 300.0      # wall seconds without a datagram before a udpin peer is dropped
_READS_PER_WAKEUP = 64      # bound the work one readable socket can cause per loop


def _resolve(host: str, port: int, url: str) -> tuple[str, int]:
    try:
        info = socket.getaddrinfo(host, port, socket.AF_INET, socket.SOCK_DGRAM)
    except socket.gaierror as e:
        raise LinkError(f"{url}: cannot resolve host {host!r} ({e.strerror})") from None
    return info[0][4][:2]


def _is_loopback(addr: str) -> bool:
    return addr.startswith("127.")


def _bind_error(url: str, e: OSError) -> LinkError:
    if e.errno == errno.EADDRINUSE:
        return LinkError(f"{url}: address already in use")
    if e.errno == errno.EADDRNOTAVAIL:
        return LinkError(f"{url}: address not available on this machine")
    if e.errno == errno.EACCES:
        return LinkError(f"{url}: permission denied")
    return LinkError(f"{url}: {e.strerror or e}")


# A packed datagram's size limit: an Ethernet MTU's UDP payload (1500 - 20 - 8), so that no
# datagram is fragmented on a real network and MAVSDK's 2048-byte receive buffer
# (udp_connection.cpp) holds every one.
MAX_PACKED_DATAGRAM = 1472


class _UdpLink(Link):
    def __init__(self, spec: LinkSpec, sysid: int, link_id: int = 0,
                 limits: LinkLimits = DEFAULT_LIMITS):
        super().__init__(spec, sysid, link_id, limits)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self._overflow_count = False
        # Whole messages packed into one datagram per peer until flush(): ArduPilot SITL's
        # UDP ports do it (AP_HAL_SITL/UARTDriver.cpp _timer_tick, mavlink_packetise: "keep
        # as a single UDP packet"), PX4 sends a datagram per message (mavlink_main.cpp
        # send_finish).  The host sets it for the ardupilot profile (Session.use_links).
        self.packetise = False
        self._packing: dict[Hashable, bytearray] = {}
        self.datagrams_out = 0
        if sys.platform.startswith("linux"):
            try:
                self.sock.setsockopt(socket.IPPROTO_IP, _IP_RECVERR, 1)
            except OSError:
                pass
            try:
                self.sock.setsockopt(socket.SOL_SOCKET, _SO_RXQ_OVFL, 1)
                self._overflow_count = True
            except OSError:
                pass
        self._last_heard: dict[Hashable, float] = {}
        self._last_expiry = time.monotonic()

    def fds(self) -> list:
        return [self.sock]

    def describe(self) -> str:
        host, port = self.sock.getsockname()[:2]
        return f"{self.spec.kind}:{host}:{port}"

    def close(self) -> None:
        self.sock.close()

    def _write(self, key: Hashable, data: bytes) -> None:
        if self.packetise:
            buf = self._packing.get(key)
            if buf is None:
                self._packing[key] = bytearray(data)
                return
            if len(buf) + len(data) <= MAX_PACKED_DATAGRAM:
                buf += data
                return
            self._sendto(bytes(buf), key)        # full: it leaves, this one starts the next
            self._packing[key] = bytearray(data)
            return
        self._sendto(data, key)

    def _sendto(self, data: bytes, key: Hashable) -> None:
        try:
            self.sock.sendto(data, key)
            self.bytes_out += len(data)
            self.datagrams_out += 1
        except OSError:
            # ENOBUFS/EAGAIN (full queue), ECONNREFUSED reported late, unreachable network:
            # a lost datagram, as on any radio link.
            self.bytes_dropped += len(data)

    def flush(self) -> None:
        """The packed messages, one datagram per peer (`packetise`)."""
        if self._packing:
            packing, self._packing = self._packing, {}
            for key, buf in packing.items():
                self._sendto(bytes(buf), key)

    def _drain_errors(self) -> list:
        """Addresses reported unreachable through the socket error queue (Linux)."""
        dead = []
        for _ in range(_READS_PER_WAKEUP):
            try:
                _data, _anc, _flags, addr = self.sock.recvmsg(1, 512, socket.MSG_ERRQUEUE)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            if addr:
                dead.append(tuple(addr[:2]))
        return dead

    def _unreachable(self, addr) -> None:
        """A peer's port is closed."""

    def read(self, fd) -> Iterator[Received]:
        """One record per datagram, lazily: a datagram the runtime does not take is still
        in the kernel's buffer."""
        for addr in self._drain_errors():
            self._unreachable(addr)
        now = time.monotonic()
        sock = self.sock
        for _ in range(_READS_PER_WAKEUP):
            try:
                if self._overflow_count:
                    data, anc, _flags, addr = sock.recvmsg(_MAX_DATAGRAM, _CMSG_SPACE)
                    if anc:
                        self._read_overflow(anc)
                else:
                    data, addr = sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:      # ECONNREFUSED etc. signalled on recv: see the error queue
                for a in self._drain_errors():
                    self._unreachable(a)
                continue
            yield self._datagram(tuple(addr[:2]), data, now)

    def _read_overflow(self, anc) -> None:
        """SO_RXQ_OVFL: the socket's running count of datagrams dropped (uint32, wraps)."""
        for level, kind, cdata in anc:
            if level == socket.SOL_SOCKET and kind == _SO_RXQ_OVFL and len(cdata) >= 4:
                total = struct.unpack("=I", cdata[:4])[0]
                seen = self.kernel_drops & 0xFFFFFFFF
                self.kernel_drops += (total - seen) & 0xFFFFFFFF

    def housekeeping(self) -> None:
        now = time.monotonic()
        if now - self._last_expiry >= 1.0:
            self._last_expiry = now
            self._expire(now)

    def _datagram(self, addr, data: bytes, now: float) -> Received:
        raise NotImplementedError

    def _expire(self, now: float) -> None:
        pass


class UdpOutLink(_UdpLink):
    """Send to one station (HOST:PORT) from an ephemeral port; it answers from there, and
    only datagrams from HOST:PORT are read (a broadcast HOST: from any sender).

    Binds to loopback when the station is on loopback, so nothing listens beyond it."""

    def __init__(self, spec: LinkSpec, sysid: int, link_id: int = 0,
                 limits: LinkLimits = DEFAULT_LIMITS):
        super().__init__(spec, sysid, link_id, limits)
        self.dest = _resolve(spec.host, spec.port, spec.url or str(spec))
        if self.dest[0].endswith(".255") or self.dest[0] == "255.255.255.255":
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        local = "127.0.0.1" if _is_loopback(self.dest[0]) else ""
        try:
            self.sock.bind((local, 0))
        except OSError as e:
            self.sock.close()
            raise _bind_error(spec.url or str(spec), e) from None
        self._add_peer(self.dest)
        # a broadcast station answers from its own address, unknown here: any sender is taken
        self._any_sender = self.sock.getsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST) != 0
        self.foreign_datagrams = 0          # datagrams from another address, dropped

    def describe(self) -> str:
        return f"udpout:{self.dest[0]}:{self.dest[1]}"

    def _datagram(self, addr, data: bytes, now: float) -> Received:
        # Only the station's datagrams: any other local socket could otherwise speak as the
        # station, and (signing) a wrong-key packet from it would land in the station's
        # channel.  Replies go to the configured station.
        if addr != self.dest and not self._any_sender:
            self.foreign_datagrams += 1
            return Received(self.dest, [], 0)
        ch = self._channels[self.dest]
        msgs, errors = ch.decode(data)
        return Received(self.dest, msgs, errors)


class UdpInLink(_UdpLink):
    """Listen on HOST:PORT; every address that sends a valid message becomes a peer."""

    def __init__(self, spec: LinkSpec, sysid: int, link_id: int = 0,
                 limits: LinkLimits = DEFAULT_LIMITS):
        super().__init__(spec, sysid, link_id, limits)
        addr = _resolve(spec.host, spec.port, spec.url or str(spec))
        try:
            self.sock.bind(addr)
        except OSError as e:
            self.sock.close()
            raise _bind_error(spec.url or str(spec), e) from None
        self.peers_refused = 0              # valid datagrams from senders past the limit
        self.peers_evicted = 0

    def _datagram(self, addr, data: bytes, now: float) -> Received:
        ch = self._channels.get(addr)
        provisional = ch is None
        if provisional:
            ch = self._new_channel()
        msgs, errors = ch.decode(data)
        if msgs or ch.last_authentic:        # channel.py: a signed station behind the floor
            if provisional and not self._make_room(now):
                self.peers_refused += 1
                return Received(addr, [], errors)
            if provisional:
                self._add_peer(addr, ch)
            self._last_heard[addr] = now
        return Received(addr, msgs, errors)

    def _make_room(self, now: float) -> bool:
        """Whether a new peer can join: below the limit, or the peer silent longest has
        been silent udp_evict_idle_s and gives its place up."""
        limits = self.limits
        if len(self._channels) < limits.udp_max_peers:
            return True
        if self._last_heard:
            idlest = min(self._last_heard, key=self._last_heard.__getitem__)
            idle_s = now - self._last_heard[idlest]
            if idle_s >= limits.udp_evict_idle_s:
                self.peers_evicted += 1
                self._unreachable(idlest)
                self._note("evict", f"{limits.udp_max_peers} UDP peers (--udp-max-peers): "
                           f"{idlest[0]}:{idlest[1]}, silent {idle_s:.0f} s, replaced by a new peer", now)
                return True
        self._note("refuse", f"{limits.udp_max_peers} UDP peers (--udp-max-peers), none silent "
                   f"{limits.udp_evict_idle_s:g} s: new senders refused ({self.peers_refused + 1} so far)", now)
        return False

    def _unreachable(self, addr) -> None:
        self._last_heard.pop(addr, None)
        self._drop_peer(addr)

    def _expire(self, now: float) -> None:
        for addr, t in list(self._last_heard.items()):
            if now - t > PEER_TIMEOUT_S:
                self._unreachable(addr)
