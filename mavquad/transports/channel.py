"""One MAVLink conversation with one peer: its own sequence numbers and its own parser;
signing is the vehicle's (signing.py: one key and one replay table for every link and
peer), so a channel only points at its link's pymavlink signing state (pymavlink does the
wire format, CRCs and signatures; nothing here packs a byte by hand).

Datagram links decode each datagram on its own (a truncated packet never swallows the
start of the next datagram); stream links (TCP, serial) keep the parser's buffer between
reads. Bad data is counted, never raised; a packet refused by signing is counted by the
SigningGuard (once, by reason), not as a bad packet.
"""
from __future__ import annotations

from pymavlink.dialects.v20 import all as mavlink

from mavquad.transports.signing import SigningGuard, signing_timestamp_now  # noqa: F401 (re-export)

MAV_COMP_ID_AUTOPILOT1 = 1
# A stream parser holding this many unparsed bytes is resynchronised (drops the junk).
_MAX_STREAM_BACKLOG = 4096
_SIGNING_REFUSED = "Invalid signature"     # pymavlink's MAVError text for a refused packet
_MSG_ID_SETUP_SIGNING = 256


class _GuardedMAVLink(mavlink.MAVLink):
    """pymavlink's MAVLink with the signature check of the vehicle's SigningGuard: the
    signature before any timestamp is recorded, one replay table for all peers (pymavlink's
    own check records the stream's timestamp first, and keeps a table per object)."""

    guard: SigningGuard

    def check_signature(self, msgbuf, srcSystem, srcComponent):
        return self.guard.check(self.signing, msgbuf, srcSystem, srcComponent)

    def decode(self, msgbuf):
        # SETUP_SIGNING takes effect here, before the parser reads the next packet: a
        # station's key change and its first packets signed with the new key often come in
        # one TCP read or back to back in one socket drain
        m = super().decode(msgbuf)
        if m.get_msgId() == _MSG_ID_SETUP_SIGNING:
            self.guard.take_setup(m, self.srcSystem)
        return m


class Channel:
    """Encoder and decoder for one peer.

    `decode(data)` returns (messages, errors): messages are valid decoded pymavlink
    messages (UNKNOWN_n and BAD_DATA are never returned, they count as errors).
    `encode(msg)` packs with this channel's sequence number and signing.
    """

    def __init__(self, sysid: int, *, stream: bool, compid: int = MAV_COMP_ID_AUTOPILOT1,
                 link_id: int = 0, guard: SigningGuard | None = None,
                 signing: mavlink.MAVLinkSigning | None = None):
        """guard, signing: the vehicle's SigningGuard and the link's signing state from
        guard.attach(link_id) (a channel on its own gets a guard of its own)."""
        self.sysid = sysid
        self.compid = compid
        self.stream = stream
        self._link_id = link_id
        self._mav = mav = _GuardedMAVLink(None, srcSystem=sysid, srcComponent=compid)
        mav.robust_parsing = True
        if guard is None:
            guard = SigningGuard()
            signing = guard.attach(link_id)
        self.use_signing(guard, signing)
        self.packets_in = 0
        self.errors_in = 0
        self.packets_out = 0
        self.last_authentic = False

    # --- signing ------------------------------------------------------------------------
    def use_signing(self, guard: SigningGuard, signing: mavlink.MAVLinkSigning) -> None:
        self.guard = guard
        self._mav.guard = guard
        self._mav.signing = signing

    @property
    def signing_key(self) -> bytes | None:
        return self.guard.key

    def set_signing(self, key: bytes | None) -> None:
        """Sign everything sent and require signed input (None: switch signing off): the
        guard's key, so every channel sharing the guard."""
        self.guard.set_key(key)

    # --- decoding -----------------------------------------------------------------------
    def decode(self, data: bytes) -> tuple[list, int]:
        """Messages decoded from `data`, and how many bad packets it held."""
        mav = self._mav
        if not self.stream:
            self._reset_parser()
        authentic = self.guard.authentic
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
            if mtype == "BAD_DATA":
                if m.reason != _SIGNING_REFUSED:     # a refusal is the guard's count
                    errors += 1
            elif mtype.startswith("UNKNOWN_"):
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
        # signed with the key, even if refused for its timestamp: a udpin sender so signed
        # becomes a peer, so that a station whose timestamp fell behind (a restarted
        # vehicle's floor) hears the vehicle's signed output and moves its own up
        self.last_authentic = self.guard.authentic != authentic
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
