"""The queue of messages waiting for the next poll(), and STATUSTEXT.

STATUSTEXT goes to every peer (a ground station shows what the vehicle says, whoever
caused it).  Texts longer than 50 characters are chunked the MAVLink 2 way (a non-zero
`id`, `chunk_seq` counting up).  A text repeated while a setpoint stream keeps being refused
would flood the link at 20 Hz, so callers can ask for identical texts to be held back for
a while (`quiet_us`), counted in vehicle time.

A text that answers one peer's message (a refused command, parameter or upload: `refusal`)
still goes to every peer -- ArduPilot's GCS_SEND_TEXT queues it for every active channel
(GCS.cpp GCS::send_textv, a bounded queue that overwrites its oldest entry), PX4's
mavlink_log_* publishes it to every MAVLink instance -- but held back (ArduPilot's queue holds
30 texts, GCS.h _status_capacity, and drains at the links' pace; mavquad's UDP links have no
pace, so it counts a rate): the same text for the
same peer at most once per REFUSAL_QUIET_US, and all such texts together at most
REFUSAL_TEXTS_PER_S (a burst of REFUSAL_BURST), in vehicle time.  A flood of refused
commands is then a few texts a second for a bystander, not one per command; the COMMAND_ACK
(to the sender only) still answers every one.
"""
from __future__ import annotations

from collections import OrderedDict

from pymavlink.dialects.v20 import all as mavlink

STATUSTEXT_LEN = 50
REFUSAL_QUIET_US = 1_000_000     # the same refusal text for the same peer: once a second
REFUSAL_TEXTS_PER_S = 5.0        # all refusal texts together, on average ...
REFUSAL_BURST = 30               # ... and at most this many at once (ArduPilot's statustext
                                 # queue holds 30: GCS.h _status_capacity)
_REFUSALS_KEPT = 256             # (peer, text) pairs remembered (oldest forgotten first)

SEVERITY_CRITICAL = mavlink.MAV_SEVERITY_CRITICAL
SEVERITY_ERROR = mavlink.MAV_SEVERITY_ERROR
SEVERITY_WARNING = mavlink.MAV_SEVERITY_WARNING
SEVERITY_NOTICE = mavlink.MAV_SEVERITY_NOTICE
SEVERITY_INFO = mavlink.MAV_SEVERITY_INFO
SEVERITY_DEBUG = mavlink.MAV_SEVERITY_DEBUG


class Outbox:
    def __init__(self) -> None:
        self.items: list[tuple[object, object | None]] = []
        self._chunk_id = 0
        self._last_said: dict[str, int] = {}   # text -> vehicle time it was last sent [us]
        self._refused: OrderedDict = OrderedDict()   # (peer, text) -> vehicle time sent [us]
        self._refusal_tokens = float(REFUSAL_BURST)
        self._refusal_t_us: int | None = None
        self.held_back = 0                      # refusal texts not sent (rate limits)

    def add(self, msg, peer=None) -> None:
        """Queue `msg` for `peer` (None: every peer)."""
        self.items.append((msg, peer))

    def take(self) -> list[tuple[object, object | None]]:
        items, self.items = self.items, []
        return items

    def __bool__(self) -> bool:
        return bool(self.items)

    def refusal(self, text: str, severity: int = SEVERITY_WARNING, *, peer, now_us: int) -> bool:
        """Queue the STATUSTEXT that answers `peer`'s message (to every peer, see the
        module); False when held back by the per-(peer, text) or the overall limit."""
        key = (peer, text)
        last = self._refused.get(key)
        if last is not None and 0 <= now_us - last < REFUSAL_QUIET_US:
            self.held_back += 1
            return False
        if self._refusal_t_us is not None:
            self._refusal_tokens = min(float(REFUSAL_BURST), self._refusal_tokens
                                       + max(0, now_us - self._refusal_t_us) * 1e-6 * REFUSAL_TEXTS_PER_S)
        self._refusal_t_us = now_us
        if self._refusal_tokens < 1.0:
            self.held_back += 1
            return False
        self._refusal_tokens -= 1.0
        self._refused[key] = now_us
        self._refused.move_to_end(key)
        if len(self._refused) > _REFUSALS_KEPT:
            self._refused.popitem(last=False)
        return self.statustext(text, severity, now_us=now_us)

    def statustext(self, text: str, severity: int = SEVERITY_WARNING, *, now_us: int = 0,
                   quiet_us: int = 0) -> bool:
        """Queue a STATUSTEXT; False when held back as a repeat within `quiet_us`."""
        if quiet_us:
            last = self._last_said.get(text)
            if last is not None and 0 <= now_us - last < quiet_us:
                return False
            if len(self._last_said) > 64:          # bounded: forget the old ones
                self._last_said.clear()
            self._last_said[text] = now_us
        raw = text.encode("ascii", errors="replace")
        if len(raw) <= STATUSTEXT_LEN:
            self.add(mavlink.MAVLink_statustext_message(severity, raw))
            return True
        self._chunk_id = self._chunk_id % 0xFFFF + 1
        chunks = [raw[i:i + STATUSTEXT_LEN] for i in range(0, len(raw), STATUSTEXT_LEN)]
        for seq, chunk in enumerate(chunks):
            self.add(mavlink.MAVLink_statustext_message(severity, chunk, self._chunk_id, seq))
        if len(chunks[-1]) == STATUSTEXT_LEN:
            # a full last chunk does not show the end: send an empty one (MAVLink's rule)
            self.add(mavlink.MAVLink_statustext_message(severity, b"", self._chunk_id, len(chunks)))
        return True
