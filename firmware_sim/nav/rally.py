"""Rally points: where an RTL goes, and its parameters.  Pure functions, paper frame.

Semantics follow ArduPilot Copter's AP_Rally (calc_best_rally_or_home_location,
find_nearest_rally_point) and mode_rtl's compute_return_target:

- The candidates are the stored rally items (MissionStore.items[RALLY],
  MAV_CMD_NAV_RALLY_POINT) that are valid: a finite position in a supported frame
  (lat/lon in range and not both 0 in the global frames), a finite altitude, and -- when
  the fence is enabled -- inside it (AP_Rally::is_valid asks AC_Fence's
  check_destination_within_fence).  Invalid items are skipped, never an error.
- Distances are horizontal (ArduPilot's Location::get_distance), from where the vehicle
  is when RTL starts.
- The nearest valid rally point R is chosen, unless
  * RALLY_LIMIT_KM > 0, R is farther than that and home is nearer than R (a leftover
    rally point of another field is not flown to), or
  * RALLY_INCL_HOME = 1 and home is not farther than R (R must be strictly nearer).
  With no valid rally point the destination is home.  RALLY_LIMIT_KM 0: no limit.
  Defaults are Copter's: RALLY_LIMIT_KM 0.3, RALLY_INCL_HOME 1.
- Altitude: the return leg flies at max(rally altitude, the RTL altitude) -- the rally
  point's altitude is a floor, never a ceiling (mode_rtl: target_alt = MAX(return
  target alt, RTL_ALT), and never below the current altitude); the caller applies it.
  Item altitudes are read as for mission items: above home in the RELATIVE_ALT frames,
  AMSL in GLOBAL, -down about the boot origin in LOCAL_NED.
- Rally points are named by their item seq (0-based, as uploaded).
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.nav.mission import GLOBAL_FRAMES, Item, item_position_paper
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

M = mavlink

RALLY_PARAMS: list[ParamDef] = [
    ParamDef("RALLY_LIMIT_KM", F, 0.3, "km", 0.0, 1000.0,
             "a rally point farther than this is not used when home is nearer (0: no limit)"),
    ParamDef("RALLY_INCL_HOME", I, 1, "", 0, 1,
             "home is a candidate of RTL (1): a rally point is used only when nearer than home"),
]


class RallyPoint(NamedTuple):
    seq: int                  # the item's seq
    x: float                  # paper frame [m]
    y: float
    z: float


class Destination(NamedTuple):
    """Where RTL goes: home (point None) or a rally point."""
    point: RallyPoint | None
    x: float
    y: float

    @property
    def name(self) -> str:
        return "home" if self.point is None else f"rally point {self.point.seq}"


def point_from_item(seq: int, item: Item, origin, home_alt_m: float) -> RallyPoint | None:
    """A rally item's point in the paper frame, or None if it has no valid one.
    origin: (lat, lon, alt AMSL) of the local frame; home_alt_m: home's altitude AMSL."""
    if item.command != M.MAV_CMD_NAV_RALLY_POINT:
        return None
    if not math.isfinite(item.z) or (item.frame in GLOBAL_FRAMES and item.x == 0.0 and item.y == 0.0):
        return None
    pos = item_position_paper(item, origin, home_alt_m)
    if pos is None:
        return None
    x, y, z = pos
    return RallyPoint(seq, x, y, z)


def points_from_items(items, origin, home_alt_m: float,
                      allowed: Callable[[tuple[float, float, float]], bool] | None = None) -> list[RallyPoint]:
    """The valid rally points of the stored items; allowed(pos): e.g. inside the fence."""
    out = []
    for seq, it in enumerate(items):
        p = point_from_item(seq, it, origin, home_alt_m)
        if p is not None and (allowed is None or allowed((p.x, p.y, p.z))):
            out.append(p)
    return out


def nearest(here_xy, points) -> tuple[RallyPoint | None, float]:
    """(the horizontally nearest point, its distance [m]); (None, inf) if there is none.
    Ties keep the first (lowest seq), as AP_Rally's strict '<'."""
    best, best_d = None, math.inf
    for p in points:
        d = math.hypot(p.x - here_xy[0], p.y - here_xy[1])
        if d < best_d:
            best, best_d = p, d
    return best, best_d


def choose_destination(here_xy, home_xy, points, limit_km: float, incl_home: bool) -> Destination:
    """Where RTL goes from here_xy (see the module docstring for the rule)."""
    home = Destination(None, float(home_xy[0]), float(home_xy[1]))
    best, d_rally = nearest(here_xy, points)
    if best is None:
        return home
    d_home = math.hypot(home_xy[0] - here_xy[0], home_xy[1] - here_xy[1])
    if limit_km > 0.0 and d_rally > limit_km * 1000.0 and d_home < d_rally:
        return home
    if incl_home and not d_rally < d_home:
        return home
    return Destination(best, best.x, best.y)
