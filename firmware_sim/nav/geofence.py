"""The geofence: its parameters, its geometry and the breach test, in the local paper frame.

Built from the stored fence items (MissionStore.items[FENCE]), home and the FENCE_*
parameters; positions of items are converted once, by mission.item_position_paper
(through frames.py, the only module that flips signs or does geodesy).  Semantics follow ArduPilot's AC_Fence (Copter):

- FENCE_TYPE bits: 1 maximum altitude above home (FENCE_ALT_MAX), 2 a circle of
  FENCE_RADIUS about home, 4 the polygons and circles of the fence items.  ArduPilot's
  bit 8 (a floor, which needs its auto-enable after take-off) is not there.
- Items: NAV_FENCE_POLYGON_VERTEX_INCLUSION / _EXCLUSION are polygon vertices, param1 the
  vertex count, a polygon being a run of that many consecutive vertices of the same kind;
  NAV_FENCE_CIRCLE_INCLUSION / _EXCLUSION a circle of param1 metres about its point.  The
  vehicle must be inside every inclusion and outside every exclusion (ArduPilot Copter:
  the intersection of the inclusions; MAVLink's inclusion groups, param2, are not read).
  NAV_FENCE_RETURN_POINT is stored and ignored (Copter returns home, as here).  Item
  altitudes are ignored: the item fences are 2-D.
- Distances are signed: > 0 outside the fence (breached by that much), < 0 inside.  A
  type is breached at distance >= 0 (AC_Fence's >=); the caller clears it only once
  the vehicle is FENCE_MARGIN back inside (commander/fence_monitor.py).

Pure geometry: nothing here keeps time or state beyond the fence's shape.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.nav.mission import Item, item_position_paper
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

M = mavlink
ALT_MAX, CIRCLE, POLYGON = 1, 2, 4                       # FENCE_TYPE bits (AC_FENCE_TYPE_*)
TYPE_BITS = (ALT_MAX, CIRCLE, POLYGON)
ACTION_REPORT, ACTION_RTL, ACTION_LAND = 0, 1, 2         # FENCE_ACTION (ArduPilot's numbering)
ACTION_MODES = {ACTION_RTL: "RTL", ACTION_LAND: "LAND"}

FENCE_PARAMS: list[ParamDef] = [
    ParamDef("FENCE_ENABLE", I, 0, "", 0, 1, "fence on (1) or off (0); MAV_CMD_DO_FENCE_ENABLE sets it"),
    ParamDef("FENCE_TYPE", I, 7, "", 0, 7,
             "fence types, bitmask: 1 max altitude, 2 circle about home, 4 polygons and circles "
             "of the fence items"),
    ParamDef("FENCE_ACTION", I, 1, "", 0, 2, "breach action: 0 report only, 1 RTL, 2 LAND"),
    ParamDef("FENCE_ALT_MAX", F, 100.0, "m", 10.0, 1000.0, "maximum altitude above home"),
    ParamDef("FENCE_RADIUS", F, 300.0, "m", 30.0, 10000.0, "radius of the circle about home"),
    ParamDef("FENCE_MARGIN", F, 2.0, "m", 0.0, 50.0,
             "a breach clears only this far back inside (no breach/clear chatter at the line)"),
    ParamDef("FENCE_RECOVER_S", F, 10.0, "s", 0.0, 120.0,
             "(mavquad) after a mode change during a breach, no breach action for this long "
             "(ArduPilot's fixed 10 s manual recovery)"),
    ParamDef("FENCE_BACKUP_M", F, 20.0, "m", 1.0, 1000.0,
             "(mavquad) while breached, going this much farther beyond an altitude or radius "
             "fence is a new breach (ArduPilot's fixed 20 m backup fence)"),
]

POLYGON_VERTEX = (M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
CIRCLE_ITEM = (M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
INCLUSION = (M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION)
MAX_VERTICES = 100


class Zone(NamedTuple):
    """One item fence in the paper plane [m]: a polygon (vertices) or a circle (center, radius)."""
    inclusion: bool
    seq: int                                  # the first item's seq, for the texts
    vertices: tuple[tuple[float, float], ...] = ()
    center: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0

    @property
    def name(self) -> str:
        kind = "inclusion" if self.inclusion else "exclusion"
        shape = "polygon" if self.vertices else "circle"
        return f"{kind} {shape} (item {self.seq})"


class Limits(NamedTuple):
    """The parameters the breach test needs."""
    types: int = 7
    alt_max_m: float = 100.0
    radius_m: float = 300.0
    margin_m: float = 2.0


def limits_from_params(p) -> Limits:
    return Limits(int(p["FENCE_TYPE"]), p["FENCE_ALT_MAX"], p["FENCE_RADIUS"], p["FENCE_MARGIN"])


# --- plane geometry -------------------------------------------------------------------

def point_in_polygon(x: float, y: float, vertices) -> bool:
    """Even-odd ray casting (orientation-free, so the paper frame's west-positive y is fine)."""
    inside = False
    n = len(vertices)
    for i in range(n):
        x1, y1 = vertices[i]
        x2, y2 = vertices[(i + 1) % n]
        if (y1 > y) != (y2 > y):
            x_cross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if x < x_cross:
                inside = not inside
    return inside


def distance_to_segment(x: float, y: float, a, b) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    den = dx * dx + dy * dy
    t = 0.0 if den == 0.0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / den))
    return math.hypot(x - (ax + t * dx), y - (ay + t * dy))


def polygon_signed_distance(x: float, y: float, vertices) -> float:
    """Distance to the boundary [m]: negative inside the polygon, positive outside."""
    n = len(vertices)
    d = min(distance_to_segment(x, y, vertices[i], vertices[(i + 1) % n]) for i in range(n))
    return -d if point_in_polygon(x, y, vertices) else d


def zone_outside_m(zone: Zone, x: float, y: float) -> float:
    """How far the point is on the wrong side of the zone [m] (> 0 breached, < 0 clear)."""
    if zone.vertices:
        d = polygon_signed_distance(x, y, zone.vertices)
    else:
        d = math.hypot(x - zone.center[0], y - zone.center[1]) - zone.radius_m
    return d if zone.inclusion else -d


# --- fence items -> zones ---------------------------------------------------------------

def _item_xy(item: Item, origin) -> tuple[float, float] | None:
    """An item's horizontal position in the paper frame, or None if it has none."""
    pos = item_position_paper(item, origin, origin[2])
    return None if pos is None else (pos[0], pos[1])


def zones_from_items(items: list[Item], origin) -> tuple[list[Zone], str | None]:
    """(zones, reason the items are not a valid fence or None). origin: (lat, lon, alt)
    of the local frame."""
    zones: list[Zone] = []
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in POLYGON_VERTEX:
            count = int(it.p1) if math.isfinite(it.p1) else 0
            if count < 3 or count > MAX_VERTICES:
                return zones, f"polygon at item {i}: {it.p1:g} vertices (3 to {MAX_VERTICES})"
            run = items[i:i + count]
            same = 0
            while same < len(run) and run[same].command == it.command and run[same].p1 == it.p1:
                same += 1
            if same < count:
                return zones, f"polygon at item {i}: {count} vertices announced, {same} given"
            pts = [_item_xy(v, origin) for v in run]
            if any(p is None for p in pts):
                return zones, f"polygon at item {i}: vertex without a position"
            zones.append(Zone(it.command in INCLUSION, i, vertices=tuple(pts)))
            i += count
        elif it.command in CIRCLE_ITEM:
            c = _item_xy(it, origin)
            if c is None:
                return zones, f"circle at item {i}: no position"
            if not (math.isfinite(it.p1) and it.p1 > 0.0):
                return zones, f"circle at item {i}: radius {it.p1:g} m"
            zones.append(Zone(it.command in INCLUSION, i, center=c, radius_m=float(it.p1)))
            i += 1
        else:                                       # the return point: stored, not used
            i += 1
    return zones, None


# --- the fence ----------------------------------------------------------------------------

class Fence:
    """One fence: the zones of the items, home, the limits. `outside(pos)` measures."""

    def __init__(self, items: list[Item], origin, home_pos, limits: Limits):
        """origin: (lat, lon, alt) of the local frame; home_pos: home in the paper frame."""
        self.limits = limits
        self.home_pos = tuple(home_pos)
        self.zones, self.invalid = zones_from_items(items, origin)
        if self.invalid:
            self.zones = []

    @property
    def types(self) -> int:
        """FENCE_TYPE bits that can act: the item bit only when there are item zones."""
        t = self.limits.types
        return t if self.zones else t & ~POLYGON

    @property
    def present(self) -> bool:
        """AC_Fence::present(): a type that can breach is selected."""
        return self.types != 0

    def outside(self, pos) -> dict[int, tuple[float, str]]:
        """For each selected type: (distance outside [m], text naming the worst fence)."""
        x, y, z = pos
        lim = self.limits
        alt = z - self.home_pos[2]
        out: dict[int, tuple[float, str]] = {}
        types = self.types
        if types & ALT_MAX:
            out[ALT_MAX] = (alt - lim.alt_max_m, f"altitude {alt:.1f} m, max {lim.alt_max_m:g} m")
        if types & CIRCLE:
            r = math.hypot(x - self.home_pos[0], y - self.home_pos[1])
            out[CIRCLE] = (r - lim.radius_m, f"{r:.1f} m from home, max {lim.radius_m:g} m")
        if types & POLYGON:
            worst = max(self.zones, key=lambda zn: zone_outside_m(zn, x, y))
            d = zone_outside_m(worst, x, y)
            where = "outside" if worst.inclusion else "inside"
            out[POLYGON] = (d, f"{where} {worst.name}")
        return out

    def breach(self, pos) -> tuple[int, str]:
        """(bits of the types breached at pos, text naming them; "" if none)."""
        bits, texts = 0, []
        for bit, (d, text) in self.outside(pos).items():
            if d >= 0.0:
                bits |= bit
                texts.append(text)
        return bits, ", ".join(texts)

    def check_reason(self) -> str | None:
        """Why this fence cannot be armed with, whatever the position (AC_Fence pre-arm)."""
        lim = self.limits
        if lim.types & POLYGON and self.invalid:
            return f"fence invalid: {self.invalid}"
        if lim.types == 0 or not self.present:
            return "fence enabled, but none selected"
        if lim.types & CIRCLE and lim.radius_m <= lim.margin_m:
            return "fence: FENCE_MARGIN not less than FENCE_RADIUS"
        for zn in self.zones:
            if not zn.vertices and zn.inclusion and zn.radius_m <= lim.margin_m:
                return f"fence: {zn.name} radius not over FENCE_MARGIN"
        return None

    def arming_reason(self, pos) -> str | None:
        """The pre-arm refusal text, or None: a bad fence, or the position breaches it."""
        reason = self.check_reason()
        if reason:
            return reason
        bits, text = self.breach(pos)
        return f"fence: vehicle outside the fence ({text})" if bits else None
