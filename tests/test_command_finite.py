"""Commands with numbers that make no sense (issue 13, part 6): +-inf in a parameter a
command reads is refused with an ACK reason (DENIED and a STATUSTEXT), never ACCEPTED and
ignored; NaN stays "not given" where MAVLink gives it that meaning (DO_REPOSITION's speed,
yaw and position; DO_ORBIT's yaw behaviour and centre) and is refused where it has none
(DO_CHANGE_SPEED's speed: -1 and -2 are its markers).  In-process (tests/support/stack.py)."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from support.mavlink_fakes import of_type
from support.stack import Stack

M = mavlink
NAN, INF = math.nan, math.inf
PROFILES = ("ardupilot", "px4")


def _flying(profile):
    s = Stack(profile)
    s.run(0.5)
    if profile == "ardupilot":
        s.cmd(176, 1, 4)
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    s.cmd(22, 0, 0, 0, NAN, NAN, NAN, 5.0 if profile == "ardupilot" else 488.0 + 5.0)
    s.run(10.0)
    return s


def _refused(s, command, *params, words):
    ack, out = s.cmd(command, *params)
    said = [m.text for m in of_type(out, "STATUSTEXT")]
    assert ack.result == M.MAV_RESULT_DENIED, (params, ack.result)
    assert any(words in t for t in said), said


def _pos(s):
    return tuple(s.session.commander.status().pos_ned_m)


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("speed", [INF, -INF, NAN])
def test_change_speed_refuses_a_speed_that_is_not_a_number(profile, speed):
    s = _flying(profile)
    before = s.session.commander.ctx.speed_h
    _refused(s, M.MAV_CMD_DO_CHANGE_SPEED, 1, speed, -1, words="speed not finite")
    assert s.session.commander.ctx.speed_h == before
    # the spec's markers and a real speed still answer as before
    assert s.cmd(M.MAV_CMD_DO_CHANGE_SPEED, 1, -1, -1)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(M.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0, -1)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.session.commander.ctx.speed_h == 3.0


@pytest.mark.parametrize("profile", PROFILES)
def test_change_speed_refuses_an_infinite_speed_type(profile):
    s = _flying(profile)
    _refused(s, M.MAV_CMD_DO_CHANGE_SPEED, INF, 3.0, -1, words="speed type not finite")


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("index, words", [(0, "param1"), (3, "param4"), (4, "latitude"),
                                          (5, "longitude"), (6, "altitude")])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_reposition_refuses_infinite_numbers_and_stays(profile, index, words, sign):
    s = _flying(profile)
    st = s.session.commander.status()
    params = [-1, 1, 0, NAN, st.home_lat_deg + 1e-4, st.home_lon_deg, st.home_alt_m + 5.0]
    params[index] = sign * INF
    here = _pos(s)
    _refused(s, M.MAV_CMD_DO_REPOSITION, *params, words=f"reposition: {words} not finite")
    s.run(2.0)
    assert math.dist(_pos(s), here) < 0.3, (here, _pos(s))


@pytest.mark.parametrize("profile", PROFILES)
def test_reposition_nan_still_means_here(profile):
    """NaN latitude/longitude/altitude: keep that part (MAVSDK sends NaN for unused), a
    finite latitude and longitude fly there."""
    s = _flying(profile)
    st = s.session.commander.status()
    here = _pos(s)
    ack, _ = s.cmd(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, NAN, NAN, NAN)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    s.run(2.0)
    assert math.dist(_pos(s), here) < 0.3
    ack, _ = s.cmd(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, st.home_lat_deg + 9e-5, st.home_lon_deg, NAN)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    s.run(8.0)
    assert abs(_pos(s)[0] - 10.0) < 0.6, _pos(s)


def test_reposition_command_int_infinite_altitude():
    s = _flying("px4")
    st = s.session.commander.status()
    lat, lon = int(st.home_lat_deg * 1e7), int(st.home_lon_deg * 1e7)
    s.send(s.gcs.mav.command_int_encode(1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                         M.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, NAN, lat, lon, INF))
    out = s.gcs.wire(s.ep.poll(s.t_us))
    ack = of_type(out, "COMMAND_ACK")
    assert len(ack) == 1 and ack[0].result == M.MAV_RESULT_DENIED


@pytest.mark.parametrize("index, words", [(2, "param3"), (4, "latitude"), (5, "longitude"),
                                          (6, "altitude")])
def test_orbit_refuses_infinite_numbers(index, words):
    s = _flying("px4")
    st = s.session.commander.status()
    params = [10.0, 2.0, NAN, NAN, st.home_lat_deg, st.home_lon_deg, st.home_alt_m + 5.0]
    params[index] = INF
    _refused(s, M.MAV_CMD_DO_ORBIT, *params, words=f"orbit: {words} not finite")
    assert s.session.commander.mode != "CIRCLE"


@pytest.mark.parametrize("profile", PROFILES)
def test_reboot_refuses_an_infinite_action(profile):
    s = Stack(profile)
    s.run(0.2)
    _refused(s, M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, INF, words="reboot: param1 not finite")


def test_commander_refuses_non_finite_speeds_and_targets():
    """The commander's own guard (CommanderAPI callers other than commands.py)."""
    s = _flying("ardupilot")
    c = s.session.commander
    before = c.ctx.speed_h
    for v in (INF, -INF, NAN):
        assert c.set_speed(v, None) == "horizontal speed not finite"
        assert c.set_speed(None, v) == "vertical speed not finite"
    assert c.ctx.speed_h == before
    assert c.reposition((INF, 0.0, -5.0), None) == "reposition target not finite"
    assert c.reposition((NAN, NAN, -6.0), None) is None                # NaN: keep
