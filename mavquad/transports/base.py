"""What every link (UDP, TCP, serial) shares: peers, one `Channel` per peer, fan-out.

A link owns its sockets or port and knows who its peers are; it hands the runtime decoded
messages tagged with a peer key and packs what the runtime sends, once per peer (each
peer has its own MAVLink sequence; the signing state is the vehicle's, signing.py, shared
by every link through `use_signing`). Nothing here blocks: sockets are non-blocking and the
runtime selects on `fds()`.
"""
from __future__ import annotations

from typing import Hashable, Iterable, NamedTuple

from mavquad.transports.channel import Channel
from mavquad.transports.limits import DEFAULT_LIMITS, NOTE_EVERY_S, LinkLimits
from mavquad.transports.signing import SigningGuard
from mavquad.transports.url import LinkSpec


class LinkError(OSError):
    """A link that cannot be opened (port in use, missing device...): one-line reason."""


class Received(NamedTuple):
    """What one read produced for one peer."""
    key: Hashable          # the peer within its link (address, connection id...)
    msgs: list             # decoded pymavlink messages (valid ones only)
    errors: int            # bad packets in this read (garbage, CRC, truncated, UNKNOWN_n)


class Link:
    """Base class: subclasses open the port, implement `fds`, `read`, `_write`, `close`."""

    stream = False         # TCP and serial keep parser state between reads

    def __init__(self, spec: LinkSpec, sysid: int, link_id: int = 0,
                 limits: LinkLimits = DEFAULT_LIMITS):
        self.spec = spec
        self.limits = limits
        self.sysid = sysid
        self.link_id = link_id
        self._channels: dict[Hashable, Channel] = {}
        self.signing = SigningGuard()       # the vehicle's, once the host calls use_signing
        self._signing_state = self.signing.attach(link_id)
        self.gone: list[Hashable] = []      # peers that left since the runtime last looked
        self.bytes_out = 0
        self.packets_out = 0
        self.fd_version = 0                 # bumped whenever fds() changes (accept, close)
        self.bytes_dropped = 0              # could not be written (slow reader, no station)
        self.kernel_drops = 0               # datagrams the kernel dropped, receive buffer full
        self.notes: list[str] = []          # one-line events for the log (limits reached)
        self._noted: dict[str, float] = {}  # note kind -> wall time last noted

    # --- subclass interface -------------------------------------------------------------
    def fds(self) -> list:
        """Objects with fileno() (or ints) to select on for reading."""
        raise NotImplementedError

    def read(self, fd) -> Iterable[Received]:
        """Read what `fd` has (never blocks).  The runtime may stop taking records early
        (its input budget): a link that yields several per call produces them lazily, so
        what was not taken is still in the kernel's buffer."""
        raise NotImplementedError

    def _write(self, key: Hashable, data: bytes) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        """The link as a URL with the port actually bound (for the start-up banner)."""
        return str(self.spec)

    def flush(self) -> None:
        """Push buffered output (stream links); called after each batch of sends."""

    def housekeeping(self) -> None:
        """Slow chores (forget silent peers); called about every 100 ms."""

    def _note(self, kind: str, text: str, now_s: float, every_s: float = NOTE_EVERY_S) -> None:
        """A line for the log, at most once per `every_s` per kind (a flood of refused
        clients is one line every few seconds, not one per client)."""
        last = self._noted.get(kind)
        if last is None or now_s - last >= every_s:
            self._noted[kind] = now_s
            self.notes.append(f"{self.describe()}: {text}")

    # --- peers and channels -------------------------------------------------------------
    def _new_channel(self) -> Channel:
        return Channel(self.sysid, stream=self.stream, link_id=self.link_id,
                       guard=self.signing, signing=self._signing_state)

    def _add_peer(self, key: Hashable, channel: Channel | None = None) -> Channel:
        ch = self._channels.get(key)
        if ch is None:
            ch = channel or self._new_channel()
            self._channels[key] = ch
        return ch

    def _drop_peer(self, key: Hashable) -> None:
        if self._channels.pop(key, None) is not None:
            self.gone.append(key)

    def peers(self) -> list[Hashable]:
        return list(self._channels)

    def channel(self, key: Hashable) -> Channel | None:
        return self._channels.get(key)

    def use_signing(self, guard: SigningGuard) -> None:
        """Share the vehicle's signing state (key, replay table): every link of a vehicle
        gets the same guard before it serves."""
        self.signing = guard
        self._signing_state = guard.attach(self.link_id)
        for ch in self._channels.values():
            ch.use_signing(guard, self._signing_state)

    def set_signing(self, key: bytes | None) -> None:
        """The vehicle's key (None switches signing off): every link sharing the guard."""
        self.signing.set_key(key)

    @property
    def signing_key(self) -> bytes | None:
        return self.signing.key

    # --- sending ------------------------------------------------------------------------
    def send(self, msg, key: Hashable | None = None) -> bytes | None:
        """Pack and send `msg` to one peer (`key`) or to every peer (None).

        Returns the bytes of one packing (for the telemetry log), None if nobody got it."""
        first = None
        targets: Iterable[Hashable] = self._channels if key is None else (key,)
        for k in list(targets):
            ch = self._channels.get(k)
            if ch is None:
                continue
            data = ch.encode(msg)
            self._write(k, data)
            self.packets_out += 1
            if first is None:
                first = data
        return first
