"""AUTO's pass-through waypoints: trajectory.plan_corner / Trajectory.step_arc geometry, and
flights on the lockstep vehicle (the real Session in memory, vehicle time) of a 40 m square
at 10 m whose corners are flown through on an arc, against stops (hold, the last waypoint,
a following loiter) and with a DO_CHANGE_SPEED looked through."""
from __future__ import annotations

import math

import pytest
from hypothesis import given, settings, strategies as st

from firmware_sim import frames
from firmware_sim.modes.auto import PASS_BOUND_FRAC
from firmware_sim.nav.trajectory import MIN_CORNER_SPEED_M_S, Trajectory, plan_corner
from pymavlink.dialects.v20 import all as M
from support.mission_client import upload
from support.stack import MissionStack as Stack, fly, item, with_home

DT = 0.02
ACC = 2.5                      # WP_ACC's default
SIDE_M = 40.0
ALT_M = 10.0
RADIUS_M = 2.0                 # the waypoints' acceptance radius (param2)
SQUARE_NE = [(SIDE_M, 0.0), (SIDE_M, SIDE_M), (0.0, SIDE_M), (0.0, 0.0)]


# --- plan_corner -----------------------------------------------------------------------

def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _check_corner(c, start, wp, nxt, bound, speed, accel):
    """Everything a corner must be: tangent arc from leg 1 onto leg 2, near the waypoint."""
    u1 = _sub(wp, start)
    u2 = _sub(nxt, wp)
    l1, l2 = math.hypot(*u1), math.hypot(*u2)
    u1, u2 = (u1[0] / l1, u1[1] / l1), (u2[0] / l2, u2[1] / l2)
    r = c.radius_m
    tol = 1e-9 * max(1.0, l1, l2)
    # entry on leg 1 (between its start and the waypoint), exit on leg 2 (in its first half)
    e_wp = _sub(c.entry, wp)
    assert abs(_cross(e_wp, u1)) < tol
    assert -l1 - tol <= _dot(e_wp, u1) <= tol
    x_wp = _sub(c.exit, wp)
    assert abs(_cross(x_wp, u2)) < tol
    assert -tol <= _dot(x_wp, u2) <= 0.5 * l2 + tol
    assert math.hypot(*e_wp) == pytest.approx(math.hypot(*x_wp), rel=1e-9, abs=tol)
    # the centre R from both ends, perpendicular to the legs there (tangency), inside the turn
    ce, cx = _sub(c.entry, c.centre), _sub(c.exit, c.centre)
    assert math.hypot(*ce) == pytest.approx(r, rel=1e-9)
    assert math.hypot(*cx) == pytest.approx(r, rel=1e-9)
    assert abs(_dot(ce, u1)) < 1e-9 * r + tol
    assert abs(_dot(cx, u2)) < 1e-9 * r + tol
    assert c.turn == (1.0 if _cross(u1, u2) > 0 else -1.0)
    assert _cross(u1, _sub(c.centre, c.entry)) * c.turn > 0       # centre on the turn's side
    assert c.angle_rad == pytest.approx(math.acos(max(-1.0, min(1.0, _dot(u1, u2)))), abs=1e-9)
    # the arc's mid-point (its nearest point to the waypoint) within the bound
    cw = _sub(wp, c.centre)
    d = math.hypot(*cw)
    mid = (c.centre[0] + cw[0] / d * r, c.centre[1] + cw[1] / d * r)
    assert math.dist(mid, wp) <= bound * (1 + 1e-9) + tol
    # the speed on it: the set speed, or what the centripetal limit allows
    assert c.speed_m_s == pytest.approx(min(speed, math.sqrt(accel * r)), rel=1e-12)
    assert c.speed_m_s ** 2 / r <= accel * (1 + 1e-9)
    return mid


def test_plan_corner_right_angle_is_bound_limited():
    start, wp, nxt = (0.0, 0.0), (40.0, 0.0), (40.0, -40.0)        # north, then east (y west)
    c = plan_corner(start, wp, nxt, 1.0, 5.0, ACC)
    assert c is not None and c.turn == -1.0
    mid = _check_corner(c, start, wp, nxt, 1.0, 5.0, ACC)
    assert math.dist(mid, wp) == pytest.approx(1.0)                 # the bound is what limits R
    assert c.radius_m == pytest.approx(1.0 / (math.sqrt(2.0) - 1.0))
    assert c.entry == pytest.approx((40.0 - c.radius_m, 0.0))
    assert c.exit == pytest.approx((40.0, -c.radius_m))
    assert c.centre == pytest.approx((40.0 - c.radius_m, -c.radius_m))
    assert c.speed_m_s == pytest.approx(math.sqrt(ACC * c.radius_m))
    assert c.speed_m_s < 5.0
    # a wide bound: the set speed is the limit, not the centripetal one
    wide = plan_corner(start, wp, nxt, 10.0, 3.0, ACC)
    _check_corner(wide, start, wp, nxt, 10.0, 3.0, ACC)
    assert wide.speed_m_s == 3.0


def test_plan_corner_short_legs_limit_the_arc():
    # leg 1 of 2 m: the entry is at most the start; leg 2 of 4 m: the exit within its half
    start, wp, nxt = (0.0, 0.0), (2.0, 0.0), (2.0, 4.0)
    c = plan_corner(start, wp, nxt, 100.0, 10.0, ACC)
    _check_corner(c, start, wp, nxt, 100.0, 10.0, ACC)
    assert c.radius_m == pytest.approx(2.0)                          # min(l1, l2 / 2) / tan(45)
    start, wp, nxt = (0.0, 0.0), (10.0, 0.0), (10.0, 3.0)
    c = plan_corner(start, wp, nxt, 100.0, 10.0, ACC)
    _check_corner(c, start, wp, nxt, 100.0, 10.0, ACC)
    assert c.radius_m == pytest.approx(1.5)


@settings(max_examples=200, deadline=None)
@given(l1=st.floats(0.5, 200), l2=st.floats(0.5, 200), h1=st.floats(-math.pi, math.pi),
       turn=st.floats(-3.0, 3.0), bound=st.floats(0.05, 20), speed=st.floats(0.5, 20),
       accel=st.floats(0.5, 6))
def test_plan_corner_geometry_holds_for_any_corner(l1, l2, h1, turn, bound, speed, accel):
    wp = (3.0, -7.0)
    start = (wp[0] - l1 * math.cos(h1), wp[1] - l1 * math.sin(h1))
    nxt = (wp[0] + l2 * math.cos(h1 + turn), wp[1] + l2 * math.sin(h1 + turn))
    c = plan_corner(start, wp, nxt, bound, speed, accel)
    if c is None:
        # only a corner too tight to be flown at MIN_CORNER_SPEED_M_S is refused
        half = abs(turn) / 2
        r = min(bound / (1 / math.cos(half) - 1), min(l1, l2 / 2) / math.tan(half))
        assert min(speed, math.sqrt(accel * r)) < MIN_CORNER_SPEED_M_S * (1 + 1e-6)
        return
    if c.angle_rad == 0.0:
        assert abs(turn) < 1e-3 * (1 + 1e-6)
        return
    _check_corner(c, start, wp, nxt, bound, speed, accel)


def test_plan_corner_refuses_reversals_and_degenerate_legs():
    wp = (10.0, 0.0)
    assert plan_corner((0.0, 0.0), wp, (0.0, 0.0), 1.0, 5.0, ACC) is None         # straight back
    assert plan_corner((0.0, 0.0), wp, (0.0, 0.1), 1.0, 5.0, ACC) is None         # almost back
    assert plan_corner((0.0, 0.0), wp, wp, 1.0, 5.0, ACC) is None                 # no leg 2
    assert plan_corner(wp, wp, (10.0, 10.0), 1.0, 5.0, ACC) is None               # no leg 1
    assert plan_corner((0.0, 0.0), wp, (10.0, 0.05), 1.0, 5.0, ACC) is None       # leg 2 too short
    assert plan_corner((0.0, 0.0), wp, (10.0, 10.0), 0.0, 5.0, ACC) is None       # no room
    assert plan_corner((0.0, 0.0), wp, (10.0, 10.0), 0.001, 5.0, ACC) is None     # too slow


def test_plan_corner_straight_on_keeps_the_speed():
    c = plan_corner((0.0, 0.0), (10.0, 0.0), (30.0, 0.0), 1.0, 7.0, ACC)
    assert c is not None
    assert c.angle_rad == 0.0 and c.speed_m_s == 7.0
    assert c.entry == c.exit == c.wp == (10.0, 0.0)
    assert c.u_in == pytest.approx((1.0, 0.0)) and c.u_out == pytest.approx((1.0, 0.0))
    t = Trajectory()
    t.reset((10.0, 0.0, 0.0), (7.0, 0.0, 0.0))
    assert t.step_arc(DT, c)                                          # nothing to fly
    assert (t.pos[0], t.pos[1]) == (10.0, 0.0) and t.vel[:2] == pytest.approx([7.0, 0.0])


# --- step_arc --------------------------------------------------------------------------

@pytest.mark.parametrize("nxt", [(40.0, -40.0), (40.0, 40.0), (10.0, 30.0), (70.0, 5.0)])
def test_step_arc_runs_the_arc_at_its_speed_and_leaves_along_leg_2(nxt):
    start, wp = (0.0, 0.0), (40.0, 0.0)
    c = plan_corner(start, wp, nxt, 2.0, 5.0, ACC)
    v, r = c.speed_m_s, c.radius_m
    t = Trajectory()
    t.reset((c.entry[0], c.entry[1], 5.0), (v * c.u_in[0], v * c.u_in[1], 0.0))
    prev = (t.pos[0], t.pos[1])
    steps = 0
    while not t.step_arc(DT, c):
        steps += 1
        assert steps < 10_000
        p = (t.pos[0], t.pos[1])
        assert math.dist(p, c.centre) == pytest.approx(r, rel=1e-9)           # on the circle
        assert math.hypot(*t.vel[:2]) == pytest.approx(v, rel=1e-9)           # constant speed
        # each step covers the chord of v dt along the arc
        assert math.dist(p, prev) == pytest.approx(2 * r * math.sin(v * DT / (2 * r)), rel=1e-6)
        rc = _sub(p, c.centre)
        assert _dot(t.vel[:2], rc) == pytest.approx(0.0, abs=1e-9 * r * v)   # tangent
        assert math.hypot(*t.acc[:2]) == pytest.approx(v * v / r, rel=1e-9)   # centripetal
        assert _dot(t.acc[:2], rc) == pytest.approx(-v * v / r * r, rel=1e-9)  # towards the centre
        prev = p
    assert steps == pytest.approx(c.angle_rad * r / (v * DT), abs=1.0)
    assert (t.pos[0], t.pos[1]) == c.exit
    assert t.vel[:2] == pytest.approx([v * c.u_out[0], v * c.u_out[1]])
    assert t.acc[:2] == [0.0, 0.0]
    assert t.pos[2] == 5.0                                                  # vertical untouched


def test_step_arc_slows_to_a_speed_lowered_since_it_was_planned():
    c = plan_corner((0.0, 0.0), (40.0, 0.0), (40.0, 40.0), 2.0, 5.0, ACC)
    assert c.speed_m_s > 2.0
    t = Trajectory()
    t.reset((c.entry[0], c.entry[1], 0.0))
    steps = 0
    while not t.step_arc(DT, c, 1.0):               # a DO_CHANGE_SPEED to 1 m/s
        steps += 1
        assert math.hypot(*t.vel[:2]) == pytest.approx(1.0)
    assert steps == pytest.approx(c.angle_rad * c.radius_m / (1.0 * DT), abs=1.0)
    assert math.hypot(*t.vel[:2]) == pytest.approx(1.0)


def test_step_arc_from_behind_the_entry_counts_from_the_entry():
    c = plan_corner((0.0, 0.0), (40.0, 0.0), (40.0, 40.0), 2.0, 5.0, ACC)
    t = Trajectory()
    t.reset((c.entry[0] - 0.5, c.entry[1], 0.0))        # pulled back by the leash, say
    assert not t.step_arc(DT, c)
    phi = c.speed_m_s * DT / c.radius_m
    assert math.dist(t.pos[:2], c.centre) == pytest.approx(c.radius_m)
    assert math.dist(t.pos[:2], c.entry) == pytest.approx(2 * c.radius_m * math.sin(phi / 2), rel=1e-6)


def test_step_xy_arrives_at_the_entry_at_the_exit_speed():
    t = Trajectory()
    t.reset((0.0, 0.0, 0.0))
    target, v_exit = (40.0, 0.0), 2.0
    speeds = []
    while math.dist(t.pos[:2], target) > 5.0 * DT:
        t.step_xy(DT, 5.0, ACC, target=target, exit_speed_m_s=v_exit)
        speeds.append(math.hypot(*t.vel[:2]))
        assert math.hypot(*t.acc[:2]) <= ACC + 1e-9
        assert len(speeds) < 5000
    assert max(speeds) == pytest.approx(5.0)
    d = math.dist(t.pos[:2], target)
    assert speeds[-1] == pytest.approx(math.sqrt(v_exit ** 2 + 2 * ACC * d), abs=0.2)
    assert speeds[-1] > v_exit                                              # not braking to rest
    assert not t.arrived_xy


# --- flights -----------------------------------------------------------------------------

def _square_items(hold=0.0, radius=RADIUS_M):
    return [item(0, command=22, here=True, alt=ALT_M)] + [
        item(i + 1, n, e, alt=ALT_M, p1=hold, p2=radius) for i, (n, e) in enumerate(SQUARE_NE)]


def _fly_mission(items, speed=5.0, seconds=200.0, after_s=3.0):
    """Upload, AUTO, arm, fly to MISSION_STATE_COMPLETE then after_s more.  Returns the
    commander, the MISSION_ITEM_REACHED list and a log of (t_s, current seq, true NED n, e,
    true horizontal speed) per tick, and the vehicle time from arming to the end."""
    s = Stack()
    s.run(1.0)
    c = s.session.commander
    # these flights are at `speed` (5 m/s, PX4's MPC_XY_CRUISE), not the ardupilot profile's
    # default (ArduCopter's WPNAV_SPEED, 10 m/s)
    c.params.update({"WP_SPD": speed})
    assert c.params["WP_SPD"] == speed
    assert upload(s, with_home(items))[0].type == M.MAV_MISSION_ACCEPTED     # seqs + 1
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED       # AUTO, on the ground
    assert c.arm() is None
    log = []
    t0 = s.t_us

    def watch():
        x = s.vehicle.plant.state
        n, e, _ = frames.ned_from_paper(x[0], x[1], x[2])
        log.append(((s.t_us - t0) / 1e6, c.mission.current, n, e, math.hypot(x[3], x[4])))
        return c.mission.state == M.MISSION_STATE_COMPLETE
    reached, _ = fly(s, seconds, until=watch)
    assert c.mission.state == M.MISSION_STATE_COMPLETE, "mission not finished"
    mission_s = (s.t_us - t0) / 1e6
    more, _ = fly(s, after_s, until=lambda: watch() and False)
    assert s.ep.handler_errors == 0
    return c, reached + more, log, mission_s


def _closest(log, ne):
    return min(math.hypot(n - ne[0], e - ne[1]) for _, _, n, e, _ in log)


def _speed_near(log, ne, within):
    """The speeds while the vehicle is within `within` metres of the point ne."""
    return [v for _, _, n, e, v in log if math.hypot(n - ne[0], e - ne[1]) < within]


@pytest.fixture(scope="module")
def square_pass():
    return _fly_mission(_square_items())


@pytest.fixture(scope="module")
def square_hold():
    return _fly_mission(_square_items(hold=1.0))


def test_square_passes_through_its_corners_without_stopping(square_pass):
    c, reached, log, _ = square_pass
    assert [seq for seq, _ in reached] == [1, 2, 3, 4, 5]            # every item reported
    for seq, pos in reached[1:]:
        n, e = SQUARE_NE[seq - 2]
        assert math.dist(pos, (n, e, -ALT_M)) < RADIUS_M, seq        # reached inside the radius
    # never slowing down much from the first waypoint until the last one is reached
    last = SQUARE_NE[3]
    between = [v for _, cur, n, e, v in log
               if 3 <= cur <= 5 and not (cur == 5 and math.hypot(n - last[0], e - last[1]) < RADIUS_M)]
    corner_v = math.sqrt(ACC * PASS_BOUND_FRAC * RADIUS_M / (math.sqrt(2) - 1))   # sqrt(a R)
    assert min(between) > 0.8 * corner_v > 1.9
    for ne in SQUARE_NE[:3]:
        # the corner is cut: closest approach within the radius, but not onto the point
        d = _closest(log, ne)
        assert 0.5 * PASS_BOUND_FRAC * RADIUS_M < d < RADIUS_M, (ne, d)
        near = _speed_near(log, ne, RADIUS_M + 0.5)
        assert min(near) > 0.8 * corner_v, ne                        # through at the arc speed
        assert min(near) < 1.2 * corner_v, ne                        # which is slower than WP_SPD
    # the straight legs at WP_SPD
    assert 4.8 < max(v for _, cur, _, _, v in log if cur == 3) < 5.3


def test_square_ends_at_rest_at_the_last_waypoint(square_pass):
    c, _, log, _ = square_pass
    t_end = log[-1][0]
    last = [row for row in log if row[0] > t_end - 1.0]
    assert max(v for *_, v in last) < 0.05                            # stopped
    _, _, n, e, _ = log[-1]
    assert math.hypot(n - SQUARE_NE[3][0], e - SQUARE_NE[3][1]) < 0.3      # on it, not short
    assert c.mode == "AUTO" and c.armed


def test_pass_through_is_faster_than_stopping_at_each_corner(square_pass, square_hold):
    _, _, _, t_pass = square_pass
    _, reached, log, t_hold = square_hold
    assert [seq for seq, _ in reached] == [1, 2, 3, 4, 5]
    for ne in SQUARE_NE[:3]:                                          # the holds stop there
        assert _closest(log, ne) < 0.5
        assert min(_speed_near(log, ne, 1.0)) < 0.5
    assert t_pass < t_hold - 2.0, (t_pass, t_hold)


def test_hold_and_a_following_loiter_stop_at_the_waypoint():
    items = [item(0, command=22, here=True, alt=ALT_M),
             item(1, *SQUARE_NE[0], alt=ALT_M, p2=RADIUS_M),                       # passed
             item(2, *SQUARE_NE[1], alt=ALT_M, p1=2.0, p2=RADIUS_M),               # hold 2 s
             item(3, *SQUARE_NE[2], alt=ALT_M, p2=RADIUS_M),                       # before a loiter
             item(4, *SQUARE_NE[3], alt=ALT_M, command=19, p1=1.0)]                # NAV_LOITER_TIME
    c, reached, log, _ = _fly_mission(items)
    assert [seq for seq, _ in reached] == [1, 2, 3, 4, 5]
    corner_v = math.sqrt(ACC * PASS_BOUND_FRAC * RADIUS_M / (math.sqrt(2) - 1))
    assert min(_speed_near(log, SQUARE_NE[0], RADIUS_M + 0.5)) > 0.8 * corner_v
    for ne in SQUARE_NE[1:3]:
        assert _closest(log, ne) < 0.3, ne
        assert min(_speed_near(log, ne, 0.5)) < 0.3, ne                  # stopped on it


def test_do_change_speed_between_waypoints_is_looked_through():
    items = [item(0, command=22, here=True, alt=ALT_M),
             item(1, *SQUARE_NE[0], alt=ALT_M, p2=RADIUS_M),
             item(2, command=178, frame=2, p1=1, p2=8.0, here=True, alt=0.0),     # 8 m/s
             item(3, command=115, frame=2, p1=0.0, here=True, alt=0.0),           # CONDITION_YAW
             item(4, *SQUARE_NE[1], alt=ALT_M, p2=RADIUS_M),
             item(5, *SQUARE_NE[2], alt=ALT_M, p2=RADIUS_M)]
    c, reached, log, _ = _fly_mission(items)
    assert [seq for seq, _ in reached] == [1, 2, 5, 6]
    corner_v = math.sqrt(ACC * PASS_BOUND_FRAC * RADIUS_M / (math.sqrt(2) - 1))
    for ne in SQUARE_NE[:2]:
        d = _closest(log, ne)
        assert 0.5 * PASS_BOUND_FRAC * RADIUS_M < d < RADIUS_M, (ne, d)
        assert min(_speed_near(log, ne, RADIUS_M + 0.5)) > 0.8 * corner_v, ne
    assert 4.8 < max(v for _, cur, _, _, v in log if cur == 2) < 5.3        # leg 1: WP_SPD
    assert 7.6 < max(v for _, cur, _, _, v in log if cur in (5, 6)) < 8.4   # then 8 m/s
