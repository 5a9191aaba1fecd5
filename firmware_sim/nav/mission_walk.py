"""Walking a mission's items without flying them: where an item's point is, and which NAV
item comes after the current one (DO_JUMPs followed as they will be).  Paper frame; pure
functions over the store's items (mission.py).  AUTO (modes/auto.py) flies what they find.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.nav.mission import PAYLOAD_COMMANDS, item_position_paper

M = mavlink
MAX_ITEMS_PER_TICK = 16       # DO items executed in one tick (a DO_JUMP loop cannot hang it)
GOTO = (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LOITER_UNLIM)
WAIT = (M.MAV_CMD_NAV_DELAY, M.MAV_CMD_CONDITION_DELAY)
NAV_KINDS = GOTO + WAIT + (M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)
SEE_THROUGH = (M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_CONDITION_YAW, *PAYLOAD_COMMANDS)   # do not end a leg


def item_position(it, origin: tuple[float, float, float], home_alt_m: float,
                  here: tuple[float, float, float]) -> tuple[float, float, float]:
    """An item's point [m; paper frame]; lat/lon 0 or NaN: `here`'s x/y; altitude NaN: here's."""
    at_here = not (math.isfinite(it.x) and math.isfinite(it.y)) or (it.x == 0.0 and it.y == 0.0)
    if at_here:                          # its altitude still counts
        at = (0.0, 0.0) if it.frame == M.MAV_FRAME_LOCAL_NED else origin[:2]
        it = it._replace(x=at[0], y=at[1])
    pos = item_position_paper(it, origin, home_alt_m)
    x, y, z = pos if pos is not None else (here[0], here[1], math.nan)
    if at_here:
        x, y = here[0], here[1]
    if not math.isfinite(z):
        z = here[2]
    return (x, y, z)


def next_nav_item(items: list, current: int, jumps: dict[int, int]):
    """The NAV item flown after `current`, DO_JUMPs followed as `jumps` (seq -> times done)
    says they will be; None: the end, or a DO item that ends the leg."""
    seq, jumps = current + 1, dict(jumps)
    for _ in range(MAX_ITEMS_PER_TICK):
        if seq >= len(items):
            return None
        it = items[seq]
        if it.command == M.MAV_CMD_DO_JUMP:
            done = jumps.get(seq, 0)
            if it.p2 < 0 or done < it.p2:
                jumps[seq] = done + 1
                seq = int(it.p1)
            else:
                seq += 1
        elif it.command in SEE_THROUGH:
            seq += 1
        else:
            return it if it.command in NAV_KINDS else None
    return None
