"""The mission protocol, minimal until the missions issue: the vehicle holds no mission,
fence or rally points, and says so promptly so no client waits for a timeout.

- MISSION_REQUEST_LIST (any mission_type; QGC downloads mission, fence and rally on
  connect): MISSION_COUNT 0 of that type.
- MISSION_COUNT 0 and MISSION_CLEAR_ALL: MISSION_ACK ACCEPTED (an empty store is cleared).
  MISSION_COUNT > 0: MISSION_ACK UNSUPPORTED plus a STATUSTEXT.
- MISSION_REQUEST(_INT) for an item: MISSION_ACK INVALID_SEQUENCE (there are none).
- MISSION_SET_CURRENT: MISSION_CURRENT (nothing to select).
- MISSION_START: DENIED, "no mission".

The seam for the missions issue: replace this class; the endpoint only calls
`handle(msg, sender, now_us)`, `mission_current(status)` (the MISSION_CURRENT stream),
`start(first, last)` (MAV_CMD_MISSION_START) and reads `MESSAGE_TYPES`.
"""
from __future__ import annotations

from pymavlink.dialects.v20 import all as mavlink

from .outbox import SEVERITY_WARNING, Outbox

UINT16_MAX = 0xFFFF


class Missions:
    MESSAGE_TYPES = frozenset({
        "MISSION_REQUEST_LIST", "MISSION_COUNT", "MISSION_CLEAR_ALL", "MISSION_REQUEST_INT",
        "MISSION_REQUEST", "MISSION_SET_CURRENT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK",
    })

    def __init__(self, outbox: Outbox):
        self._outbox = outbox

    def _ack(self, sender, result: int, mission_type: int) -> None:
        self._outbox.add(mavlink.MAVLink_mission_ack_message(
            sender.sysid, sender.compid, result, mission_type), sender.peer)

    def handle(self, msg, sender, now_us: int) -> None:
        kind = msg.get_type()
        mission_type = getattr(msg, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION)
        if kind == "MISSION_REQUEST_LIST":
            self._outbox.add(mavlink.MAVLink_mission_count_message(
                sender.sysid, sender.compid, 0, mission_type), sender.peer)
        elif kind == "MISSION_COUNT":
            if msg.count == 0:
                self._ack(sender, mavlink.MAV_MISSION_ACCEPTED, mission_type)
            else:
                self._ack(sender, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
                self._outbox.statustext("mission upload not supported yet", SEVERITY_WARNING,
                                        now_us=now_us)
        elif kind == "MISSION_CLEAR_ALL":
            self._ack(sender, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._ack(sender, mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)
        elif kind == "MISSION_SET_CURRENT":
            self._outbox.add(self.mission_current(None), sender.peer)
        # MISSION_ITEM(_INT) outside an upload and a client's MISSION_ACK: nothing to answer

    def mission_current(self, status) -> mavlink.MAVLink_mission_current_message:
        return mavlink.MAVLink_mission_current_message(0, UINT16_MAX, mavlink.MISSION_STATE_NO_MISSION, 0)

    def start(self, first: float, last: float):
        from .commands import DENIED, Outcome      # late: commands imports the endpoint's parts
        return Outcome(DENIED, "no mission loaded")
