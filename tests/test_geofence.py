"""The geofence: geometry (geofence.py) and the Commander's breach handling (commander/fence_monitor.py),
in process, lockstep on vehicle time."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.nav.geofence import (ALT_MAX, CIRCLE, POLYGON, FENCE_PARAMS, Fence, Limits, Zone,
                                   point_in_polygon, polygon_signed_distance, zone_outside_m,
                                   zones_from_items)
from firmware_sim.nav.mission import FENCE, Item

M = mavlink
HOME = (47.397742, 8.545594, 488.0)
INC, EXC = M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
CINC, CEXC = M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION


def gitem(command, n, e, p1, frame=M.MAV_FRAME_GLOBAL):
    """A fence item at (north, east) metres from HOME, in a global frame."""
    lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
    return Item(command, frame, float(p1), 0.0, 0.0, 0.0, lat, lon, 0.0)


def polygon(command, corners_ne):
    return [gitem(command, n, e, len(corners_ne)) for n, e in corners_ne]


def paper(n, e, up=0.0):
    return frames.paper_from_ned(n, e, -up)


SQUARE_50 = [(50, -50), (50, 50), (-50, 50), (-50, -50)]        # 100 m square about home


# --- plane geometry ------------------------------------------------------------------

def test_point_in_polygon_convex_and_concave():
    sq = [(0, 0), (10, 0), (10, 10), (0, 10)]
    assert point_in_polygon(5, 5, sq) and not point_in_polygon(11, 5, sq)
    assert point_in_polygon(5, 5, sq[::-1])                      # either orientation
    ell = [(0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10)]    # an L: the notch is outside
    assert point_in_polygon(2, 8, ell) and point_in_polygon(8, 2, ell)
    assert not point_in_polygon(8, 8, ell)


def test_signed_distance_to_polygon():
    sq = [(0, 0), (10, 0), (10, 10), (0, 10)]
    assert polygon_signed_distance(5, 5, sq) == pytest.approx(-5.0)
    assert polygon_signed_distance(13, 5, sq) == pytest.approx(3.0)
    assert polygon_signed_distance(13, 14, sq) == pytest.approx(5.0)     # to the corner
    inc = Zone(True, 0, center=(0.0, 0.0), radius_m=10.0)
    exc = inc._replace(inclusion=False)
    assert zone_outside_m(inc, 12, 0) == pytest.approx(2.0)
    assert zone_outside_m(exc, 12, 0) == pytest.approx(-2.0)
    assert zone_outside_m(exc, 3, 4) == pytest.approx(5.0)


# --- items -> zones ----------------------------------------------------------------------

def test_consecutive_runs_make_polygons_and_circles():
    items = (polygon(INC, SQUARE_50) + polygon(EXC, [(10, 10), (10, 20), (20, 20)])
             + [gitem(CEXC, -20, -20, 5.0), Item(M.MAV_CMD_NAV_FENCE_RETURN_POINT, 0, 0, 0, 0, 0,
                                                 HOME[0], HOME[1], 0.0)]
             + polygon(INC, SQUARE_50))
    zones, invalid = zones_from_items(items, HOME)
    assert invalid is None
    assert [(z.inclusion, len(z.vertices), z.seq) for z in zones] == [
        (True, 4, 0), (False, 3, 4), (False, 0, 7), (True, 4, 9)]
    assert zones[2].radius_m == 5.0
    assert zones[2].center == pytest.approx(paper(-20, -20)[:2], abs=1e-6)


@pytest.mark.parametrize("items, says", [
    (polygon(INC, SQUARE_50[:2]), "2 vertices"),
    (polygon(INC, SQUARE_50)[:3], "4 vertices announced, 3 given"),
    (polygon(INC, SQUARE_50)[:2] + polygon(EXC, SQUARE_50)[2:], "4 vertices announced, 2 given"),
    ([gitem(CINC, 0, 0, 0.0)], "radius 0"),
])
def test_invalid_items_are_named(items, says):
    zones, invalid = zones_from_items(items, HOME)
    assert invalid is not None and says in invalid
    fence = Fence(items, HOME, (0.0, 0.0, 0.0), Limits(types=POLYGON))
    assert fence.zones == [] and says in fence.arming_reason((0.0, 0.0, 0.0))


def test_east_and_west_are_not_swapped():
    """An exclusion zone east of home: breached east, not west (paper y is west)."""
    items = polygon(EXC, [(-5, 10), (5, 10), (5, 20), (-5, 20)])
    fence = Fence(items, HOME, (0.0, 0.0, 0.0), Limits(types=POLYGON))
    bits, text = fence.breach(paper(0, 15, 5))
    assert bits == POLYGON and text == "inside exclusion polygon (item 0)"
    assert fence.breach(paper(0, -15, 5)) == (0, "")
    # the same zone in LOCAL_NED (north/east metres about the origin)
    local = [Item(EXC, M.MAV_FRAME_LOCAL_NED, 4, 0, 0, 0, n, e, 0.0)
             for n, e in [(-5, 10), (5, 10), (5, 20), (-5, 20)]]
    fence = Fence(local, HOME, (0.0, 0.0, 0.0), Limits(types=POLYGON))
    assert fence.breach(paper(0, 15))[0] == POLYGON and fence.breach(paper(0, -15))[0] == 0


def test_altitude_and_circle_about_home_not_the_origin():
    home = paper(100, 0, 5)                     # home moved 100 m north, 5 m up
    fence = Fence([], HOME, home, Limits(types=ALT_MAX | CIRCLE, alt_max_m=100.0, radius_m=50.0))
    assert fence.types == ALT_MAX | CIRCLE       # no items: the item bit cannot act
    assert fence.breach(paper(100, 0, 104)) == (0, "")            # 99 m above home
    assert fence.breach(paper(100, 0, 108)) == (ALT_MAX, "altitude 103.0 m, max 100 m")
    assert fence.breach(paper(140, 0, 10))[0] == 0
    assert fence.breach(paper(40, 0, 10)) == (CIRCLE, "60.0 m from home, max 50 m")
    out = fence.outside(paper(100, 30, 10))
    assert out[CIRCLE][0] == pytest.approx(-20.0) and out[ALT_MAX][0] == pytest.approx(-95.0)


def test_every_inclusion_must_hold_and_the_worst_is_named():
    items = polygon(INC, SQUARE_50) + [gitem(CINC, 0, 40, 30.0)]     # intersection: east part
    fence = Fence(items, HOME, (0.0, 0.0, 0.0), Limits(types=POLYGON))
    assert fence.breach(paper(0, 30))[0] == 0
    bits, text = fence.breach(paper(0, -30))                          # in the square only
    assert bits == POLYGON and text == "outside inclusion circle (item 4)"


def test_arming_reasons():
    fence = Fence([], HOME, (0.0, 0.0, 0.0), Limits(types=POLYGON))
    assert fence.arming_reason((0.0, 0.0, 0.0)) == "fence enabled, but none selected"
    fence = Fence([], HOME, (0.0, 0.0, 0.0), Limits(types=CIRCLE, radius_m=30.0, margin_m=30.0))
    assert "FENCE_MARGIN" in fence.arming_reason((0.0, 0.0, 0.0))
    fence = Fence(polygon(INC, [(10, 10), (10, 20), (20, 20), (20, 10)]), HOME, (0.0, 0.0, 0.0),
                  Limits(types=POLYGON | ALT_MAX))
    assert fence.arming_reason(paper(15, 15)) is None
    assert fence.arming_reason((0.0, 0.0, 0.0)) == \
        "fence: vehicle outside the fence (outside inclusion polygon (item 0))"


def test_params_follow_ardupilot_defaults():
    d = {p.name: p.default for p in FENCE_PARAMS}
    assert d["FENCE_ENABLE"] == 0 and d["FENCE_TYPE"] == 7 and d["FENCE_ACTION"] == 1
    assert d["FENCE_ALT_MAX"] == 100.0 and d["FENCE_RADIUS"] == 300.0 and d["FENCE_MARGIN"] == 2.0
    assert FENCE == M.MAV_MISSION_TYPE_FENCE
