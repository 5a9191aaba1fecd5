"""The px4 profile reads COMMAND_INT altitudes as PX4 does, on the real vehicle in memory:
DO_ORBIT's and DO_REPOSITION's z is AMSL whatever the frame (PX4's mavlink_receiver.cpp
copies z into param7 without the frame; FlightTaskOrbit and Navigator read param7 as AMSL),
which is what MAVSDK's do_orbit relies on (the absolute altitude in a COMMAND_INT left at
frame GLOBAL_RELATIVE_ALT); x = y = INT32_MAX is "no position".  And who asked for the
mode a take-off or a reposition switches to: the command, not the mode that was active."""
from __future__ import annotations

import logging
import math

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from mavquad.host.console import Console
from support.mavlink_fakes import acks
from support.stack import HOME, Stack

M = mavlink
NAN = math.nan
INT32_MAX = 2**31 - 1


def _flying_px4(alt=10.0):
    s = Stack("px4")
    s.run(0.5)
    s.cmd(400, 1)
    s.cmd(22, 0, 0, 0, NAN, NAN, NAN, HOME[2] + alt)
    s.run(10.0)
    return s


def _command_int(s, frame, command, p1, p2, p3, p4, x, y, z):
    s.send(s.gcs.mav.command_int_encode(1, 1, frame, command, 0, 0, p1, p2, p3, p4, x, y, z))
    a = acks(s.gcs.wire(s.ep.poll(s.t_us)))
    assert len(a) == 1 and a[0].command == command
    return a[0]


def _latlon(n, e):
    lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
    return round(lat * 1e7), round(lon * 1e7)


def _alt(s):
    return -s.session.commander.status().pos_ned_m[2]


def test_orbit_altitude_is_amsl_in_mavsdk_relative_frame():
    """MAVSDK's do_orbit(..., absolute_altitude_m=home + 14): COMMAND_INT frame
    GLOBAL_RELATIVE_ALT (its CommandInt default), z = 502 m AMSL; PX4 orbits 14 m up."""
    s = _flying_px4()
    x, y = _latlon(15.0, 0.0)
    ack = _command_int(s, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_DO_ORBIT,
                       8.0, 2.0, 0, NAN, x, y, HOME[2] + 14.0)
    assert ack.result == M.MAV_RESULT_ACCEPTED and s.session.commander.mode == "CIRCLE"
    top = 0.0
    for _ in range(300):
        s.run(0.1)
        top = max(top, _alt(s))
    assert abs(_alt(s) - 14.0) < 0.5 and top < 15.0, (_alt(s), top)


def test_reposition_altitude_is_amsl_in_relative_frame():
    s = _flying_px4()
    x, y = _latlon(5.0, 5.0)
    ack = _command_int(s, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_DO_REPOSITION,
                       NAN, 1, 0, NAN, x, y, HOME[2] + 16.0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    s.run(25.0)
    n, e, d = s.session.commander.status().pos_ned_m
    assert abs(-d - 16.0) < 0.5 and math.hypot(n - 5.0, e - 5.0) < 0.5, (n, e, d)


def test_ardupilot_reposition_keeps_the_relative_frame():
    """ArduCopter honours COMMAND_INT's frame: GLOBAL_RELATIVE_ALT is above home."""
    s = Stack("ardupilot")
    s.run(0.5)
    s.cmd(176, 1, 4)
    s.cmd(400, 1)
    s.cmd(22, 0, 0, 0, NAN, NAN, NAN, 10.0)
    s.run(10.0)
    x, y = _latlon(0.0, 0.0)
    ack = _command_int(s, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_DO_REPOSITION,
                       NAN, 1, 0, NAN, x, y, 14.0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    s.run(15.0)
    assert abs(_alt(s) - 14.0) < 0.5


def test_int32_max_position_is_not_given():
    """x = y = INT32_MAX: the orbit is centred here (not at 214.7 deg, refused before)."""
    s = _flying_px4()
    ack = _command_int(s, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_ORBIT,
                       6.0, 1.5, 0, NAN, INT32_MAX, INT32_MAX, NAN)
    assert ack.result == M.MAV_RESULT_ACCEPTED and s.session.commander.mode == "CIRCLE"
    here = s.session.commander.status().pos_ned_m
    s.run(30.0)
    n, e, _ = s.session.commander.status().pos_ned_m
    assert abs(math.hypot(n - here[0], e - here[1]) - 6.0) < 0.6


def _console(s):
    con = Console([], s.session.commander)
    con.tick(s.t_us)
    return con


def test_takeoff_and_reposition_mode_change_is_the_commands(caplog):
    """A client's take-off in Hold (px4 boots in Hold, BRAKE inside) switches to GUIDED
    because the command asked: the console says "a command", not "BRAKE itself"."""
    caplog.set_level(logging.INFO, logger="mavquad.vehicle")
    s = Stack("px4")
    s.run(0.5)
    con = _console(s)
    s.cmd(400, 1)
    s.cmd(22, 0, 0, 0, NAN, NAN, NAN, HOME[2] + 5.0)
    con.tick(s.t_us)
    for _ in range(100):                 # climb; the take-off ends in Hold (GUIDED itself)
        s.run(0.1)
        con.tick(s.t_us)
    x, y = _latlon(3.0, 0.0)
    _command_int(s, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_REPOSITION, NAN, 1, 0, NAN, x, y,
                 HOME[2] + 5.0)
    con.tick(s.t_us)
    lines = [r.getMessage() for r in caplog.records]
    switches = [line for line in lines if "mode " in line and "->" in line]
    assert any("mode BRAKE -> GUIDED (a command)" in line for line in switches[:1]), switches
    assert any("mode GUIDED -> BRAKE (GUIDED itself)" in line for line in switches), switches
    assert "mode BRAKE -> GUIDED (a command)" in switches[-1], switches
    assert not any("BRAKE itself" in line for line in switches), switches
