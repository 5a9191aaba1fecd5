"""Default telemetry, rate requests, one-shot requests, and what the telemetry says."""
from __future__ import annotations

import collections
import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.mavlink.streams import STREAMS
from support.mavlink_fakes import HOME, Rig, acks, of_type, types

REQUIRED_DEFAULT = {  # MAVLINK.md "Default streams", in Hz (lower bound)
    "HEARTBEAT": 1, "SYS_STATUS": 1, "GLOBAL_POSITION_INT": 5, "LOCAL_POSITION_NED": 5,
    "ATTITUDE": 10, "GPS_RAW_INT": 0.5, "EXTENDED_SYS_STATE": 1, "VFR_HUD": 0.5,
    "MISSION_CURRENT": 0.5, "BATTERY_STATUS": 0.5,
    "ATTITUDE_QUATERNION": 0.5, "SERVO_OUTPUT_RAW": 0.5, "HIGHRES_IMU": 0.5,
}


def rates(out, seconds):
    c = collections.Counter(types(out))
    return {k: v / seconds for k, v in c.items()}


def test_default_streams_without_any_request():
    rig = Rig()
    r = rates(rig.run(10.0), 10.0)
    for name, hz in REQUIRED_DEFAULT.items():
        assert r.get(name, 0) >= hz * 0.95, (name, r.get(name))
    assert r["ATTITUDE"] <= 11 and r["HEARTBEAT"] <= 1.1
    assert "ATTITUDE_TARGET" not in r                 # nothing tracked while disarmed
    # ArduPilot sends HOME_POSITION when home is set or asked for, never as a stream
    # (GCS_Common.cpp: MSG_HOME in no stream group; dronekit2's SITL suite asserts
    # home_location is None until the mission is downloaded); PX4 streams it at 0.5 Hz
    assert "HOME_POSITION" not in r and r["EKF_STATUS_REPORT"] >= 0.95
    px4 = rates(Rig(profile="px4").run(10.0), 10.0)
    assert px4["HOME_POSITION"] >= 0.4 and px4["ESTIMATOR_STATUS"] >= 0.4 and "EKF_STATUS_REPORT" not in px4


def test_streams_without_stream_params_in_store():
    from firmware_sim.params import ParamStore
    rig = Rig(store=ParamStore([]))
    r = rates(rig.run(2.0), 2.0)
    assert r["ATTITUDE"] >= 9.5 and r["HEARTBEAT"] >= 1


def test_targets_streamed_when_tracking():
    rig = Rig()
    rig.commander.pos_sp = (1.0, 2.0, -3.0)
    rig.commander.att_sp = (0.1, -0.05, 1.0)
    out = rig.run(1.0)
    pt = of_type(out, "POSITION_TARGET_LOCAL_NED")[0]
    assert (pt.x, pt.y, pt.z) == (1.0, 2.0, -3.0)
    assert pt.type_mask & mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
    assert not pt.type_mask & mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
    at = of_type(out, "ATTITUDE_TARGET")[0]
    roll, pitch, yaw = frames.ned_euler_from_quaternion(*at.q)
    assert roll == pytest.approx(0.1, abs=1e-6) and pitch == pytest.approx(-0.05, abs=1e-6)
    assert yaw == pytest.approx(1.0, abs=1e-6) and at.thrust == pytest.approx(0.5)


def test_set_message_interval_changes_and_disables():
    rig = Rig()
    rig.run(1.0)
    out = rig.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 100_000)
    assert acks(out)[0].result == mavlink.MAV_RESULT_ACCEPTED
    assert rates(rig.run(2.0), 2.0)["EXTENDED_SYS_STATE"] == pytest.approx(10, abs=0.6)
    rig.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, -1)
    assert "ATTITUDE" not in rates(rig.run(2.0), 2.0)
    rig.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, 0)   # default
    assert rates(rig.run(2.0), 2.0)["ATTITUDE"] == pytest.approx(10, abs=0.6)
    out = rig.cmd(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE)
    assert of_type(out, "MESSAGE_INTERVAL")[0].interval_us == 100_000


def test_set_message_interval_refusals():
    rig = Rig()
    out = rig.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 100_000)
    assert acks(out)[0].result == mavlink.MAV_RESULT_DENIED and of_type(out, "STATUSTEXT")
    out = rig.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, -1)       # heartbeat off: no
    assert acks(out)[0].result == mavlink.MAV_RESULT_DENIED
    out = rig.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, math.nan)
    assert acks(out)[0].result == mavlink.MAV_RESULT_DENIED
    assert rates(rig.run(1.0), 1.0)["HEARTBEAT"] >= 1


def test_stream_rate_parameter_acts_at_once():
    rig = Rig()
    rig.run(0.5)
    rig.params.set("SR_ATTITUDE", 20.0)
    assert rates(rig.run(2.0), 2.0)["ATTITUDE"] == pytest.approx(20, abs=1)
    rig.params.set("SR_ATTITUDE", 0.0)
    assert "ATTITUDE" not in rates(rig.run(1.0), 1.0)


def test_request_data_stream_groups():
    rig = Rig()
    rig.send(rig.gcs.mav.request_data_stream_encode(1, 1, mavlink.MAV_DATA_STREAM_POSITION, 2, 1))
    r = rates(rig.run(4.0), 4.0)
    assert r["GLOBAL_POSITION_INT"] == pytest.approx(2, abs=0.3)
    assert r["ATTITUDE"] == pytest.approx(10, abs=0.5)              # other groups untouched
    rig.send(rig.gcs.mav.request_data_stream_encode(1, 1, mavlink.MAV_DATA_STREAM_ALL, 4, 1))
    r = rates(rig.run(4.0), 4.0)                                     # MAVProxy's request
    assert r["ATTITUDE"] == pytest.approx(4, abs=0.3) and r["HEARTBEAT"] >= 1
    rig.send(rig.gcs.mav.request_data_stream_encode(1, 1, mavlink.MAV_DATA_STREAM_EXTRA1, 0, 0))
    assert "ATTITUDE" not in rates(rig.run(2.0), 2.0)


def test_request_message_one_shot_to_requester_only():
    rig = Rig()
    for msg_id in [s.msg_id for s in STREAMS if s.name not in ("ATTITUDE_TARGET", "FENCE_STATUS",
                                                                "POSITION_TARGET_LOCAL_NED",
                                                                "ESTIMATOR_STATUS")]:
        out = rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, msg_id)
        assert acks(out)[0].result == mavlink.MAV_RESULT_ACCEPTED, msg_id
        got = [p for m, p in out if m.get_msgId() == msg_id]
        assert "gcs" in got, msg_id       # (a scheduled copy for everyone may share the poll)
    out = rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET)
    assert acks(out)[0].result == mavlink.MAV_RESULT_DENIED     # nothing tracked yet
    out = rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, 12345)
    assert acks(out)[0].result == mavlink.MAV_RESULT_DENIED
    # the estimator's health is the profile's own message (personality.py)
    out = rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS)
    assert acks(out)[0].result == mavlink.MAV_RESULT_DENIED
    px4 = Rig(profile="px4")
    out = px4.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS)
    assert acks(out)[0].result == mavlink.MAV_RESULT_ACCEPTED
    out = px4.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT)
    assert acks(out)[0].result == mavlink.MAV_RESULT_DENIED


def test_autopilot_version_both_ways():
    rig = Rig()
    need = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)  # ardupilot
    for out in (rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION),
                rig.cmd(mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1)):
        assert [m.get_type() for m, _ in out][:2] == ["COMMAND_ACK", "AUTOPILOT_VERSION"]
        av = of_type(out, "AUTOPILOT_VERSION")[0]
        assert av.capabilities & need == need
        assert av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_FTP        # ftp/ serves files
        assert av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE     # geofence.py
        assert av.flight_sw_version >> 24 == 4


def test_home_position_request_repeats():
    rig = Rig()
    for _ in range(3):      # MAVSDK asks every 2 s until answered
        out = rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
        hp = of_type(out, "HOME_POSITION")
        assert len(hp) == 1 and hp[0].latitude == round(HOME[0] * 1e7)
        rig.run(2.0)
    out = rig.cmd(mavlink.MAV_CMD_GET_HOME_POSITION)
    assert of_type(out, "HOME_POSITION")


def test_sys_status_health_bits():
    rig = Rig()
    st = of_type(rig.run(1.0), "SYS_STATUS")[0]
    for bit in (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO, mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
                mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG, mavlink.MAV_SYS_STATUS_SENSOR_GPS,
                mavlink.MAV_SYS_STATUS_PREARM_CHECK):
        assert st.onboard_control_sensors_present & bit
        assert st.onboard_control_sensors_enabled & bit
        assert st.onboard_control_sensors_health & bit
    fence = mavlink.MAV_SYS_STATUS_GEOFENCE          # no fence, and not breached (MAVProxy)
    assert not st.onboard_control_sensors_present & fence and st.onboard_control_sensors_health & fence
    assert st.voltage_battery == 16200 and st.current_battery == 1250 and st.battery_remaining == 87
    rig.commander.prearm = "battery low"
    st = of_type(rig.run(1.0), "SYS_STATUS")[-1]
    assert st.onboard_control_sensors_enabled & mavlink.MAV_SYS_STATUS_PREARM_CHECK
    assert not st.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK
    assert st.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_GPS


def test_comm_errors_counted_and_drop_rate():
    rig = Rig()
    rig.run(1.0)
    for _ in range(3):
        rig.send(rig.gcs.mav.heartbeat_encode(6, 8, 0, 0, 0))
    rig.ep.count_comm_error(1)
    st = of_type(rig.run(0.6), "SYS_STATUS")[0]
    assert st.errors_comm == 1 and st.drop_rate_comm == 2500      # 1 of 4 in the window
    st = of_type(rig.run(0.6), "SYS_STATUS")[-1]
    assert st.errors_comm == 1 and st.drop_rate_comm == 0


def test_unknown_message_counts_as_comm_error():
    rig = Rig()
    bad = mavlink.MAVLink_unknown(4242, b"\x01\x02")
    rig.ep.handle(bad, "junk", 0)
    assert rig.ep.errors_comm == 1 and rig.ep.received == 0


def test_positions_and_headings_in_wire_units():
    rig = Rig()
    c = rig.commander
    c.pos = (100.0, -50.0, -20.0)          # 100 m north, 50 m west, 20 m up
    c.vel = (1.0, 2.0, -0.5)
    c.rpy = (0.1, -0.2, math.radians(-90.0))
    out = rig.run(1.0)
    gp = of_type(out, "GLOBAL_POSITION_INT")[-1]
    lat, lon, alt = frames.global_from_ned(100.0, -50.0, -20.0, *HOME)
    assert gp.lat == round(lat * 1e7) and gp.lon == round(lon * 1e7)
    assert gp.lat > round(HOME[0] * 1e7) and gp.lon < round(HOME[1] * 1e7)   # north, west
    assert gp.alt == round((HOME[2] + 20.0) * 1000) and gp.relative_alt == 20000
    assert (gp.vx, gp.vy, gp.vz) == (100, 200, -50) and gp.hdg == 27000
    lp = of_type(out, "LOCAL_POSITION_NED")[-1]
    assert (lp.x, lp.y, lp.z) == (100.0, -50.0, -20.0)
    att = of_type(out, "ATTITUDE")[-1]
    assert att.pitch == pytest.approx(-0.2) and att.yaw == pytest.approx(-math.pi / 2)
    hud = of_type(out, "VFR_HUD")[-1]
    assert hud.heading == 270 and hud.climb == pytest.approx(0.5) and hud.alt == pytest.approx(HOME[2] + 20)
    gps = of_type(out, "GPS_RAW_INT")[-1]
    assert gps.fix_type == 3 and gps.vel == round(math.hypot(1, 2) * 100)
    assert gps.cog == round(math.degrees(math.atan2(2, 1)) * 100)
    q = of_type(out, "ATTITUDE_QUATERNION")[-1]
    assert frames.ned_euler_from_quaternion(q.q1, q.q2, q.q3, q.q4) == pytest.approx(c.rpy, abs=1e-6)


def test_home_position_after_home_moved():
    rig = Rig()
    rig.commander.home = (HOME[0] + 0.001, HOME[1], HOME[2] + 3.0)
    rig.commander.home_ned = (111.2, 0.0, -3.0)
    hp = of_type(rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, 242), "HOME_POSITION")[0]
    assert hp.latitude == round((HOME[0] + 0.001) * 1e7) and hp.x == pytest.approx(111.2)
    assert hp.altitude == round((HOME[2] + 3.0) * 1000)
    # the vehicle position stays about the origin, not about the new home
    gp = of_type(rig.run(0.5), "GLOBAL_POSITION_INT")[-1]
    assert gp.lat == round(HOME[0] * 1e7) and gp.relative_alt == -3000


def test_landed_states():
    rig = Rig()
    c = rig.commander

    def state():
        return of_type(rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, 245), "EXTENDED_SYS_STATE")[0].landed_state

    assert state() == mavlink.MAV_LANDED_STATE_ON_GROUND
    c.armed, c.in_takeoff = True, True
    assert state() == mavlink.MAV_LANDED_STATE_TAKEOFF
    c.in_takeoff, c.landed = False, False
    assert state() == mavlink.MAV_LANDED_STATE_IN_AIR
    c.in_landing = True
    assert state() == mavlink.MAV_LANDED_STATE_LANDING
    c.landed = True
    assert state() == mavlink.MAV_LANDED_STATE_ON_GROUND


def test_servo_output_pwm():
    rig = Rig()
    rig.commander.motors = (0.0, 350.0, 700.0, 900.0)    # max 700 rad/s in the fake
    so = of_type(rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, 36), "SERVO_OUTPUT_RAW")[0]
    assert (so.servo1_raw, so.servo2_raw, so.servo3_raw, so.servo4_raw) == (1000, 1500, 2000, 2000)


def test_highres_imu_specific_force_frd():
    rig = Rig()
    rig.commander.rpy = (0.0, math.radians(30.0), 0.0)   # nose up 30 deg, at rest
    imu = of_type(rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, 105), "HIGHRES_IMU")[0]
    assert imu.xacc == pytest.approx(9.80665 * 0.5, abs=1e-3)
    assert imu.zacc == pytest.approx(-9.80665 * math.cos(math.radians(30)), abs=1e-3)
    assert imu.abs_pressure == pytest.approx(955.9, abs=0.5)


def test_statustext_from_commander_and_chunking():
    rig = Rig()
    rig.commander.messages.append((mavlink.MAV_SEVERITY_CRITICAL, "Battery low: RTL"))
    st = of_type(rig.run(0.02), "STATUSTEXT")
    assert [(s.severity, s.text) for s in st] == [(2, "Battery low: RTL")]
    rig.ep.outbox.statustext("x" * 120)
    st = of_type(rig.poll(), "STATUSTEXT")
    assert len(st) == 3 and {s.id for s in st} != {0} and [s.chunk_seq for s in st] == [0, 1, 2]
    assert "".join(s.text for s in st) == "x" * 120


def test_poll_is_cheap_when_idle():
    rig = Rig()
    rig.run(0.1)
    before = rig.commander.status_calls
    for t in range(1, 20):                                   # 19 polls 0.1 ms apart
        rig.ep.poll(rig.t_us + t * 100)
    assert rig.commander.status_calls - before <= 2


def test_diverged_or_nan_state_still_packs():
    """A blown-up estimate (beyond float32, or NaN) must not make a message unpackable."""
    for bad in (1e39, -1e300, math.nan, math.inf):
        rig = Rig()
        c = rig.commander
        c.pos, c.vel, c.rpy = (bad, 0.0, bad), (bad, bad, 0.0), (bad, 0.0, bad)
        c.motors, c.pos_sp, c.att_sp = (bad,) * 4, (bad, 0.0, 0.0), (0.1, bad, 0.0)
        out = rig.run(2.0)             # Client.wire packs every message; struct errors would raise
        # what cannot be built from an infinite angle is skipped; the link goes on
        assert of_type(out, "GLOBAL_POSITION_INT") and of_type(out, "SYS_STATUS")
        assert len(of_type(out, "HEARTBEAT")) >= 2
        for msg_id in (148, 242, 245, 36, 105, 83, 85):
            rig.cmd(mavlink.MAV_CMD_REQUEST_MESSAGE, msg_id)


def test_a_message_the_profiles_autopilot_never_sends_stays_unsent_when_asked_to_stream():
    """streams.py: StreamDef.profiles (streamed unasked) and on_request (only when asked) say
    which autopilot sends what; PX4 has no EKF_STATUS_REPORT, whatever the interval asked."""
    px4 = Rig(profile="px4")
    px4.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT, 100_000)
    px4.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 100_000)
    got = rates(px4.run(2.0), 2.0)
    assert "EKF_STATUS_REPORT" not in got and got["ESTIMATOR_STATUS"] >= 9
    ardu = Rig()
    ardu.cmd(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_HOME_POSITION, 100_000)
    assert rates(ardu.run(2.0), 2.0)["HOME_POSITION"] >= 9                 # on request: it streams
