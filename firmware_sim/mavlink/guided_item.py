"""ArduPilot's guided waypoint: a MISSION_ITEM(_INT) with current = 2 is not a mission
item but a GUIDED target (MAVProxy's `guided LAT LON ALT`; QGC's "go to" on vehicles
without COMMAND_INT); current = 3 changes only the altitude.  The answer is a MISSION_ACK.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.mavlink.commands import GLOBAL_AMSL, GLOBAL_REL, Cmd, global_target

FAR_M = 100_000.0


def guided_item(msg, status, commander) -> tuple[int, str | None]:
    """(MAV_MISSION_RESULT, reason or None) for one guided item; calls commander.reposition."""
    if msg.command != mavlink.MAV_CMD_NAV_WAYPOINT:
        return mavlink.MAV_MISSION_UNSUPPORTED, f"guided item: command {msg.command} not supported"
    if msg.frame not in GLOBAL_AMSL + GLOBAL_REL:
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME, f"guided item: frame {msg.frame} not supported"
    scale = 1e-7 if msg.get_type() == "MISSION_ITEM_INT" else 1.0
    lat, lon = (math.nan, math.nan) if msg.current == 3 else (msg.x * scale, msg.y * scale)
    try:
        pos = global_target(Cmd(msg.command, 0, 0, 0, 0, lat, lon, msg.z, msg.frame, 0), status)
    except ValueError as exc:
        return mavlink.MAV_MISSION_INVALID_PARAM5_X, f"guided item: {exc}"
    if not math.isfinite(pos[2]) or any(abs(v) > FAR_M for v in pos if math.isfinite(v)):
        return mavlink.MAV_MISSION_INVALID_PARAM7, "guided item: bad altitude or too far"
    reason = commander.reposition(pos, None)
    return (mavlink.MAV_MISSION_DENIED, reason) if reason else (mavlink.MAV_MISSION_ACCEPTED, None)
