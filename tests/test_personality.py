"""The profiles' personalities, one test per row of docs/BEHAVIOUR.md: what a client sees
that tells ArduCopter from PX4, on the real vehicle in memory (tests/support/stack.py).
Each test names the autopilot source file the row was checked against."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from support.mavlink_fakes import acks, of_type
from support.mission_client import download, requests, upload, wp
from support.stack import MissionStack, Stack

M = mavlink
NAN = math.nan


def texts(out):
    return [(m.severity, m.text) for m in of_type(out, "STATUSTEXT")]


def _tilted(s):
    s.session.params.set("ARM_TILT_DEG", 1.0)     # any resting attitude > 1 deg: refused
    s.session.vehicle.plant.state[6] = math.radians(5.0)
    s.run(0.5)


# 1. A refused arm (AP_Arming.cpp check_failed, GCS_Common.cpp; PX4 Commander.cpp arm())
def test_arm_refused_words_and_code():
    s = Stack("ardupilot")
    s.run(0.5)
    s.session.params.set("BATT_ARM_VOLT", 30.0)
    ack, out = s.cmd(400, 1)
    assert ack.result == M.MAV_RESULT_FAILED
    assert (M.MAV_SEVERITY_CRITICAL, "Arm: Battery 1 below minimum arming voltage") in texts(out)
    p = Stack("px4")
    p.run(0.5)
    p.session.params.set("BATT_ARM_VOLT", 30.0)
    ack, out = p.cmd(400, 1)
    assert ack.result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert any(sev == M.MAV_SEVERITY_CRITICAL and t.startswith("Arming denied: battery low")
               for sev, t in texts(out))


def test_throttle_words_per_mode():
    """ArduCopter: "Arm: Throttle too high"; PX4: "throttle above center" in climb-rate modes."""
    for profile, mode, want in (("ardupilot", 2, "Arm: Throttle too high"),
                                ("px4", (2, 0), "Arming denied: throttle above center")):
        s = Stack(profile)
        s.run(0.5)
        if profile == "ardupilot":
            s.cmd(176, 1, mode)
        else:
            s.cmd(176, 1, *mode)
        for _ in range(5):
            s.send(s.gcs.mav.manual_control_encode(1, 0, 0, 1000, 0, 0))
            s.run(0.05)
        ack, out = s.cmd(400, 1)
        assert ack.result != M.MAV_RESULT_ACCEPTED
        assert want in [t for _, t in texts(out)], (profile, texts(out))


# 2. The pre-arm report (AP_Arming.cpp update(): every 30 s while a check fails)
def test_prearm_report_every_30_s_in_ardupilot_only():
    for profile in ("ardupilot", "px4"):
        s = Stack(profile)
        s.session.params.set("BATT_ARM_VOLT", 30.0)
        out = s.run(61.0)
        said = [t for _, t in texts(out) if t.startswith("PreArm: ")]
        if profile == "ardupilot":
            assert said == ["PreArm: Battery 1 below minimum arming voltage"] * 2
        else:
            assert said == []


# 3. Disarm refused in flight (AP_Arming_Copter.cpp disarm(); PX4 Commander.cpp disarm())
@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_disarm_in_flight_refused(profile):
    s = Stack(profile)
    s.run(0.5)
    if profile == "ardupilot":
        s.cmd(176, 1, 4)                                   # GUIDED
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(22, 0, 0, 0, NAN, NAN, NAN, NAN)[0].result == M.MAV_RESULT_ACCEPTED
    s.run(6.0)
    ack, out = s.cmd(400, 0)
    assert s.session.commander.armed
    if profile == "ardupilot":
        assert ack.result == M.MAV_RESULT_FAILED and not [t for _, t in texts(out) if "isarm" in t]
    else:
        assert ack.result == M.MAV_RESULT_TEMPORARILY_REJECTED
        assert "Disarming denied: not landed" in [t for _, t in texts(out)]


# 4. Arm and disarm texts (ArduCopter SITL AP_Arming::send_arm_disarm_statustext; PX4 "Armed by %s")
@pytest.mark.parametrize("profile,armed,disarmed", [
    ("ardupilot", "Arming motors", "Disarming motors"),
    ("px4", "Armed by external command", "Disarmed by external command")])
def test_arm_and_disarm_texts(profile, armed, disarmed):
    s = Stack(profile)
    s.run(0.5)
    _, out = s.cmd(400, 1)
    out += s.run(0.2)
    _, more = s.cmd(400, 0)
    said = [t for _, t in texts(out + more + s.run(0.2))]
    assert armed in said and disarmed in said


# 5. HEARTBEAT base_mode (ArduCopter GCS_MAVLink_Copter.cpp base_mode(); PX4 mavlink_messages.cpp)
def test_heartbeat_base_mode():
    s = Stack("ardupilot")
    s.run(1.5)
    assert s.last["HEARTBEAT"].base_mode == 81                       # STABILIZE, disarmed
    s.cmd(176, 1, 4)
    s.cmd(400, 1)
    s.run(1.5)
    assert s.last["HEARTBEAT"].base_mode == 217                      # GUIDED, armed
    p = Stack("px4")
    p.run(1.5)
    hb = p.last["HEARTBEAT"]                          # Hold at boot: auto, guided, stabilize
    assert hb.base_mode == (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_AUTO_ENABLED
                            | M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED)
    p.cmd(176, 1, 7)                                  # Stabilized: manual input
    p.run(1.5)
    hb = p.last["HEARTBEAT"]
    assert hb.base_mode & M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED and not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED


def test_px4_boots_in_hold():
    """PX4's Commander starts in Hold with a position (PR 27641: COM_FLTMODE_BOOT, default
    Hold), so MAVSDK's manual-control example arms with the throttle centred."""
    p = Stack("px4")
    p.run(1.5)
    assert p.session.commander.mode == "BRAKE" and p.last["HEARTBEAT"].custom_mode == (4 << 16 | 3 << 24)
    for _ in range(5):
        p.send(p.gcs.mav.manual_control_encode(1, 0, 0, 500, 0, 0))
        p.run(0.05)
    assert p.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED


# 6. Mode refusals (ArduCopter flight_mode.cpp mode_change_failed, mode.h numbers)
def test_mode_refusals():
    s = Stack("ardupilot")
    s.run(0.5)
    ack, out = s.cmd(176, 1, 3)                                       # AUTO, no mission
    assert ack.result == M.MAV_RESULT_FAILED
    assert any(t.startswith("Mode change to AUTO failed: ") for _, t in texts(out))
    ack, out = s.cmd(176, 1, 11)                                      # DRIFT
    assert ack.result == M.MAV_RESULT_FAILED
    assert "Mode change to DRIFT failed: not in mavquad" in [t for _, t in texts(out)]
    p = Stack("px4")
    p.run(0.5)
    assert p.cmd(176, 1, 4, 4)[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED   # Mission, none


# 7. Armable modes (ArduCopter mode.h allows_arming, ModeAuto AUTO_OPTIONS bit 0; PX4 canArm)
def test_armable_modes_per_profile():
    s = Stack("ardupilot")
    s.run(0.5)
    s.cmd(176, 1, 17)                                                 # BRAKE
    ack, out = s.cmd(400, 1)
    assert ack.result == M.MAV_RESULT_FAILED and "Arm: BRAKE mode not armable" in [t for _, t in texts(out)]
    p = Stack("px4")
    p.run(0.5)
    p.cmd(176, 1, 4, 3)                                               # Hold
    assert p.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED


def test_arming_in_auto_needs_auto_options():
    s = MissionStack("ardupilot")
    s.session.params.set("AUTO_OPTIONS", 0)          # ArduCopter's default
    s.run(0.5)
    home = (0, 0, 16, 0.0, 0.0, NAN, 473977420, 85455940, 488.0, 0)
    assert upload(s, [home, wp(1, command=22, lat=0, lon=0), wp(2)])[0].type == M.MAV_MISSION_ACCEPTED
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED
    ack, out = s.cmd(400, 1)
    assert ack.result == M.MAV_RESULT_FAILED and "Arm: AUTO mode not armable" in [t for _, t in texts(out)]
    s.session.params.set("AUTO_OPTIONS", 1)
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED


# 8-9. The mission's seq 0 and the upload's requests (AP_Mission.cpp read_cmd_from_storage,
# MissionItemProtocol.cpp queued_request_send; PX4 mavlink_mission.cpp)
def test_mission_seq0_and_requests():
    s = MissionStack("ardupilot")
    s.run(0.5)
    assert len(download(s, request="MISSION_REQUEST", request_first=True)) == 1     # home, no mission
    ack, out = upload(s, [wp(0), wp(1)])
    assert ack.type == M.MAV_MISSION_ACCEPTED and of_type(out, "MISSION_REQUEST")
    assert not of_type(out, "MISSION_REQUEST_INT")
    assert "Flight plan received" in [m.text for m in of_type(out + s.run(0.2), "STATUSTEXT")]
    got = download(s)
    assert got[0].frame == M.MAV_FRAME_GLOBAL and got[0].z == pytest.approx(488.0)   # home, AMSL
    # MISSION_CURRENT: 0 until a command is loaded (AP_Mission.h get_current_nav_index; DroneKit's
    # test_waypoints asserts commands.next == 0 after an upload), then the item set
    assert of_type(s.cmd(512, 42)[1], "MISSION_CURRENT")[0].seq == 0
    s.send(s.gcs.mav.mission_set_current_encode(1, 1, 1))      # seq 0 is home: 1 is the first
    assert of_type(s.run(0.1), "MISSION_CURRENT")[-1].seq == 1
    # 0 restarts the mission at its first item (AP_Mission::set_current_cmd; DroneKit's
    # mission_basic.py sets commands.next = 0 before AUTO): no refusal text
    s.send(s.gcs.mav.mission_set_current_encode(1, 1, 0))
    out = s.run(0.1)
    assert of_type(out, "MISSION_CURRENT")[-1].seq == 1 and not of_type(out, "STATUSTEXT")
    p = MissionStack("px4")
    p.run(0.5)
    ack, out = upload(p, [wp(0), wp(1)])
    assert requests(out) and of_type(out, "MISSION_REQUEST_INT")
    assert download(p)[0].frame == 6                                 # the first item, as uploaded


# 10-11. Estimator health and home (AP_NavEKF3 getFilterStatus; GCS_Common.cpp MSG_HOME)
def test_estimator_and_home_messages():
    s = Stack("ardupilot")
    out = s.run(3.0)
    ekf = of_type(out, "EKF_STATUS_REPORT")
    assert ekf and ekf[-1].flags & M.EKF_PRED_POS_HORIZ_ABS and ekf[-1].flags & M.EKF_ATTITUDE
    assert not of_type(out, "HOME_POSITION") and not of_type(out, "ESTIMATOR_STATUS")
    p = Stack("px4")
    out = p.run(3.0)
    assert of_type(out, "HOME_POSITION") and of_type(out, "ESTIMATOR_STATUS")
    assert not of_type(out, "EKF_STATUS_REPORT")


# 12. DO_REPOSITION's yaw (PX4 Navigator, MAVSDK goto_location: radians; ArduCopter ignores it)
def test_reposition_yaw():
    for profile in ("ardupilot", "px4"):
        s = Stack(profile)
        s.run(0.5)
        if profile == "ardupilot":
            s.cmd(176, 1, 4)
        s.cmd(400, 1)
        s.cmd(22, 0, 0, 0, NAN, NAN, NAN, NAN if profile == "ardupilot" else 488.0 + 5.0)
        s.run(6.0)
        st = s.session.commander.status()
        lat, lon = st.home_lat_deg + 1e-5, st.home_lon_deg
        ack, _ = s.cmd(192, -1, 1, 0, math.pi / 2, lat, lon, st.home_alt_m + 5.0)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        s.run(6.0)
        yaw = math.degrees(s.session.commander.status().yaw_rad)
        if profile == "px4":
            assert abs(yaw - 90.0) < 3.0, yaw
        else:
            assert abs(yaw) < 3.0, yaw


# 13. Calibration (GCS_Common.cpp _handle_command_preflight_calibration; PX4 calibration_messages.h)
def test_calibration_answers():
    s = Stack("ardupilot")
    s.run(0.5)
    assert s.cmd(241, 1, 0, 0, 0, 0, 0, 0)[0].result == M.MAV_RESULT_ACCEPTED          # gyro
    assert s.cmd(241, 0, 0, 0, 0, 1, 0, 0)[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED   # 6-point
    assert s.cmd(42424, 0, 0, 1, 0, 0, 0, 0)[0].result == M.MAV_RESULT_ACCEPTED        # mag, autosave
    out = s.run(6.0)
    report = of_type(out, "MAG_CAL_REPORT")
    assert of_type(out, "MAG_CAL_PROGRESS") and report and report[0].cal_status == M.MAG_CAL_SUCCESS
    p = Stack("px4")
    p.run(0.5)
    ack, out = p.cmd(241, 1, 0, 0, 0, 0, 0, 0)
    out += p.run(3.0)
    said = [m.text for m in of_type(out, "STATUSTEXT")]
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert said[0] == "[cal] calibration started: 2 gyro" and said[-1] == "[cal] calibration done: gyro"


# 14. The version banner (GCS_Common.cpp send_banner; PX4 has no MAV_CMD_DO_SEND_BANNER)
def test_banner():
    s = Stack("ardupilot")
    s.run(0.2)
    ack, out = s.cmd(42428)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    said = [t for _, t in texts(out)]
    assert said[0].startswith("ArduCopter V4.") and "Frame: QUAD/PLUS" in said
    p = Stack("px4")
    p.run(0.2)
    assert p.cmd(42428)[0].result == M.MAV_RESULT_UNSUPPORTED


# 20. AUTOPILOT_VERSION capabilities (GCS_MAVLink_Copter.cpp capabilities(); PX4 mavlink_main.cpp)
def test_capabilities():
    common = (M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
              | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
              | M.MAV_PROTOCOL_CAPABILITY_FTP | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
              | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
    for profile, own in (("ardupilot", M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                          | M.MAV_PROTOCOL_CAPABILITY_COMPASS_CALIBRATION),
                         ("px4", M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE)):
        s = Stack(profile)
        s.run(0.2)
        _, out = s.cmd(512, 148)
        caps = of_type(out, "AUTOPILOT_VERSION")[0].capabilities
        assert caps & (common | own) == common | own, (profile, hex(caps))


# 22. GUIDED_NOGPS and the attitude target's thrust (ArduCopter mode_guided_nogps.cpp;
# GCS_MAVLink_Copter.cpp SET_ATTITUDE_TARGET: thrust 0.5 holds, above climbs at
# WPNAV_SPEED_UP, below descends; GUID_OPTIONS bit 3 reads it as thrust)
def test_guided_nogps_climbs_on_thrust_as_a_climb_rate():
    s = Stack("ardupilot")
    s.run(0.5)
    assert s.cmd(176, 1, 20)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(22, 0, 0, 0, NAN, NAN, NAN, 5.0)[0].result != M.MAV_RESULT_ACCEPTED   # no take-off

    def attitude(thrust):
        s.send(s.gcs.mav.set_attitude_target_encode(0, 1, 1, 0b00000111, [1.0, 0.0, 0.0, 0.0],
                                                    0, 0, 0, thrust))
    for _ in range(40):                       # 0.7: climb at 0.4 x WP_SPD_UP = 1 m/s
        attitude(0.7)
        s.run(0.1)
    up = -s.session.commander.status().pos_ned_m[2]
    vz = -s.session.commander.status().vel_ned_m_s[2]
    assert 2.5 < up < 4.5 and abs(vz - 1.0) < 0.2, (up, vz)
    for _ in range(30):                       # 0.5: hold the altitude
        attitude(0.5)
        s.run(0.1)
    held = -s.session.commander.status().pos_ned_m[2]
    assert abs(held - (up + 0.3)) < 0.6 and abs(s.session.commander.status().vel_ned_m_s[2]) < 0.15
    assert s.last["HEARTBEAT"].custom_mode == 20


# 25. Entering FOLLOW (ArduCopter/mode_follow.cpp ModeFollow::init, flight_mode.cpp set_mode
# "init failed", mode.h ModeFollow::allows_arming false; PX4: Follow Me only in flight)
def test_follow_entry_per_profile():
    s = Stack("ardupilot")
    s.run(0.5)
    ack, out = s.cmd(176, 1, 23)
    assert ack.result == M.MAV_RESULT_FAILED
    assert texts(out) == [(M.MAV_SEVERITY_WARNING, "Set FOLL_ENABLE = 1"),
                          (M.MAV_SEVERITY_WARNING, "Mode change to FOLLOW failed: init failed")]
    s.session.params.set("FOLL_ENABLE", 1)
    assert s.cmd(176, 1, 23)[0].result == M.MAV_RESULT_ACCEPTED          # landed, disarmed: entered
    assert s.last["HEARTBEAT"].custom_mode == 23
    ack, out = s.cmd(400, 1)
    assert ack.result == M.MAV_RESULT_FAILED and "Arm: FOLLOW mode not armable" in [t for _, t in texts(out)]
    p = Stack("px4")
    p.run(0.5)
    ack, out = p.cmd(176, 1, 4, 8)                                       # AUTO / FOLLOW_TARGET
    assert ack.result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert "Follow needs the vehicle flying" in [t for _, t in texts(out)]


# 26. Sensor setup as QGC judges it (QGC APMSensorsComponent.cc compassSetupNeeded /
# accelSetupNeeded; PX4SensorsComponent: CAL_*_ID non-zero), values from the wire; the
# magnetometer calibration reports the offsets in use (ArduPilot SITL boots with
# COMPASS_OFS 5, 13, -18: Tools/autotest/default_params/copter.parm)
def _wire_params(s, names):
    got = {}
    for name in names:
        s.send(s.gcs.mav.param_request_read_encode(1, 1, name.encode(), -1))
        values = of_type(s.run(0.05), "PARAM_VALUE")
        assert values, f"{name} not answered"
        got[name] = values[-1].param_value
    return got


def test_sensor_setup_complete_as_qgc_checks_it():
    s = Stack("ardupilot")
    s.run(0.5)
    compass = ["COMPASS_DEV_ID", "COMPASS_DEV_ID2", "COMPASS_DEV_ID3", "COMPASS_USE",
               "COMPASS_USE2", "COMPASS_USE3"]
    offsets = [[f"COMPASS_OFS{n}_{a}" for a in "XYZ"] for n in ("", "2", "3")]
    accel = ["INS_ACCOFFS_X", "INS_ACCOFFS_Y", "INS_ACCOFFS_Z"]
    p = _wire_params(s, compass + sum(offsets, []) + accel)
    for i, ofs in enumerate(offsets):          # compassSetupNeeded
        if p[compass[i]] != 0 and p[compass[3 + i]] != 0:
            assert all(p[n] != 0.0 for n in ofs), ofs
    assert p["COMPASS_DEV_ID"] != 0 and p["COMPASS_USE"] == 1     # a compass is there
    assert not all(p[n] == 0.0 for n in accel)                     # accelSetupNeeded
    assert s.cmd(42424, 0, 0, 1, 0, 0, 0, 0)[0].result == M.MAV_RESULT_ACCEPTED
    report = of_type(s.run(6.0), "MAG_CAL_REPORT")[0]
    assert (report.ofs_x, report.ofs_y, report.ofs_z) == (5.0, 13.0, -18.0)
    assert _wire_params(s, offsets[0]) == {"COMPASS_OFS_X": 5.0, "COMPASS_OFS_Y": 13.0,
                                           "COMPASS_OFS_Z": -18.0}
    px4 = Stack("px4")
    px4.run(0.5)
    ids = _wire_params(px4, ["CAL_ACC0_ID", "CAL_GYRO0_ID", "CAL_MAG0_ID"])
    assert all(v != 0 for v in ids.values()), ids


def _flying_at_5m(profile):
    s = Stack(profile)
    s.run(0.5)
    if profile == "ardupilot":
        s.cmd(176, 1, 4)                                              # GUIDED
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    ack, _ = s.cmd(22, 0, 0, 0, NAN, NAN, NAN, 5.0 if profile == "ardupilot" else 488.0 + 5.0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    s.run(12.0)
    assert abs(_up(s) - 5.0) < 0.5, _up(s)            # reached: within WP_RADIUS_M
    return s


def _up(s):
    return -s.session.commander.status().pos_ned_m[2]


# 30. NAV_TAKEOFF while flying (ArduCopter/takeoff.cpp Mode::do_user_takeoff: false unless
# ap.land_complete, "can't takeoff again!" a comment only; GCS_MAVLink_Copter.cpp
# handle_MAV_CMD_NAV_TAKEOFF: FAILED.  PX4 Commander.cpp VEHICLE_CMD_NAV_TAKEOFF: the mode
# change to Takeoff, ACCEPTED in flight; navigator/takeoff.cpp set_takeoff_position: no
# altitude -> the current one + MIS_TAKEOFF_ALT, below the vehicle -> "Already higher than
# takeoff altitude", never down).  Before: a NaN altitude took both down to 2.5 m.
def test_takeoff_while_flying():
    s = _flying_at_5m("ardupilot")
    before = _up(s)
    for alt in (NAN, 2.5, 10.0):
        ack, out = s.cmd(22, 0, 0, 0, NAN, NAN, NAN, alt)
        assert ack.result == M.MAV_RESULT_FAILED and texts(out) == [], alt
    s.run(5.0)
    assert abs(_up(s) - before) < 0.2, (before, _up(s))             # held, not down to 2.5
    assert s.last["HEARTBEAT"].custom_mode == 4

    p = _flying_at_5m("px4")
    before = _up(p)
    ack, out = p.cmd(22, 0, 0, 0, NAN, NAN, NAN, NAN)                 # MIS_TAKEOFF_ALT 2.5 more
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert (M.MAV_SEVERITY_INFO, "Using default takeoff altitude: 2.5 m") in texts(out)
    p.run(10.0)
    assert abs(_up(p) - (before + 2.5)) < 0.5, (before, _up(p))     # from where it was
    climbed = _up(p)
    ack, out = p.cmd(22, 0, 0, 0, NAN, NAN, NAN, 488.0 + 2.0)          # 2 m: below the vehicle
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert (M.MAV_SEVERITY_CRITICAL, "Already higher than takeoff altitude") in texts(out)
    p.run(5.0)
    assert abs(_up(p) - climbed) < 0.2, (climbed, _up(p))           # stays, never descends
