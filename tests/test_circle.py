"""CIRCLE (PX4's Orbit, ArduCopter's CIRCLE): modes/circle.py flown on the real vehicle in
memory, commanded as MAVSDK's do_orbit does (COMMAND_INT MAV_CMD_DO_ORBIT) and as an
ArduCopter mode switch."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.mavlink.identity import px4_custom_mode
from support.stack import Stack

M = mavlink
NAN = math.nan


def _flying(profile, alt=10.0):
    s = Stack(profile)
    s.run(0.5)
    if profile == "ardupilot":
        s.cmd(176, 1, 4)
        s.cmd(400, 1)
        s.cmd(22, 0, 0, 0, NAN, NAN, NAN, alt)
    else:
        s.cmd(400, 1)
        s.cmd(22, 0, 0, 0, NAN, NAN, NAN, 488.0 + alt)
    s.run(10.0)
    return s


def _orbit_int(s, radius, speed, yaw, centre_ne, alt_amsl):
    lat, lon, _ = frames.global_from_ned(centre_ne[0], centre_ne[1], 0.0, *s.session.home)
    s.send(s.gcs.mav.command_int_encode(1, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_ORBIT, 0, 0,
                                        radius, speed, yaw, NAN, round(lat * 1e7), round(lon * 1e7),
                                        alt_amsl))
    out = s.gcs.wire(s.ep.poll(s.t_us))
    return [m for m, _ in out if m.get_type() == "COMMAND_ACK"][0]


def test_px4_orbit_flies_the_circle_facing_the_centre():
    s = _flying("px4")
    centre = (20.0, 0.0)
    ack = _orbit_int(s, 10.0, 3.0, 0, centre, 488.0 + 12.0)
    assert ack.result == M.MAV_RESULT_ACCEPTED and s.session.commander.mode == "CIRCLE"
    s.run(25.0)                                  # fly there, settle into the orbit
    dists, speeds, aims, angles = [], [], [], []
    for _ in range(200):
        s.run(0.1)
        st = s.session.commander.status()
        n, e, d = st.pos_ned_m
        dists.append(math.hypot(n - centre[0], e - centre[1]))
        speeds.append(math.hypot(*st.vel_ned_m_s[:2]))
        to_centre = math.atan2(centre[1] - e, centre[0] - n)
        aims.append(abs(frames.wrap_pi(st.yaw_rad - to_centre)))
        angles.append(math.atan2(e - centre[1], n - centre[0]))
    assert max(abs(x - 10.0) for x in dists) < 0.6, (min(dists), max(dists))
    assert abs(sum(speeds) / len(speeds) - 3.0) < 0.2
    assert max(aims) < math.radians(10.0)
    assert abs(-st.pos_ned_m[2] - 12.0) < 0.5
    # clockwise seen from above (positive radius): the bearing from the centre increases
    turned = sum(frames.wrap_pi(b - a) for a, b in zip(angles, angles[1:]))
    assert turned == pytest.approx(3.0 * 20.0 / 10.0, rel=0.1)
    assert s.last["HEARTBEAT"].custom_mode == px4_custom_mode(3, 1)         # POSCTL / ORBIT


def test_orbit_yaw_behaviour_5_keeps_the_one_flown():
    """ORBIT_YAW_BEHAVIOUR_UNCHANGED (5), as PX4's FlightTaskOrbit::applyCommandParameters
    (src/modules/flight_mode_manager/tasks/Orbit/FlightTaskOrbit.cpp): a first orbit takes
    MC_ORBIT_YAW_MOD, a new orbit while orbiting keeps the behaviour being flown."""
    s = _flying("px4")
    centre = (20.0, 0.0)

    def off_tangent():
        st = s.session.commander.status()
        n, e, _ = st.pos_ned_m
        tangent = math.atan2(e - centre[1], n - centre[0]) + math.pi / 2      # clockwise
        return abs(frames.wrap_pi(st.yaw_rad - tangent))

    s.session.params.set("MC_ORBIT_YAW_MOD", 3)                              # front along the tangent
    assert _orbit_int(s, 10.0, 3.0, 5, centre, 500.0).result == M.MAV_RESULT_ACCEPTED
    s.run(25.0)
    assert off_tangent() < math.radians(15), math.degrees(off_tangent())
    s.session.params.set("MC_ORBIT_YAW_MOD", 0)                              # would face the centre
    assert _orbit_int(s, 14.0, 3.0, 5, centre, 500.0).result == M.MAV_RESULT_ACCEPTED
    s.run(20.0)
    assert off_tangent() < math.radians(15), math.degrees(off_tangent())     # still the tangent
    assert _orbit_int(s, 14.0, 3.0, 0, centre, 500.0).result == M.MAV_RESULT_ACCEPTED
    s.run(10.0)
    assert abs(off_tangent() - math.pi / 2) < math.radians(15)               # 0: faces the centre


def test_orbit_refusals():
    s = Stack("px4")
    s.run(0.5)
    assert _orbit_int(s, 10.0, 2.0, 0, (0.0, 0.0), 500.0).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    s = _flying("px4")
    assert _orbit_int(s, 0.5, 2.0, 0, (0.0, 0.0), 500.0).result == M.MAV_RESULT_DENIED
    assert _orbit_int(s, NAN, 2.0, 0, (0.0, 0.0), 500.0).result == M.MAV_RESULT_DENIED
    a = _flying("ardupilot")
    assert _orbit_int(a, 10.0, 2.0, 0, (0.0, 0.0), 500.0).result == M.MAV_RESULT_UNSUPPORTED


def test_ardupilot_circle_mode_centre_ahead():
    """ArduCopter's CIRCLE (mode 7): CIRCLE_RADIUS_M ahead, at CIRCLE_RATE deg/s (AC_Circle.cpp)."""
    s = _flying("ardupilot")
    s.session.params.set("CIRCLE_RADIUS_M", 5.0)
    st0 = s.session.commander.status()
    yaw = st0.yaw_rad
    centre = (st0.pos_ned_m[0] + 5.0 * math.cos(yaw), st0.pos_ned_m[1] + 5.0 * math.sin(yaw))
    assert s.cmd(176, 1, 7)[0].result == M.MAV_RESULT_ACCEPTED
    s.run(15.0)
    dists = []
    for _ in range(50):
        s.run(0.2)
        n, e, _ = s.session.commander.status().pos_ned_m
        dists.append(math.hypot(n - centre[0], e - centre[1]))
    assert max(abs(x - 5.0) for x in dists) < 0.6
    assert s.last["HEARTBEAT"].custom_mode == 7
    land = Stack("ardupilot")
    land.run(0.5)
    ack, _ = land.cmd(176, 1, 7)                     # on the ground: refused
    assert ack.result == M.MAV_RESULT_FAILED
