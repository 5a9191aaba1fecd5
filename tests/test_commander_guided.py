"""Closed-loop GUIDED details: offboard take-off from the ground, reposition, attitude,
acceleration and yaw-rate targets, speed changes, modes switched in flight."""
import math

import pytest

from support.flight import Flight, alt


def test_offboard_position_target_on_the_ground_takes_off_px4_style():
    f = Flight()
    assert f.c.set_position_target((0.0, 0.0, -4.0), None, None, 0.0, None) is None  # before mode
    assert f.c.set_mode("GUIDED") is None
    assert f.c.arm() is None
    assert f.c.set_position_target((0.0, 0.0, -4.0), None, None, 0.0, None) is None
    assert f.run(10.0, until=lambda s: abs(alt(s) - 4.0) < 0.1)
    assert not f.c.status().landed


def test_target_at_ground_level_does_not_take_off():
    f = Flight()
    f.c.set_mode("GUIDED")
    f.c.arm()
    f.c.set_position_target((0.0, 0.0, 0.0), None, None, None, None)
    f.run(2.0)
    assert f.vehicle.plant.on_ground and f.c.status().landed


def test_reposition_flies_there_with_the_changed_speed():
    f = Flight()
    f.takeoff(5.0)
    assert f.c.set_speed(2.0, None) is None
    assert f.c.reposition((10.0, float("nan"), float("nan")), math.radians(-90)) is None
    f.log.clear()
    assert f.run(15.0, until=lambda s: abs(s.pos_ned_m[0] - 10.0) < 0.1)
    s = f.c.status()
    assert abs(s.pos_ned_m[1]) < 0.05 and alt(s) == pytest.approx(5.0, abs=0.1)   # NaN kept
    assert max(math.hypot(*st.vel_ned_m_s[:2]) for _, st in f.log) < 2.3
    f.run(2.0)
    assert math.degrees(f.c.status().yaw_rad) == pytest.approx(-90.0, abs=1.0)


def test_attitude_target_tilts_and_a_stopped_stream_holds():
    f = Flight(GUID_TIMEOUT=1.0)
    f.takeoff(5.0)
    hover = f.vehicle.firmware.cascade.hover_thrust_n / f.vehicle.firmware.cascade.max_thrust_n
    for _ in range(10):                                          # 10 Hz for 1 s
        roll = math.radians(10.0)
        assert f.c.set_attitude_target(roll, 0.0, None, 0.0, hover / math.cos(roll)) is None
        f.run(0.1)
    s = f.c.status()
    assert math.degrees(s.roll_rad) == pytest.approx(10.0, abs=1.0)
    assert s.vel_ned_m_s[1] > 0.5                                # rolled right: moves east
    assert f.vehicle.firmware.position_setpoint is None          # attitude loop alone
    f.run(5.0)                                                   # stream stopped: hold
    s = f.c.status()
    assert math.hypot(*s.vel_ned_m_s) < 0.1 and abs(s.roll_rad) < math.radians(1.0)
    assert f.vehicle.firmware.position_setpoint is not None


def test_acceleration_target_speeds_up_and_yaw_rate_turns():
    f = Flight()
    f.takeoff(5.0)
    for _ in range(20):
        f.c.set_position_target(None, None, (1.0, 0.0, 0.0), None, math.radians(30))
        f.run(0.1)
    s = f.c.status()
    assert s.vel_ned_m_s[0] == pytest.approx(2.0, abs=0.3)       # 1 m/s^2 for 2 s
    assert math.degrees(s.yaw_rad) == pytest.approx(60.0, abs=6.0)   # 30 deg/s for 2 s, east of north


def test_mode_switches_in_flight_are_bumpless():
    f = Flight()
    f.takeoff(5.0)
    f.sticks = (0.0, 0.0, 0.5, 0.0)
    for mode in ("LOITER", "POSHOLD", "ALT_HOLD", "BRAKE", "GUIDED", "STABILIZE", "GUIDED"):
        f.log.clear()
        assert f.c.set_mode(mode) is None
        f.run(2.0)
        for _, st in f.log:
            assert abs(alt(st) - 5.0) < 0.5, mode
            assert abs(st.roll_rad) < math.radians(3) and abs(st.pitch_rad) < math.radians(3), mode
    assert f.c.status().mode == "GUIDED"


def test_stabilize_in_flight_refused_without_sticks():
    f = Flight()
    f.takeoff(3.0)
    assert "manual control" in f.c.set_mode("STABILIZE")
    assert f.c.status().mode == "GUIDED"


def test_target_sent_before_arming_is_kept_at_arming():
    f = Flight()
    assert f.c.set_mode("GUIDED") is None
    assert f.c.set_position_target((0.0, 0.0, -3.0), None, None, None, None) is None
    assert f.c.arm() is None                      # no further setpoint after arming
    assert f.run(10.0, until=lambda s: abs(alt(s) - 3.0) < 0.1)


def test_takeoff_without_altitude_uses_the_parameter():
    f = Flight(PILOT_TKO_ALT_M=3.5)
    f.c.arm()                                        # in STABILIZE, no sticks: throttle low
    assert f.c.takeoff(None) is None                 # PX4-style: NaN altitude, no mode command
    assert f.c.status().mode == "GUIDED"
    assert f.run(10.0, until=lambda s: not s.in_takeoff)
    f.run(3.0)
    assert alt(f.c.status()) == pytest.approx(3.5, abs=0.1)


def test_alt_hold_and_loiter_sticks_are_body_relative_facing_west():
    # LOIT_SPEED_MS 5 m/s: reached within the 4 s of full stick (ArduCopter's default
    # LOIT_SPEED, 12.5 m/s capped at SPD_MAX_MS 12, takes longer at LOIT_ACC_MAX_M)
    f = Flight(LOIT_SPEED_MS=5.0)
    f.takeoff(5.0)
    f.c.set_position_target(None, None, None, math.radians(-90), None)   # face west
    f.run(3.0)
    f.sticks = (0.0, 0.4, 0.5, 0.0)                  # roll right: to the north when facing west
    f.run(0.1)
    assert f.c.set_mode("ALT_HOLD") is None
    f.run(2.0)
    v = f.c.status().vel_ned_m_s
    assert v[0] > 1.0 and abs(v[1]) < 0.3
    f.sticks = (-1.0, 0.0, 0.5, 0.0)                 # stick back: east when facing west
    f.run(0.1)
    assert f.c.set_mode("LOITER") is None
    f.run(4.0)
    v = f.c.status().vel_ned_m_s
    assert v[1] == pytest.approx(f.params["LOIT_SPEED_MS"], abs=0.3) and abs(v[0]) < 0.3


def test_loiter_holds_position_against_wind():
    from firmware_sim.airframe import TABLE_3_1
    from dataclasses import replace
    from mavquad.sim.plant import PlantConfig
    drag = replace(TABLE_3_1, kd_x_n_s_m=0.3, kd_y_n_s_m=0.3, kd_z_n_s_m=0.3)
    f = Flight(plant_kw=dict(airframe=drag, plant_config=PlantConfig(wind_xyz_m_s=(3.0, 0.0, 0.0))))
    f.takeoff(5.0)
    f.sticks = (0.0, 0.0, 0.5, 0.0)
    f.run(0.1)
    assert f.c.set_mode("LOITER") is None
    held = f.ned()
    f.run(10.0)
    s = f.c.status()
    assert abs(s.pitch_rad) > math.radians(2.0), "no wind force: the test tests nothing"
    assert math.dist(f.ned(), held) < 0.3
