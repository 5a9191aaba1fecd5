"""Follow Me (PX4's AUTO / FOLLOW_TARGET, modes/follow.py) on the real vehicle in memory:
FOLLOW_TARGET messages as MAVSDK's follow_me plugin streams them, the FLW_TGT_* station."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from support.stack import Stack

M = mavlink
NAN = math.nan
HOME = (47.397742, 8.545594, 488.0)


def _target(s, north, east, vn, ve, alt=HOME[2]):
    lat, lon, _ = frames.global_from_ned(north, east, 0.0, *HOME)
    s.send(s.gcs.mav.follow_target_encode(s.t_us // 1000, 1 | 2, round(lat * 1e7), round(lon * 1e7),
                                          alt, [vn, ve, 0.0], [0.0] * 3, [1.0, 0, 0, 0], [0.0] * 3,
                                          [0.0] * 3, 0))


def test_follow_me_keeps_station_behind_the_target():
    s = Stack("px4")
    s.run(0.5)
    s.cmd(400, 1)
    s.cmd(22, 0, 0, 0, NAN, NAN, NAN, HOME[2] + 5.0)
    s.run(8.0)
    north = 10.0
    _target(s, north, 0.0, 2.0, 0.0)
    assert s.cmd(176, 1, 4, 8)[0].result == M.MAV_RESULT_ACCEPTED            # AUTO / FOLLOW_TARGET
    assert s.session.commander.mode == "FOLLOW"
    for _ in range(300):                                                      # 30 s, target at 2 m/s north
        north += 0.2
        _target(s, north, 0.0, 2.0, 0.0)
        s.run(0.1)
    st = s.session.commander.status()
    n, e, d = st.pos_ned_m
    assert abs(n - (north - 8.0)) < 1.0 and abs(e) < 0.5, (n, e, north)     # FLW_TGT_DST behind
    assert abs(-d - 8.0) < 0.5                                                # FLW_TGT_HT above home
    assert abs(st.vel_ned_m_s[0] - 2.0) < 0.3
    assert abs(frames.wrap_pi(st.yaw_rad)) < math.radians(10)                # facing the target (north)
    s.session.params.set("FLW_TGT_FA", 90.0)                                 # to its right: east
    for _ in range(200):
        north += 0.2
        _target(s, north, 0.0, 2.0, 0.0)
        s.run(0.1)
    n, e, _ = s.session.commander.status().pos_ned_m
    assert abs(n - north) < 1.5 and abs(e - 8.0) < 1.0, (n, e, north)
    held = s.session.commander.status().pos_ned_m
    s.run(5.0)                                                                # messages stop: hold
    now = s.session.commander.status().pos_ned_m
    assert s.session.commander.mode == "FOLLOW" and math.dist(held[:2], now[:2]) < 8.0


def test_follow_me_refused_on_the_ground():
    s = Stack("px4")
    s.run(0.5)
    assert s.cmd(176, 1, 4, 8)[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert s.session.commander.mode != "FOLLOW"


def test_flw_tgt_params_are_the_px4_tables_own():
    """modes/follow.py FOLLOW_PX4_PARAMS is the one table: in the px4 store, not in ardupilot's."""
    from firmware_sim.modes.follow import FOLLOW_PX4_PARAMS
    px4, ardupilot = Stack("px4").session.params, Stack("ardupilot").session.params
    for d in FOLLOW_PX4_PARAMS:
        assert px4.definition(d.name) == d and px4[d.name] == d.default
        assert d.name not in ardupilot


def test_follow_me_3d_below_home_does_not_fly_into_the_ground():
    """MAVSDK's follow_me_example.py: 3D tracking (FLW_TGT_ALT_M 2), 8 m above a target at
    480 m AMSL, 8 m below home: the height wanted is the ground.  As PX4's
    FlightTaskAutoFollowTarget: the height first (no sideways motion while more than 3 m
    off it), and below 1 m above home an emergency ascent at 0.5 m/s; it never lands."""
    s = Stack("px4")
    s.run(0.5)
    s.session.params.set("FLW_TGT_ALT_M", 2)
    s.cmd(400, 1)
    s.cmd(22, 0, 0, 0, NAN, NAN, NAN, HOME[2] + 5.0)
    s.run(8.0)
    _target(s, 20.0, 0.0, 0.0, 0.0, alt=HOME[2] - 8.0)
    assert s.cmd(176, 1, 4, 8)[0].result == M.MAV_RESULT_ACCEPTED
    lowest, moved_high = 99.0, 0.0
    for _ in range(300):                                                      # 30 s
        _target(s, 20.0, 0.0, 0.0, 0.0, alt=HOME[2] - 8.0)
        s.run(0.1)
        n, _, d = s.session.commander.status().pos_ned_m
        lowest = min(lowest, -d)
        if -d > 3.0:                      # more than 3 m above the wanted 0 m: no sideways motion
            moved_high = max(moved_high, abs(n))
    assert s.session.commander.armed and s.session.commander.mode == "FOLLOW"
    assert 0.5 < lowest < 1.0, lowest                                         # caught at ~1 m
    assert moved_high < 1.0, moved_high
