"""Closed-loop flights: the commander as the setpoint source of the lead's Vehicle (plant +
firmware in lockstep, as fast as possible).  Each test asserts what the vehicle did."""
import math

import pytest

from support.flight import Flight, alt


def test_takeoff_reaches_5_m_without_overshoot():
    f = Flight()
    assert f.c.set_mode("GUIDED") is None
    assert f.c.arm() is None
    assert f.c.status().landed
    assert f.c.takeoff(5.0) is None
    assert f.run(15.0, until=lambda s: not s.in_takeoff), "take-off never completed"
    t_done = f.t_s
    f.run(3.0)
    s = f.c.status()
    assert alt(s) == pytest.approx(5.0, abs=0.1)
    assert not s.landed and s.armed and s.mode == "GUIDED"
    assert max(alt(st) for _, st in f.log) < 5.3
    assert t_done < 6.0                      # 5 m at 2.5 m/s plus the ramps
    assert max(-st.vel_ned_m_s[2] for _, st in f.log) <= f.params["WP_SPD_UP"] + 0.3


def test_guided_position_target_is_tracked_at_the_set_speed():
    f = Flight()
    f.takeoff(5.0)
    assert f.c.set_position_target((20.0, 10.0, -8.0), None, None, math.radians(90), None) is None
    f.log.clear()
    reached = f.run(20.0, until=lambda s: math.dist(s.pos_ned_m, (20.0, 10.0, -8.0)) < 0.2)
    assert reached, f"target not reached: {f.c.status().pos_ned_m}"
    f.run(3.0)
    s = f.c.status()
    assert math.dist(f.ned(), (20.0, 10.0, -8.0)) < 0.1
    assert math.degrees(s.yaw_rad) == pytest.approx(90.0, abs=1.0)
    top = max(math.hypot(*st.vel_ned_m_s[:2]) for _, st in f.log)
    assert 4.5 < top < f.params["WP_SPD"] + 0.3       # cruised at WP_SPD, never beyond
    # the cascade tracked the moving setpoint closely (no saturation on the 22 m step)
    assert max(math.dist(st.pos_ned_m, st.pos_sp_ned_m) for _, st in f.log) < 0.5


def test_guided_velocity_target_then_timeout_stops():
    f = Flight(GUID_TIMEOUT=1.0)
    f.takeoff(5.0)
    assert f.c.set_position_target(None, (0.0, 2.0, 0.0), None, None, None) is None
    f.run(0.9)
    f.c.set_position_target(None, (0.0, 2.0, 0.0), None, None, None)
    f.run(0.9)
    s = f.c.status()
    assert s.vel_ned_m_s[1] == pytest.approx(2.0, abs=0.2)          # east at 2 m/s
    assert abs(s.vel_ned_m_s[0]) < 0.1
    f.run(4.0)                                                      # stream stopped
    assert math.hypot(*f.c.status().vel_ned_m_s) < 0.1


def test_land_descends_touches_down_and_disarms():
    # WP_ACC_Z 2.5 m/s^2: the rate below 2.5 m is LAND_SPD_MS only if the descent slows from
    # WP_SPD_DN within the half metre under LAND_ALT_LOW_M (ArduCopter's default WPNAV_ACCEL_Z,
    # 1 m/s^2, needs a metre)
    f = Flight(LAND_ALT_LOW_M=3.0, WP_ACC_Z=2.5)
    f.takeoff(6.0)
    start = f.ned()
    assert f.c.land() is None
    f.log.clear()
    assert f.run(30.0, until=lambda s: not s.armed), "never disarmed"
    s = f.c.status()
    assert s.landed and f.vehicle.plant.on_ground
    assert math.dist(f.ned()[:2], start[:2]) < 0.2
    # descended at the high rate above LAND_ALT_LOW_M and at LAND_SPD_MS below it
    low = [st.vel_ned_m_s[2] for _, st in f.log if 0.3 < alt(st) < 2.5]
    assert max(low) == pytest.approx(f.params["LAND_SPD_MS"], abs=0.1)
    assert max(st.vel_ned_m_s[2] for _, st in f.log) > 1.0
    assert any(st.in_landing for _, st in f.log)
    assert f.run(1.0) and f.vehicle.firmware.motor_command == (0.0, 0.0, 0.0, 0.0)


def test_rtl_climbs_returns_and_lands_within_1_m_of_home():
    f = Flight(RTL_ALT_M=8.0, LAND_ALT_LOW_M=2.0)
    f.takeoff(4.0)
    f.c.set_position_target((15.0, -10.0, -4.0), None, None, None, None)
    assert f.run(20.0, until=lambda s: math.dist(s.pos_ned_m, (15.0, -10.0, -4.0)) < 0.3)
    assert f.c.return_to_launch() is None
    f.log.clear()
    assert f.run(60.0, until=lambda s: not s.armed), "RTL never finished"
    assert f.vehicle.plant.on_ground
    assert math.hypot(*f.ned()[:2]) < 1.0
    assert max(alt(st) for _, st in f.log) == pytest.approx(8.0, abs=0.3)     # climbed first
    # it climbed before it left: no horizontal progress below 7 m on the way out
    for _, st in f.log:
        if alt(st) < 7.0 and math.hypot(*st.pos_ned_m[:2]) > 10.0:
            assert math.dist(st.pos_ned_m[:2], (15.0, -10.0)) < 0.5


def test_brake_stops_and_holds():
    f = Flight()
    f.takeoff(5.0)
    for _ in range(4):                           # a 1 Hz velocity stream (GUID_TIMEOUT 3 s)
        f.c.set_position_target(None, (4.0, 0.0, 0.0), None, None, None)
        f.run(1.0)
    assert f.c.status().vel_ned_m_s[0] == pytest.approx(4.0, abs=0.2)
    x0 = f.ned()[0]
    assert f.c.set_mode("BRAKE") is None
    f.run(3.0)
    stopped = f.ned()
    assert math.hypot(*f.c.status().vel_ned_m_s) < 0.1
    assert stopped[0] - x0 < 4.0 ** 2 / (2 * 5.0) + 1.5           # braked near its limit
    f.run(3.0)
    assert math.dist(f.ned(), stopped) < 0.1
    assert f.c.status().mode == "BRAKE"


def test_stabilize_centred_sticks_stay_level_and_stick_forward_flies_north():
    f = Flight()
    f.takeoff(5.0)
    f.sticks = (0.0, 0.0, 0.5, 0.0)
    f.run(0.1)
    assert f.c.set_mode("STABILIZE") is None
    f.log.clear()
    f.run(5.0)
    for _, st in f.log:
        assert abs(st.roll_rad) < math.radians(0.5) and abs(st.pitch_rad) < math.radians(0.5)
        assert isinstance(f.vehicle.firmware.attitude_setpoint.thrust_n, float)
    assert f.vehicle.firmware.position_setpoint is None            # attitude loop alone
    assert abs(alt(f.c.status()) - 5.0) < 1.0
    # stick forward: nose down (negative pitch), the vehicle accelerates north
    f.sticks = (0.5, 0.0, 0.55, 0.0)
    f.run(1.5)
    s = f.c.status()
    assert math.degrees(s.pitch_rad) == pytest.approx(-0.5 * f.params["PILOT_TILT_DEG"], abs=1.0)
    assert s.vel_ned_m_s[0] > 1.0 and abs(s.vel_ned_m_s[1]) < 0.2


def test_alt_hold_roll_stick_flies_east_holding_altitude():
    f = Flight()
    f.takeoff(5.0)
    f.sticks = (0.0, 0.3, 0.5, 0.0)
    f.run(0.1)
    assert f.c.set_mode("ALT_HOLD") is None
    f.log.clear()
    f.run(3.0)
    s = f.c.status()
    assert math.degrees(s.roll_rad) == pytest.approx(0.3 * f.params["PILOT_TILT_DEG"], abs=1.0)
    assert s.vel_ned_m_s[1] > 1.0                                     # east
    assert all(abs(alt(st) - 5.0) < 0.3 for _, st in f.log)
    f.sticks = (0.0, 0.0, 1.0, 0.0)                                   # full throttle: climb
    f.run(3.0)
    assert -f.c.status().vel_ned_m_s[2] == pytest.approx(f.params["PILOT_SPD_UP"], abs=0.2)


def test_loiter_stick_moves_the_setpoint_body_relative_and_release_holds():
    # LOIT_SPEED_MS 5 m/s: reached within the 4 s of full stick (ArduCopter's default
    # LOIT_SPEED, 12.5 m/s capped at SPD_MAX_MS 12, takes longer at LOIT_ACC_MAX_M)
    f = Flight(LOIT_SPEED_MS=5.0)
    f.takeoff(5.0)
    f.c.set_position_target(None, None, None, math.radians(90), None)    # face east
    f.run(3.0)
    f.sticks = (1.0, 0.0, 0.5, 0.0)                                   # full forward
    f.run(0.1)
    assert f.c.set_mode("LOITER") is None
    f.run(4.0)
    s = f.c.status()
    assert s.vel_ned_m_s[1] == pytest.approx(f.params["LOIT_SPEED_MS"], abs=0.3)   # east
    assert abs(s.vel_ned_m_s[0]) < 0.2
    f.sticks = (0.0, 0.0, 0.5, 0.0)
    f.run(4.0)
    held = f.ned()
    f.run(2.0)
    assert math.dist(f.ned(), held) < 0.05
    assert abs(alt(f.c.status()) - 5.0) < 0.3


def test_loiter_takes_off_on_throttle_and_lands_on_throttle_down():
    f = Flight()
    f.sticks = (0.0, 0.0, 0.0, 0.0)
    f.run(0.1)
    assert f.c.set_mode("LOITER") is None
    assert f.c.arm() is None
    f.sticks = (0.0, 0.0, 1.0, 0.0)
    f.run(3.0)
    assert alt(f.c.status()) > 3.0
    f.sticks = (0.0, 0.0, 0.0, 0.0)
    assert f.run(15.0, until=lambda s: s.landed)
    f.run(1.0)
    assert f.vehicle.plant.on_ground and f.c.status().armed
    assert not f.c.flying                                             # ground idle
    assert f.run(f.params["DISARM_DELAY"] + 1.0, until=lambda s: not s.armed)


def test_refused_arming_gives_a_reason_and_the_motors_stay_off():
    f = Flight(soc=0.02)                                              # nearly flat pack
    assert f.c.set_mode("GUIDED") is None
    reason = f.c.arm()
    assert reason is not None and "battery low" in reason
    f.run(1.0)
    assert not f.c.status().armed and f.vehicle.firmware.motor_command == (0.0, 0.0, 0.0, 0.0)
    assert f.c.set_mode("LAND") is None
    assert "not armable" in f.c.arm()


def test_battery_drains_in_flight():
    f = Flight()
    f.takeoff(5.0)
    f.run(10.0)
    s = f.c.status()
    assert 8.0 < s.battery_a < 14.0                                    # hover current
    assert s.battery_v < 16.8
    assert s.battery_consumed_mah == pytest.approx(f.vehicle.battery.consumed_mah, rel=0.02)
    assert s.battery_remaining_pct < 100


def test_disarm_in_flight_refused_unless_forced():
    f = Flight()
    f.takeoff(3.0)
    assert "in flight" in f.c.disarm()
    assert f.c.status().armed
    assert f.c.disarm(force=True) is None
    assert f.run(5.0, until=lambda s: s.landed)
    assert f.vehicle.plant.on_ground
