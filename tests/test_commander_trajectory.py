"""Trajectory generator and yaw slew: limits hold, targets are reached exactly."""
import math

import pytest
from hypothesis import given, settings, strategies as st

from firmware_sim.nav.trajectory import Trajectory, YawSlew, closing_speed

DT = 0.02


def test_closing_speed_is_continuous_and_brakes_at_the_limit():
    a = 2.5
    k = 2.0
    lin = a / (k * k)
    assert closing_speed(lin - 1e-9, a) == pytest.approx(closing_speed(lin + 1e-9, a), abs=1e-6)
    assert closing_speed(0.0, a) == 0.0
    # far away the braking curve is sqrt(2 a d) (shifted by the linear part)
    assert closing_speed(100.0, a) == pytest.approx(math.sqrt(2 * a * (100.0 - lin / 2)))


@settings(max_examples=40, deadline=None)
@given(tx=st.floats(-60, 60), ty=st.floats(-60, 60), tz=st.floats(-20, 40),
       speed=st.floats(0.5, 12), accel=st.floats(0.5, 6))
def test_step_to_far_target_respects_limits_and_arrives(tx, ty, tz, speed, accel):
    t = Trajectory()
    t.reset((0.0, 0.0, 0.0))
    up, dn = 2.5, 1.5
    for _ in range(int(200 / DT)):
        t.step_xy(DT, speed, accel, target=(tx, ty))
        t.step_z(DT, up, dn, accel, target=tz)
        assert math.hypot(t.vel[0], t.vel[1]) <= speed + 1e-9
        assert math.hypot(t.acc[0], t.acc[1]) <= accel + 1e-9
        assert -dn - 1e-9 <= t.vel[2] <= up + 1e-9
        assert abs(t.acc[2]) <= accel + 1e-9
        if t.arrived_xy and t.arrived_z:
            break
    assert t.arrived_xy and t.arrived_z
    assert (t.pos[0], t.pos[1], t.pos[2]) == (tx, ty, tz)
    assert t.vel == [0.0, 0.0, 0.0]


def test_far_target_cruises_at_the_set_speed():
    t = Trajectory()
    t.reset((0.0, 0.0, 0.0))
    top = 0.0
    for _ in range(int(30 / DT)):
        t.step_xy(DT, 5.0, 2.5, target=(200.0, 0.0))
        top = max(top, t.vel[0])
    assert top == pytest.approx(5.0)
    assert 130.0 < t.pos[0] < 150.0    # 30 s at <= 5 m/s after a 2 s ramp: still on the way


def test_moving_target_is_tracked_with_its_velocity():
    t = Trajectory()
    t.reset((0.0, 0.0, 0.0))
    for i in range(int(20 / DT)):
        time_s = i * DT
        t.step_xy(DT, 5.0, 2.5, target=(2.0 * time_s, 3.0), target_vel=(2.0, 0.0))
    time_s = int(20 / DT) * DT
    assert t.pos[0] == pytest.approx(2.0 * (time_s - DT), abs=0.05)
    assert t.pos[1] == pytest.approx(3.0, abs=0.01)
    assert t.vel[0] == pytest.approx(2.0, abs=0.01)


def test_velocity_mode_integrates_and_stops():
    t = Trajectory()
    t.reset((1.0, 2.0, 3.0))
    for _ in range(int(5 / DT)):
        t.step_xy(DT, 5.0, 2.5, vel_cmd=(1.0, -1.0))
        t.step_z(DT, 2.0, 1.0, 2.5, vel_cmd=5.0)      # clipped to the climb limit
    assert t.vel[0] == pytest.approx(1.0) and t.vel[1] == pytest.approx(-1.0)
    assert t.vel[2] == pytest.approx(2.0)
    for _ in range(int(3 / DT)):
        t.step_xy(DT, 5.0, 2.5, vel_cmd=(0.0, 0.0))
        t.step_z(DT, 2.0, 1.0, 2.5, vel_cmd=0.0)
    assert t.vel == [0.0, 0.0, 0.0]
    held = list(t.pos)
    t.step_xy(DT, 5.0, 2.5, vel_cmd=(0.0, 0.0))
    assert t.pos == held


def test_leash_pulls_the_setpoint_back():
    t = Trajectory()
    t.reset((10.0, 0.0, 5.0))
    assert t.leash((0.0, 0.0, 0.0), 3.0, 1.0)
    assert math.hypot(t.pos[0], t.pos[1]) == pytest.approx(3.0)
    assert t.pos[2] == pytest.approx(1.0)
    assert not t.leash((0.0, 0.0, 0.0), 3.0, 1.0)


def test_yaw_slew_takes_the_short_way_at_the_rate_limit():
    y = YawSlew()
    y.reset(math.radians(170))
    rate = math.radians(90)
    y.step_to(math.radians(-170), rate, 0.1)        # 20 deg away through +-180
    assert y.rate == pytest.approx(math.radians(90))
    for _ in range(10):
        y.step_to(math.radians(-170), rate, 0.1)
    assert y.psi == pytest.approx(math.radians(-170))
    assert y.rate == pytest.approx(0.0)
