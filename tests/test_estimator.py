"""The estimator on the simulated sensors, in vehicle time: convergence, error bounds,
the arming checks it feeds (with each profile's words), GPS loss and the telemetry."""
import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.firmware import FixedSetpoint
from firmware_sim.mavlink import telemetry
from firmware_sim.types import PositionSetpoint
from mavquad.experiments.step import run_step, settle
from mavquad.host.session import Session
from mavquad.sim.plant import hover_state
from mavquad.sim.vehicle import build_vehicle

POS_BITS = mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_PRED_POS_HORIZ_ABS


def fly_until(session, t_s):
    v = session.vehicle
    while v.t_us < t_s * 1e6:
        v.step()


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs))


def test_ideal_is_the_default_of_the_session_and_build_vehicle():
    s = Session([])
    assert s.sensors == "ideal" and s.vehicle.sensors is None
    fly_until(s, 0.1)
    assert s.commander.status().estimator is None
    assert build_vehicle(None).sensors is None


@pytest.mark.parametrize("profile, refused", [
    ("ardupilot", "Arm: AHRS: EKF3 still initialising"),
    ("px4", "Preflight Fail: ekf2 missing data"),
])
def test_no_arming_before_the_estimator_converges(profile, refused):
    s = Session([], profile=profile, sensors="realistic", seed=1)
    fly_until(s, 0.5)
    reason = s.commander.prearm_reason()
    assert s.endpoint.personality.arm_refused(reason).text == refused
    assert s.commander.arm() is not None and not s.commander.armed
    fly_until(s, 2.0)                        # aligned at 0, settled at 1 s, GPS used at 1.1 s
    st = s.commander.status().estimator
    assert st.attitude_ok and st.pos_horiz_ok
    assert s.commander.prearm_reason() is None
    assert s.commander.arm() is None and s.commander.armed


@pytest.mark.parametrize("profile, refused", [
    ("ardupilot", "Arm: Need Position Estimate"),
    ("px4", "Preflight Fail: Estimator not using GPS"),
])
def test_without_gps_only_the_modes_without_position_arm(profile, refused):
    s = Session([], profile=profile, sensors="realistic", seed=2)
    s.vehicle.sensors.gps.fault = "off"
    fly_until(s, 3.0)
    assert s.commander.set_mode("LOITER") is None
    assert s.endpoint.personality.arm_refused(s.commander.prearm_reason()).text == refused
    assert s.commander.set_mode("ALT_HOLD") is None
    assert s.commander.prearm_reason() is None


def test_gps_loss_drops_the_position_flags_after_the_timeout_and_a_fix_restores_them():
    s = Session([], sensors="realistic", seed=3)
    fly_until(s, 3.0)
    st = s.commander.status()
    assert telemetry.estimator_flags(st.estimator) & POS_BITS == POS_BITS
    assert telemetry.gps_raw_int(st).fix_type == 3
    s.vehicle.sensors.gps.fault = "off"
    fly_until(s, 3.5)
    st = s.commander.status()
    assert telemetry.gps_raw_int(st).fix_type == mavlink.GPS_FIX_TYPE_NO_GPS
    fly_until(s, 4.5)                           # silent for over 1 s: unhealthy
    st = s.commander.status()
    assert not telemetry.sys_status(st, True, 0, 0).onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_GPS
    assert st.estimator.pos_horiz_ok           # dead reckoning until EST_NOAID_TOUT (5 s)
    fly_until(s, 8.5)
    st = s.commander.status()
    assert not st.estimator.pos_horiz_ok
    flags = telemetry.ekf_status_report(st).flags
    assert not flags & mavlink.EKF_POS_HORIZ_ABS and flags & mavlink.EKF_CONST_POS_MODE
    s.vehicle.sensors.gps.fault = "ok"
    fly_until(s, 10.0)                          # the checks pass again for EST_GPS_CHECK
    assert s.commander.status().estimator.pos_horiz_ok


def test_hover_error_bounds():
    sp = PositionSetpoint(x_m=0.0, y_m=0.0, z_m=10.0, psi_rad=0.0)
    v = build_vehicle(FixedSetpoint(sp), sensors="realistic", seed=5)
    v.plant.reset(hover_state(0, 0, 10))
    settle(v, hover_state(0, 0, 10))
    assert v.firmware.estimator.gyro_calibrated      # held still while booting
    est_pos, tilt, true_pos = [], [], []
    while v.t_us < 20_000_000:
        v.step()
        if v.t_us % 20_000 == 0:
            s, e = v.plant.state, v.firmware.last_sample.estimate
            est_pos.append(math.dist(s[:3], e[:3]))
            tilt.append(max(abs(e[6] - s[6]), abs(e[7] - s[7])))
            true_pos.append(math.dist(s[:3], (0.0, 0.0, 10.0)))
    assert rms(est_pos) < 0.3 and max(true_pos) < 0.8
    assert math.degrees(rms(tilt)) < 1.5
    assert min(est_pos) > 0.0                    # a real estimate, not the truth


def test_highres_imu_carries_a_new_sample_each_message_and_gps_raw_the_receiver():
    s = Session([], sensors="realistic", seed=4)
    fly_until(s, 2.0)
    a = telemetry.highres_imu(s.commander.status())
    s.vehicle.step()
    s.vehicle.step()
    s.vehicle.step()
    b = telemetry.highres_imu(s.commander.status())
    assert a.xacc != b.xacc and a.time_usec < b.time_usec
    assert b.zacc == pytest.approx(-9.8, abs=0.2) and b.fields_updated == 0x1BFF
    g = telemetry.gps_raw_int(s.commander.status())
    assert (g.fix_type, g.satellites_visible, g.eph, g.epv, g.h_acc, g.vel_acc) == (3, 10, 120, 180, 300, 100)
    assert telemetry.scaled_pressure(s.commander.status()).press_abs == pytest.approx(956.0, abs=0.5)


def test_sim_step_with_realistic_sensors_logs_the_estimate():
    r = run_step((1.0, 1.0, -11.0), math.radians(30), duration_s=6.0, sensors="realistic", seed=1)
    assert not r.diverged
    assert r.log.column("t_s")[0] == 0.0
    dn = r.log.column("north_m") - r.log.column("est_north_m")
    assert 0.0 < rms(dn) < 0.3
    assert abs(r.final_ned[0] - 1.0) < 0.5
    ideal = run_step((1.0, 1.0, -11.0), duration_s=2.0)
    assert (ideal.log.column("north_m") == ideal.log.column("est_north_m")).all()


def test_the_endpoint_streams_the_estimator_s_messages():
    """Through MavlinkEndpoint.poll (the sanitised snapshot): SYS_STATUS, EKF_STATUS_REPORT,
    GPS_RAW_INT and RAW_IMU built from the realistic sensors, before and after convergence."""
    s = Session([], sensors="realistic", seed=6)
    seen = {}
    while s.vehicle.t_us < 3_000_000:
        s.vehicle.step()
        if s.vehicle.t_us % 10_000 == 0:
            for msg, _ in s.endpoint.poll(s.vehicle.t_us):
                seen.setdefault(msg.get_type(), []).append((s.vehicle.t_us, msg))
    ekf = seen["EKF_STATUS_REPORT"]
    assert ekf[0][1].flags & mavlink.EKF_POS_HORIZ_ABS == 0 and ekf[-1][1].flags & mavlink.EKF_POS_HORIZ_ABS
    health = [m.onboard_control_sensors_health for _, m in seen["SYS_STATUS"]]
    assert not health[0] & mavlink.MAV_SYS_STATUS_AHRS and health[-1] & mavlink.MAV_SYS_STATUS_AHRS
    assert health[-1] & mavlink.MAV_SYS_STATUS_SENSOR_GPS
    assert seen["GPS_RAW_INT"][-1][1].satellites_visible == 10
    assert "RAW_IMU" in seen and "SCALED_PRESSURE" in seen


def test_sim_sensors_applies_at_reboot():
    s = Session([])
    fly_until(s, 0.5)
    s.params.set("SIM_SENSORS", 1)
    assert s.vehicle.sensors is None                  # read at start and at reboot only
    assert s.commander.reboot() is None
    assert s.sensors == "realistic" and s.vehicle.sensors is not None
    t0 = s.vehicle.t_us
    fly_until(s, t0 / 1e6 + 2.0)
    assert s.commander.status().estimator.pos_horiz_ok
