"""MAVLink 2 signing for the whole vehicle, as the MAVLink guide asks
(https://mavlink.io/en/guide/message_signing.html), pymavlink doing the wire format and the
SHA-256 signature.

One `SigningGuard` per vehicle holds what the guide calls the system's signing state:

- the key (one for every link, as ArduPilot's GCS_Signing.cpp load_signing_key "enable
  signing on all channels" and PX4's mavlink_sign_control.cpp do);
- the replay table: the last accepted timestamp of each stream, a stream being the guide's
  (LinkID, SystemID, ComponentID) tuple, shared by every link, socket and peer (ArduPilot's
  static `signing_streams`, PX4's `global_mavlink_signing_streams`).  A packet captured on one
  socket and replayed from a new UDP port, a new TCP connection or another link is the same
  stream at an old timestamp: refused;
- the vehicle's timestamp (10 us since 2015-01-01): the largest of the clock, what was sent
  and what was accepted; each link signs with its own pymavlink MAVLinkSigning (its link id,
  its own increments) kept at or above it.

Order of the checks (pymavlink's MAVLink.check_signature records the stream's timestamp
*before* it compares the signature, so one wrong-key packet with a far-future timestamp jams
the stream: `_GuardedMAVLink` in channel.py routes every check here instead):

1. the signature, with the key (pymavlink's own check_signature run on a scratch state that
   has no stream and timestamp 0: its verdict is then the signature alone);
2. only then the timestamp: an existing stream must go forward; a new stream may be at most
   60 s behind the vehicle's timestamp (the guide, pymavlink); after a restart nothing at or
   below the restored floor (the saved timestamp + RESTART_MARGIN) is taken, so a packet
   accepted before a kill -9 cannot be replayed after it (the timestamp is saved every
   second of signing time, session.py);
3. accepted: the stream's timestamp, the vehicle's and every link's move up to the packet's
   (a client moves its own up to what it receives, so it stays ahead of the table).

Unsigned packets (and wrongly signed ones) are taken only for the profile's explicit list:
ArduPilot's accept_unsigned_callback accept_list (RADIO_STATUS, RADIO; its "channel 0 is
USB" exception has no counterpart here), PX4's unsigned_messages (RADIO_STATUS,
ADSB_VEHICLE, COLLISION).  Every refused packet is counted once, by reason (`refused`), and
logged at most once per LOG_EVERY_S with the count of what was not logged.
"""
from __future__ import annotations

import time
from collections import Counter
from typing import Callable, Iterable

from pymavlink.dialects.v20 import all as mavlink

SIGNING_EPOCH_S = 1420070400          # 2015-01-01 00:00:00 UTC
TICKS_PER_S = 100_000                 # signing timestamps count 10 us
NEW_STREAM_WINDOW = 60 * TICKS_PER_S  # a new stream may be this far behind (the guide)
# after a restart nothing at or below saved + RESTART_MARGIN is taken: the timestamp is saved
# every second of signing time (session.py), so this covers what was accepted before a
# kill -9 with room for a late housekeeping; a station that reconnects at once is refused
# until its clock passes the floor or it has seen the vehicle's signed output (ArduPilot
# saves every 30 s and signs from saved + 60 s, but sets no floor on what it accepts)
RESTART_MARGIN = 3 * TICKS_PER_S
LOG_EVERY_S = 10.0                    # one refusal line per this much wall time at most
MSG_ID_SETUP_SIGNING = 256

# the messages taken unsigned once signing is on, per profile (see the module docstring)
ALLOW_UNSIGNED = {
    "ardupilot": frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS, mavlink.MAVLINK_MSG_ID_RADIO}),
    "px4": frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS, mavlink.MAVLINK_MSG_ID_ADSB_VEHICLE,
                      mavlink.MAVLINK_MSG_ID_COLLISION}),
}

# refusal reasons (the keys of SigningGuard.refused)
BAD_SIGNATURE = "bad signature"
REPLAY = "old timestamp (replay)"
STALE_STREAM = "new stream over 60 s old"
BEFORE_RESTART = "timestamp from before the restart"
UNSIGNED = "unsigned"
UNSIGNED_SETUP = "unsigned SETUP_SIGNING"


def signing_timestamp_now() -> int:
    """The current MAVLink 2 signing timestamp [10 us since 2015-01-01]."""
    return int((time.time() - SIGNING_EPOCH_S) * TICKS_PER_S)


def _name(msgid: int) -> str:
    cls = mavlink.mavlink_map.get(msgid)
    return cls.msgname if cls is not None else f"message {msgid}"


class SigningGuard:
    """The vehicle's signing state: key, replay table, timestamp, refusals (module docstring)."""

    def __init__(self, allow_unsigned: Iterable[int] = ALLOW_UNSIGNED["ardupilot"], *,
                 clock: Callable[[], int] = signing_timestamp_now,
                 log: Callable[[str], None] | None = None,
                 wall: Callable[[], float] = time.monotonic):
        self.key: bytes | None = None
        self.allow_unsigned = frozenset(allow_unsigned)
        self.timestamp = 0                 # the vehicle's signing time [10 us]
        self.floor = 0                     # nothing at or below is accepted (after a restart)
        self.streams: dict[tuple[int, int, int], int] = {}
        self.refused: Counter = Counter()  # reason -> packets refused
        self.unsigned_taken = 0            # unsigned packets taken by the allow list
        self.authentic = 0                 # packets signed with the key (timestamp good or not)
        self.on_change: Callable[[], None] | None = None   # the key changed: persist it now
        self.log = log
        self._clock = clock
        self._wall = wall
        self._links: list[mavlink.MAVLinkSigning] = []
        self._verifier = mavlink.MAVLink(None)
        self._pending: str | None = None   # why the last signed packet failed, for the callback
        self._last_log_s = float("-inf")
        self._unlogged = 0
        self._since: Counter = Counter()   # reasons not yet logged

    # --- state ------------------------------------------------------------------------
    @property
    def enabled(self) -> bool:
        return self.key is not None

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())

    def attach(self, link_id: int) -> mavlink.MAVLinkSigning:
        """The pymavlink signing state of one link (its link id in what it signs), shared by
        all the link's peers and kept in step with the vehicle's key and timestamp."""
        s = mavlink.MAVLinkSigning()
        s.link_id = int(link_id) & 0xFF
        self._links.append(s)
        self._configure(s)
        return s

    def _configure(self, s: mavlink.MAVLinkSigning) -> None:
        s.secret_key = self.key
        s.sign_outgoing = self.key is not None
        s.allow_unsigned_callback = self._unsigned if self.key is not None else None
        s.timestamp = max(s.timestamp, self.timestamp)

    def set_key(self, key: bytes | None, initial_timestamp: int = 0) -> None:
        """Sign with `key` and require signed input on every link (None: signing off)."""
        if key is not None:
            key = bytes(key)
            if len(key) != 32:
                raise ValueError("a MAVLink 2 signing key is 32 bytes")
        if key != self.key:
            self.streams.clear()           # timestamps seen under another key mean nothing
        self.key = key
        self.timestamp = max(self.timestamp, int(initial_timestamp), self._clock())
        for s in self._links:
            self._configure(s)

    def restore(self, key: bytes | None, saved_timestamp: int) -> None:
        """The state saved before a restart: the key, and a floor RESTART_MARGIN past the
        saved timestamp (saved every second, so past anything accepted before the stop)."""
        self.floor = max(self.floor, int(saved_timestamp) + RESTART_MARGIN) if key is not None else 0
        self.set_key(key, self.floor + 1)      # what the vehicle signs is above it: a peer syncs up

    def refresh(self) -> None:
        """Follow the clock (called about every 100 ms); the links never sign below it."""
        ts = max([self.timestamp, self._clock()] + [s.timestamp for s in self._links])
        self.timestamp = ts
        for s in self._links:
            if s.timestamp < ts:
                s.timestamp = ts
        if self._unlogged and self._wall() - self._last_log_s >= LOG_EVERY_S:
            self._say(f"signing: refused {self._unlogged} more packets ({self._reasons()})")

    # --- checks (called by channel._GuardedMAVLink while pymavlink decodes) ---------------
    def check(self, s: mavlink.MAVLinkSigning, msgbuf, sysid: int, compid: int) -> bool:
        """A signed packet: signature first, then the stream's timestamp (docstring)."""
        v = self._verifier.signing
        v.secret_key = self.key
        v.timestamp = 0
        v.stream_timestamps.clear()
        if self.key is None or not mavlink.MAVLink.check_signature(self._verifier, msgbuf, sysid, compid):
            self._pending = BAD_SIGNATURE
            return False
        self.authentic += 1
        # the scratch state now holds the one stream pymavlink parsed: (link id, sysid, compid)
        (stream, ts), = v.stream_timestamps.items()
        last = self.streams.get(stream)
        if ts <= self.floor:
            self._pending = BEFORE_RESTART
            return False
        if last is not None:
            if ts <= last:
                self._pending = REPLAY
                return False
        elif ts + NEW_STREAM_WINDOW < max(self.timestamp, s.timestamp):
            self._pending = STALE_STREAM
            return False
        self.streams[stream] = ts
        if ts > self.timestamp:
            self.timestamp = ts
            for other in self._links:     # every link answers above it (a client syncs to it)
                if other.timestamp < ts:
                    other.timestamp = ts
        return True

    def _unsigned(self, _mav, msgid: int) -> bool:
        """pymavlink's allow_unsigned_callback: an unsigned packet, or a signed one that
        failed check(); taken only if its id is on the list.  The one place a refusal is
        counted, so each refused packet counts once."""
        reason, self._pending = self._pending or UNSIGNED, None
        if msgid in self.allow_unsigned:
            self.unsigned_taken += 1
            return True
        self.refuse(reason, msgid)
        return False

    def refuse(self, reason: str, msgid: int) -> None:
        self.refused[reason] += 1
        if self._wall() - self._last_log_s >= LOG_EVERY_S:
            more = f"; {self._unlogged} more refused since the last line ({self._reasons()})" \
                if self._unlogged else ""
            self._say(f"signing: refused {_name(msgid)}: {reason}{more}")
        else:
            self._unlogged += 1
            self._since[reason] += 1

    def _reasons(self) -> str:
        return ", ".join(f"{n} {r}" for r, n in self._since.most_common())

    def _say(self, text: str) -> None:
        self._last_log_s = self._wall()
        self._unlogged = 0
        self._since = Counter()
        if self.log is not None:
            self.log(text)

    # --- SETUP_SIGNING ----------------------------------------------------------------
    def take_setup(self, msg, sysid: int) -> None:
        """A SETUP_SIGNING just decoded (channel.py applies it inside the parser, so the
        next packet of the same datagram or TCP read is checked with the new key); logs
        what changed.  A key that cannot be saved is logged and stays in use."""
        try:
            line = self.setup(msg, sysid)
        except OSError as e:
            line = f"signing: the new key is in use but could not be saved: {e.strerror or e}"
        if line and self.log is not None:
            self.log(f"{line} (from {msg.get_srcSystem()}/{msg.get_srcComponent()})")

    def setup(self, msg, sysid: int) -> str | None:
        """A SETUP_SIGNING that reached the vehicle (the parser already refused an unsigned
        or wrongly signed one while a key is set: it is not on the allow list).  Taken from
        a link that is signed with the current key, or from any link while signing is off
        (a ground station's first key, as ArduPilot and MAVProxy's `signing setup` do).
        Returns the line to log, None when nothing changed."""
        if msg.target_system not in (0, sysid):
            return None
        if self.key is not None and not msg.get_signed():
            self.refuse(UNSIGNED_SETUP, MSG_ID_SETUP_SIGNING)    # defence in depth
            return None
        key = bytes(bytearray(msg.secret_key))
        if len(key) != 32:
            return None
        new = key if any(key) else None        # all zero: signing off
        if new == self.key:
            if new is not None:
                self.set_key(new, msg.initial_timestamp)
            return None
        self.set_key(new, msg.initial_timestamp)
        self.floor = 0
        if self.on_change is not None:
            self.on_change()
        return "signing off (SETUP_SIGNING with a zero key)" if new is None else \
            "signing on: a new key from SETUP_SIGNING"
