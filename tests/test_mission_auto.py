"""AUTO on the lockstep vehicle (the real Session, in memory, vehicle time), seen through
MAVLink: a square at 10 m, the seq 0 rule per profile, jumps, delays, start/resume."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from support.mavlink_fakes import of_type
from support.mission_client import upload
from support.stack import HOME, MissionStack as Stack, fly, item, ll, with_home

M = mavlink
NAN = math.nan


SQUARE_NE = [(20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0)]


def test_square_at_10_m_then_rtl_ends_disarmed_at_home():
    s = Stack()
    s.run(1.0)
    items = [item(i, n, e, p2=1.0) for i, (n, e) in enumerate(SQUARE_NE)]
    items.append(item(4, command=20, frame=2, alt=0.0, here=True))
    assert upload(s, with_home(items))[0].type == M.MAV_MISSION_ACCEPTED
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED       # AUTO, on the ground
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    c = s.session.commander
    reached, out = fly(s, 150.0, until=lambda: not c.armed)
    assert not c.armed and c.mode == "AUTO"
    assert [seq for seq, _ in reached] == [1, 2, 3, 4, 5]
    for (seq, pos), (n, e) in zip(reached[:4], SQUARE_NE):
        assert math.dist(pos, (n, e, -10.0)) < 1.0, seq               # within param2 = 1 m
    assert s.last["MISSION_CURRENT"].mission_state == M.MISSION_STATE_COMPLETE
    e = c.sample.estimate
    assert math.hypot(e.x_m, e.y_m) < 1.0 and c.land_detector.landed
    states = {m.landed_state for m in of_type(out, "EXTENDED_SYS_STATE")}
    assert {M.MAV_LANDED_STATE_TAKEOFF, M.MAV_LANDED_STATE_IN_AIR, M.MAV_LANDED_STATE_LANDING} <= states
    texts = [m.text for m in of_type(out, "STATUSTEXT")]
    assert "Mission complete" in texts and any("take-off" in t for t in texts)


def _home_first_mission():
    """MAVProxy's `wp load` of a WPL 110 file: item 0 is home (frame 0, AMSL), 30 m away here
    so that flying it would show; then take-off and two waypoints, LAND."""
    lat, lon = ll(-30.0, 0.0)
    return [(0, 0, 16, 0, 0, 0, lat, lon, HOME[2], 0), item(1, command=22, here=True),
            item(2, 10.0, 0.0, frame=3), item(3, 10.0, 10.0, frame=3),
            item(4, command=21, frame=3, alt=0.0, here=True)]


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_seq0_rule(profile):
    s = Stack(profile)
    s.run(1.0)
    assert upload(s, _home_first_mission())[0].type == M.MAV_MISSION_ACCEPTED
    c = s.session.commander
    assert c.arm() is None
    assert s.cmd(M.MAV_CMD_MISSION_START, 0, 0)[0].result == M.MAV_RESULT_ACCEPTED
    south = [0.0]

    def watch():
        e = c.sample.estimate
        south[0] = max(south[0], -e.x_m)
        return not c.armed
    reached, _ = fly(s, 120.0, until=watch)
    seqs = [seq for seq, _ in reached]
    if profile == "ardupilot":          # item 0 is home: not flown
        assert seqs == [1, 2, 3, 4] and south[0] < 5.0
    else:                               # px4: item 0 is a waypoint like any other
        assert seqs[:1] == [0] and south[0] > 25.0 and seqs[-1] == 4
    assert not c.armed


def test_jump_delay_speed_and_hold_at_the_end():
    s = Stack()
    s.run(1.0)
    items = [item(0, command=22, here=True, alt=5.0),
             item(1, command=178, frame=2, p1=1, p2=2.0, here=True, alt=0.0),   # 2 m/s
             item(2, 6.0, 0.0, alt=5.0),
             item(3, 0.0, 0.0, alt=5.0),
             item(4, command=177, frame=2, p1=3, p2=1, here=True, alt=0.0),     # once more (to seq 3)
             item(5, command=112, frame=2, p1=2.0, here=True, alt=0.0),         # wait 2 s
             item(6, 3.0, 0.0, alt=5.0, p1=1.0)]                              # hold 1 s: the end
    assert upload(s, with_home(items))[0].type == M.MAV_MISSION_ACCEPTED
    c = s.session.commander
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED
    assert c.arm() is None
    done = lambda: c.mission.state == M.MISSION_STATE_COMPLETE
    speeds = []
    reached, _ = fly(s, 90.0, until=lambda: speeds.append(math.hypot(c.sample.estimate.vx_m_s,
                                                                      c.sample.estimate.vy_m_s)) or done())
    assert [seq for seq, _ in reached] == [1, 3, 4, 3, 4, 7]
    assert max(speeds) < 2.6                    # DO_CHANGE_SPEED 2 m/s honoured
    assert c.armed and c.flying and c.mode == "AUTO"
    fly(s, 5.0)
    e = c.sample.estimate
    assert math.hypot(e.x_m - 3.0, e.y_m) < 0.5 and abs(e.z_m - 5.0) < 0.5      # holds there


def test_mission_start_while_running_does_not_restart_and_resume():
    s = Stack()
    s.run(1.0)
    items = [item(0, command=22, here=True, alt=5.0), item(1, 15.0, 0.0, alt=5.0),
             item(2, 15.0, 10.0, alt=5.0), item(3, command=21, frame=3, alt=0.0, here=True)]
    assert upload(s, with_home(items))[0].type == M.MAV_MISSION_ACCEPTED
    c = s.session.commander
    assert c.arm() is None
    # MAVSDK's start_mission in the ardupilot flavour: DO_SET_MODE AUTO and MISSION_START together
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(M.MAV_CMD_MISSION_START, 0, 0)[0].result == M.MAV_RESULT_ACCEPTED
    fly(s, 60.0, until=lambda: c.mission.current == 3)
    assert s.cmd(M.MAV_CMD_MISSION_START, 0, 0)[0].result == M.MAV_RESULT_ACCEPTED
    assert c.mission.current == 3                        # not restarted
    assert s.cmd(176, 1, 17)[0].result == M.MAV_RESULT_ACCEPTED      # BRAKE: paused
    fly(s, 3.0)
    assert c.mission.state == M.MISSION_STATE_PAUSED
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED       # AUTO again: resumes
    reached, _ = fly(s, 60.0, until=lambda: not c.armed)
    assert [seq for seq, _ in reached] == [3, 4] and not c.armed


def test_auto_needs_a_mission_and_the_mission_survives_reboot():
    s = Stack()
    s.run(1.0)
    c = s.session.commander
    ack, out = s.cmd(176, 1, 3)
    assert ack.result != M.MAV_RESULT_ACCEPTED and "mission" in of_type(out, "STATUSTEXT")[0].text
    ack, out = s.cmd(M.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == M.MAV_RESULT_DENIED
    assert upload(s, with_home([item(0, 5.0, 0.0)]))[0].type == M.MAV_MISSION_ACCEPTED
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED
    assert c.prearm_reason() is None
    assert s.cmd(246, 1)[0].result == M.MAV_RESULT_ACCEPTED             # reboot
    s.run(1.0)
    assert len(c.mission.mission) == 2 and c.mode == "STABILIZE"
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED
    c.mission.clear(0)
    assert c.prearm_reason() == "AUTO: no mission" and c.arm() == "AUTO: no mission"


def test_do_only_loop_holds_and_far_waypoint_brakes():
    s = Stack()
    s.run(1.0)
    c = s.session.commander
    items = [item(0, command=22, here=True, alt=4.0),
             item(1, command=178, frame=2, p1=1, p2=3.0, here=True, alt=0.0),
             item(2, command=177, frame=2, p1=2, p2=-1, here=True, alt=0.0)]      # DO items for ever
    assert upload(s, with_home(items))[0].type == M.MAV_MISSION_ACCEPTED
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED
    assert c.arm() is None
    fly(s, 15.0)
    e = c.sample.estimate
    assert c.armed and c.mode == "AUTO" and abs(e.z_m - 4.0) < 0.5 and math.hypot(e.x_m, e.y_m) < 0.5
    assert s.ep.handler_errors == 0
    # a waypoint farther than HOME_MAX_DIST from the origin: AUTO refused with the reason
    c.mission.replace(0, [])
    assert s.cmd(176, 1, 17)[0].result == M.MAV_RESULT_ACCEPTED
    assert upload(s, with_home([item(0, 60000.0, 0.0, alt=4.0)]))[0].type == M.MAV_MISSION_ACCEPTED
    ack, out = s.cmd(176, 1, 3)
    assert ack.result != M.MAV_RESULT_ACCEPTED and c.mode == "BRAKE"
    said = "".join(m.text for m in of_type(out, "STATUSTEXT"))        # chunked past 50 characters
    assert "AUTO: mission item 1: target farther than HOME_MAX_DIST (50000 m)" in said, said
    fly(s, 2.0)
    assert c.mode == "BRAKE"                 # still holding where it was
    e = c.sample.estimate
    assert math.hypot(e.x_m, e.y_m) < 1.0


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_camera_and_gimbal_items_are_accepted_and_passed_over(profile):
    """MAVSDK's mission examples put DO_GIMBAL_MANAGER_PITCHYAW and IMAGE_START_CAPTURE between
    waypoints (MAVSDK mission_impl.cpp); PX4 accepts them (mavlink_mission.cpp). mavquad has no
    camera or gimbal: they are accepted and passed over, and do not stop the vehicle at the
    waypoint before them."""
    s = Stack(profile)
    s.run(1.0)
    items = [item(0, command=22, here=True, alt=10.0), item(1, 20.0, 0.0, frame=3),
             item(2, command=1000, frame=2, p1=-45.0), item(3, command=2000, frame=2),
             item(4, 20.0, 20.0, frame=3), item(5, command=2001, frame=2),
             item(6, command=21, frame=3, alt=0.0, here=True)]
    items = with_home(items) if profile == "ardupilot" else items
    assert upload(s, items)[0].type == M.MAV_MISSION_ACCEPTED
    auto = (1, 3) if profile == "ardupilot" else (1, 4, 4)        # AUTO / PX4's Mission
    assert s.cmd(176, *auto)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    c = s.session.commander
    reached, _ = fly(s, 120.0, until=lambda: not c.armed)
    assert not c.armed and c.land_detector.landed
    first = 1 if profile == "ardupilot" else 0
    nav = [seq - first for seq, _ in reached]
    assert nav == [0, 1, 4, 6], nav                         # the NAV items, each reached once
    e = c.sample.estimate                                   # landed at 20 m N, 20 m E
    assert math.hypot(e.x_m - 20.0, e.y_m + 20.0) < 2.0, (e.x_m, e.y_m)   # paper frame: y west
