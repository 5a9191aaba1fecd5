"""Commander state machine against scripted sensor samples (no physics): arming checks,
mode rules, refusals with reasons, frames of the status, home, reboot."""
import math

import pytest

from firmware_sim.commander.api import MODES, VehicleStatus
from firmware_sim.commander.param_defs import COMMANDER_PARAMS, PROFILE_ALIASES
from firmware_sim.control.param_table import CASCADE_PARAMS
from firmware_sim.types import AttitudeSetpoint, PositionSetpoint
from support.commander_rig import HOME, Rig


@pytest.fixture
def rig():
    r = Rig()
    r.run(0.1)
    return r


def test_parameter_names_fit_mavlink_and_aliases_point_at_real_names():
    from firmware_sim.commander.failsafes import FAILSAFE_PARAMS
    from firmware_sim.nav.geofence import FENCE_PARAMS
    from firmware_sim.nav.rally import RALLY_PARAMS
    names = {d.name for d in COMMANDER_PARAMS + FAILSAFE_PARAMS + FENCE_PARAMS + RALLY_PARAMS}
    assert all(len(n) <= 16 for n in names)
    assert {"PILOT_TKO_ALT_M", "WP_SPD", "LAND_SPD_MS", "RTL_ALT_M", "DISARM_DELAY", "BATT_CAPACITY"} <= names
    assert not names & {d.name for d in CASCADE_PARAMS}
    from firmware_sim.estimator import ESTIMATOR_PARAMS
    from mavquad.sim.sensors import SENSOR_PARAMS
    # aliases may name the cascade's (ANGLE_MAX_DEG), the estimator's and the sensors' too
    targets = names | {d.name for d in CASCADE_PARAMS + ESTIMATOR_PARAMS + SENSOR_PARAMS}
    for aliases in PROFILE_ALIASES.values():
        for alias, ours, scale in aliases:
            assert ours in targets and len(alias) <= 16 and scale > 0


def test_disarmed_gives_no_setpoint_and_status_is_landed(rig):
    assert rig.run() is None
    s = rig.c.status()
    assert isinstance(s, VehicleStatus)
    assert (s.armed, s.mode, s.landed) == (False, "STABILIZE", True)
    assert (s.home_lat_deg, s.home_lon_deg, s.home_alt_m) == HOME
    assert (s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m) == HOME
    assert s.battery_v == 16.8 and s.battery_remaining_pct == 100


def test_arm_then_ground_idle_then_disarm(rig):
    assert rig.c.set_mode("GUIDED") is None
    assert rig.c.arm() is None
    sp = rig.run()
    assert isinstance(sp, AttitudeSetpoint)              # ground idle: attitude loop alone
    assert sp.thrust_n == pytest.approx(0.1 * rig.fw.cascade.hover_thrust_n)
    assert rig.c.status().armed
    assert rig.c.arm() is None                           # already armed: accepted, no change
    assert rig.c.disarm() is None
    assert rig.run() is None


@pytest.mark.parametrize("mode", ["RTL", "LAND"])
def test_arming_refused_in_modes_that_cannot_arm(rig, mode):
    assert rig.c.set_mode(mode) is None
    reason = rig.c.arm()
    assert reason and mode in reason
    assert not rig.c.status().armed
    assert rig.c.arm(force=True) is None                 # force skips the checks
    assert rig.c.status().armed


def test_brake_arming_per_profile(rig):
    """ArduCopter's ModeBrake::allows_arming() is false; PX4 arms in Hold."""
    assert rig.c.set_mode("BRAKE") is None
    reason = rig.c.arm()
    assert reason == "mode BRAKE is not armable" and reason.key == "mode_not_armable"
    px4 = Rig(guided_is_offboard=True)
    px4.run()
    assert px4.c.set_mode("BRAKE") is None
    assert px4.c.arm() is None


def test_arming_refused_when_tilted(rig):
    rig.state["phi_rad"] = math.radians(40)
    rig.run()
    reason = rig.c.arm()
    assert reason and "tilted" in reason


def test_arming_refused_on_low_battery_and_inconsistent_parameters(rig):
    rig.battery_v = 13.0
    rig.run()
    assert "battery low" in rig.c.arm()
    rig.battery_v = 16.8
    rig.run()
    rig.params.set("BATT_LOW_VOLT", 13.0)                # not above the critical level
    assert "parameters inconsistent" in rig.c.arm()
    rig.params.set("BATT_LOW_VOLT", 14.0)
    rig.params.set("ARMING_CHECK", 0)
    rig.battery_v = 13.0
    rig.run()
    assert rig.c.arm() is None                           # checks disabled


def test_arming_refused_in_the_air_and_disarm_refused_in_flight(rig):
    rig.fly_at(10.0)
    rig.state["vz_m_s"] = -2.0
    rig.run(2.0)
    assert not rig.c.status().landed
    assert rig.c.arm() == "not landed"
    assert rig.c.set_mode("GUIDED") is None
    assert rig.c.arm(force=True) is None
    rig.run(0.5)
    assert isinstance(rig.fw.position_setpoint, PositionSetpoint)   # holds where it is
    assert "in flight" in rig.c.disarm()
    assert rig.c.status().armed
    assert rig.c.disarm(force=True) is None
    assert not rig.c.status().armed


def test_stabilize_arming_needs_throttle_low(rig):
    rig.c.manual_control(0.0, 0.0, 0.6, 0.0)
    rig.run()
    assert rig.c.arm() == "throttle too high"
    rig.c.manual_control(0.0, 0.0, 0.0, 0.0)
    assert rig.c.arm() is None


def test_mode_rules(rig):
    assert rig.c.set_mode("AUTO") == "AUTO: no mission"
    assert "unknown mode" in rig.c.set_mode("ACRO")
    for mode in MODES:
        if mode not in ("AUTO", "CIRCLE", "FOLLOW"):
            assert rig.c.set_mode(mode) is None
            assert rig.c.status().mode == mode
    assert rig.c.set_mode("CIRCLE") == "CIRCLE needs the vehicle flying"     # test_circle.py


def test_reentering_the_current_mode_changes_nothing(rig):
    rig.c.set_mode("GUIDED")
    rig.c.arm()
    rig.run()
    assert rig.c.takeoff(5.0) is None
    rig.run(0.5)
    before = (rig.c.takeoff_z, tuple(rig.c.traj.pos), tuple(rig.c.traj.vel))
    assert rig.c.set_mode("GUIDED") is None
    assert (rig.c.takeoff_z, tuple(rig.c.traj.pos), tuple(rig.c.traj.vel)) == before
    assert rig.c.status().in_takeoff


def test_takeoff_rules(rig):
    assert rig.c.takeoff(5.0) == "not armed"
    rig.c.arm()
    assert "out of range" in rig.c.takeoff(-3.0)
    assert rig.c.takeoff(float("nan")) is None           # NaN: the take-off altitude parameter
    assert rig.c.status().mode == "GUIDED"               # switched to GUIDED (PX4-style takeoff)
    assert rig.c.takeoff_z == pytest.approx(rig.params["PILOT_TKO_ALT_M"])
    sp = rig.run(1.0)
    assert isinstance(sp, PositionSetpoint) and sp.z_m > 0.1 and sp.vz_m_s > 0.0


def test_guided_target_sent_before_the_mode_switch_is_applied(rig):
    rig.c.arm()
    rig.fly_at(5.0)
    rig.run(1.0)
    assert rig.c.set_position_target((1.0, 2.0, -6.0), None, None, 0.5, None) is None
    assert rig.c.guided.kind == "hold"                   # not GUIDED yet
    assert rig.c.set_mode("GUIDED") is None
    assert rig.c.guided.kind == "pos"
    assert rig.c.guided.pos == (1.0, -2.0, 6.0)          # NED -> paper frame
    assert rig.c.guided.psi == pytest.approx(-0.5)


def test_guided_setpoint_conversions_and_refusals(rig):
    rig.c.set_mode("GUIDED")
    assert rig.c.set_position_target(None, None, None, None, None) == "empty setpoint"
    assert "HOME_MAX_DIST" in rig.c.set_position_target((1e6, 0.0, 0.0), None, None, None, None)
    assert rig.c.set_position_target(None, (1.0, 2.0, -0.5), None, None, 0.3) is None
    g = rig.c.guided
    assert g.kind == "vel" and g.vel == (1.0, -2.0, 0.5) and g.psi_rate == pytest.approx(-0.3)
    assert "beyond" in rig.c.set_attitude_target(1.5, 0.0, None, None, 0.5)
    assert "thrust" in rig.c.set_attitude_target(0.1, 0.0, None, None, 1.5)


def test_reposition_needs_flight(rig):
    assert rig.c.reposition((1.0, 1.0, -5.0), None) == "not armed"
    rig.c.arm()
    assert "not flying" in rig.c.reposition((1.0, 1.0, -5.0), None)


def test_set_speed_and_home(rig):
    assert rig.c.set_speed(3.0, None) is None
    assert rig.c.ctx.wp_speeds()[0] == 3.0
    assert "above" in rig.c.set_speed(500.0, None)
    assert rig.c.set_home(float("nan"), 0.0, 0.0) == "home not finite"
    assert "too far" in rig.c.set_home(HOME[0] + 1.0, HOME[1], HOME[2])
    lat = HOME[0] + 100.0 / 111_000.0                    # ~100 m north
    assert rig.c.set_home(lat, HOME[1], HOME[2] + 2.0) is None
    s = rig.c.status()
    assert s.home_lat_deg == lat
    assert s.home_ned_m[0] == pytest.approx(100.0, rel=0.01)
    assert s.home_ned_m[2] == pytest.approx(-2.0, abs=1e-6)
    rig.c.arm()                                           # a home set by the user stays
    assert rig.c.status().home_lat_deg == lat


def test_home_moves_to_the_arming_position(rig):
    rig.state["x_m"] = 3.0                                # 3 m north of the origin
    rig.run()
    rig.c.arm()
    s = rig.c.status()
    assert s.home_ned_m[0] == pytest.approx(3.0)
    assert s.home_lat_deg > HOME[0]


def test_status_is_ned_frd(rig):
    rig.state.update(x_m=1.0, y_m=2.0, z_m=3.0, vx_m_s=0.1, vy_m_s=0.2, vz_m_s=0.3,
                     phi_rad=0.1, theta_rad=0.2, psi_rad=0.3, wx_rad_s=0.01, wy_rad_s=0.02, wz_rad_s=0.03)
    rig.on_ground = False
    rig.run()
    s = rig.c.status()
    assert s.pos_ned_m == (1.0, -2.0, -3.0)
    assert s.vel_ned_m_s == (0.1, -0.2, -0.3)
    assert (s.roll_rad, s.pitch_rad, s.yaw_rad) == pytest.approx((0.1, -0.2, -0.3))
    assert s.rate_frd_rad_s == (0.01, -0.02, -0.03)


def test_reboot_refused_armed_then_resets_and_calls_the_host(rig):
    rig.c.set_mode("GUIDED")
    rig.c.arm()
    assert rig.c.reboot() == "disarm first"
    rig.c.disarm()
    rig.c.set_home(HOME[0] + 1e-4, HOME[1], HOME[2])
    assert rig.c.reboot() is None
    assert rig.reboots == 1
    s = rig.c.status()
    assert (s.mode, s.armed, s.home_lat_deg) == ("STABILIZE", False, HOME[0])


def test_auto_disarm_after_idle_on_the_ground(rig):
    rig.c.set_mode("GUIDED")
    rig.c.arm()
    rig.run(rig.params["DISARM_DELAY"] - 1.0)
    assert rig.c.status().armed
    rig.run(1.5)
    assert not rig.c.status().armed
    assert any(text == "Disarming motors" for _, text in rig.c.pop_messages())   # ArduCopter SITL


def test_land_on_the_ground_disarms_after_the_delay(rig):
    rig.c.set_mode("GUIDED")
    rig.c.arm()
    rig.c.set_mode("LAND")
    rig.run(rig.params["LAND_DISARM_S"] - 0.5)
    assert rig.c.status().armed
    rig.run(1.0)
    assert not rig.c.status().armed


def test_manual_control_lost_in_stabilize_flight_lands(rig):
    rig.c.manual_control(0.0, 0.0, 0.0, 0.0)
    rig.c.arm()
    rig.c.manual_control(0.0, 0.0, 0.5, 0.0)
    rig.fly_at(5.0)
    rig.run(0.5)
    assert rig.c.status().mode == "STABILIZE"
    rig.run(rig.params["MAN_TIMEOUT"] + 0.2)              # no more sticks
    assert rig.c.status().mode == "LAND"
    assert rig.c.status().in_landing


def test_battery_failsafe_rtl_after_the_timer(rig):
    rig.fly_at(5.0)
    rig.run(0.5)
    rig.c.set_mode("GUIDED")
    assert rig.c.arm(force=True) is None                   # armed in the air: holds 5 m
    rig.run(1.0)
    assert rig.c.flying
    rig.battery_v = 13.8                                   # below BATT_LOW_VOLT
    rig.run(rig.params["BATT_LOW_TIMER"] - 1.0)
    assert rig.c.status().mode == "GUIDED"
    rig.run(1.5)
    assert rig.c.status().mode == "RTL"
    assert any("Battery low" in text for _, text in rig.c.pop_messages())


def test_consumed_charge_and_remaining(rig):
    rig.battery_a = 36.0                                    # 10 mAh per second
    rig.run(10.0)
    s = rig.c.status()
    assert s.battery_consumed_mah == pytest.approx(100.0, rel=0.01)
    assert s.battery_remaining_pct == 98                    # of 5000 mAh
