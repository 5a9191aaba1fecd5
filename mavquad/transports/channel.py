"""One MAVLink conversation with one peer: its own sequence numbers, its own parser and,
once a key is set, its own signing state (pymavlink does the wire format, CRCs and
signatures; nothing here packs a byte by hand).

Datagram links decode each datagram on its own (a truncated packet never swallows the
start of the next datagram); stream links (TCP, serial) keep the parser's buffer between
reads. Bad data is counted, never raised.
"""
from __future__ import annotations

import time
from typing import Callable

from pymavlink.dialects.v20 import all as mavlink

MAV_COMP_ID_AUTOPILOT1 = 1
# MAVLink 2 signing timestamps count 10 us since 2015-01-01 00:00:00 UTC.
_SIGNING_EPOCH_S = 1420070400
# A stream parser holding this many unparsed bytes is resynchronised (drops the junk).
_MAX_STREAM_BACKLOG = 4096


def signing_timestamp_now() -> int:
    """The current MAVLink 2 signing timestamp [10 us since 2015-01-01]."""
    return int((time.time() - _SIGNING_EPOCH_S) * 100_000)


class Channel:
    """Encoder and decoder for one peer.

    `decode(data)` returns (messages, errors): messages are valid decoded pymavlink
    messages (UNKNOWN_n and BAD_DATA are never returned, they count as errors).
    `encode(msg)` packs with this channel's sequence number and signing.
    """

    def __init__(self, sysid: int, *, stream: bool, compid: int = MAV_COMP_ID_AUTOPILOT1,
                 link_id: int = 0):
        self.sysid = sysid
        self.compid = compid
        self.stream = stream
        self._link_id = link_id
        self._mav = self._new_mav()
        self.packets_in = 0
        self.errors_in = 0
        self.packets_out = 0

    def _new_mav(self) -> mavlink.MAVLink:
        mav = mavlink.MAVLink(None, srcSystem=self.sysid, srcComponent=self.compid)
        mav.robust_parsing = True
        return mav

    # --- signing ------------------------------------------------------------------------
    @property
    def signing_key(self) -> bytes | None:
        return self._mav.signing.secret_key

    def set_signing(self, key: bytes | None,
                    allow_unsigned: Callable[[int], bool] | None = None) -> None:
        """Sign everything sent and require signed input (None: switch signing off).

        `allow_unsigned(msgid)` may let some unsigned messages through (pymavlink's
        allow_unsigned_callback); by default none is."""
        s = self._mav.signing
        if key is None:
            s.secret_key = None
            s.sign_outgoing = False
            s.allow_unsigned_callback = None
            return
        if len(key) != 32:
            raise ValueError("a MAVLink 2 signing key is 32 bytes")
        s.secret_key = bytes(key)
        s.sign_outgoing = True
        s.link_id = self._link_id
        s.timestamp = max(s.timestamp, signing_timestamp_now())
        s.allow_unsigned_callback = (
            (lambda _mav, msgid: allow_unsigned(msgid)) if allow_unsigned else None)

    def advance_signing_timestamp(self, timestamp: int) -> None:
        """Never sign with a timestamp below `timestamp` (SETUP_SIGNING's initial one)."""
        s = self._mav.signing
        s.timestamp = max(s.timestamp, int(timestamp))

    # --- decoding -----------------------------------------------------------------------
    def decode(self, data: bytes) -> tuple[list, int]:
        """Messages decoded from `data`, and how many bad packets it held."""
        mav = self._mav
        if not self.stream:
            self._reset_parser()
        errors = 0
        out = []
        try:
            msgs = mav.parse_buffer(data) or ()
        except Exception:        # pymavlink raises on some malformed input; never fatal
            msgs = ()
            errors += 1
            self._reset_parser()
        for m in msgs:
            mtype = m.get_type()
            if mtype == "BAD_DATA" or mtype.startswith("UNKNOWN_"):
                errors += 1
            else:
                out.append(m)
        if not self.stream:
            if mav.buf_len() > 0:                 # a truncated packet at the end
                errors += 1
            self._reset_parser()
        elif mav.buf_len() > _MAX_STREAM_BACKLOG:
            errors += 1
            self._reset_parser()
        self.packets_in += len(out)
        self.errors_in += errors
        return out, errors

    def _reset_parser(self) -> None:
        mav = self._mav
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        mav.have_prefix_error = False

    # --- encoding -----------------------------------------------------------------------
    def encode(self, msg) -> bytes:
        """Pack `msg` as MAVLink 2 from (sysid, compid) with this channel's next sequence."""
        mav = self._mav
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        self.packets_out += 1
        return buf
