"""The endpoint on the real stack (B2's Commander, the firmware, the plant), in memory on
vehicle time: what the vehicle does, seen only through MAVLink."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from support.mavlink_fakes import Client, of_type
from support.stack import Stack

NAN = math.nan


def test_arm_takeoff_offboard_land_ardupilot():
    s = Stack()
    s.run(1.0)
    st = s.last["SYS_STATUS"]
    assert st.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK   # armable
    assert s.last["HEARTBEAT"].autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    # MAVSDK's takeoff(): GUIDED, arm, NAV_TAKEOFF with param7 = altitude
    assert s.cmd(176, 1, 4)[0].result == mavlink.MAV_RESULT_ACCEPTED
    ack, out = s.cmd(400, 1)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert of_type(out, "HEARTBEAT")[0].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert s.cmd(22, NAN, NAN, NAN, NAN, NAN, NAN, 5.0)[0].result == mavlink.MAV_RESULT_ACCEPTED
    s.run(10.0)
    assert s.last["GLOBAL_POSITION_INT"].relative_alt == pytest.approx(5000, abs=300)
    assert s.last["EXTENDED_SYS_STATE"].landed_state == mavlink.MAV_LANDED_STATE_IN_AIR
    # offboard: position + yaw setpoints at 20 Hz, 4 m north
    ticks = [0]

    def stream():
        ticks[0] += 1
        if ticks[0] % 50 == 0:
            s.send(s.gcs.mav.set_position_target_local_ned_encode(
                0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0x9F8, 4.0, 0.0, -5.0, 0, 0, 0, 0, 0, 0,
                math.radians(90), 0))

    s.run(10.0, every_tick=stream)
    lp = s.last["LOCAL_POSITION_NED"]
    assert lp.x == pytest.approx(4.0, abs=0.3) and lp.z == pytest.approx(-5.0, abs=0.3)
    assert s.last["ATTITUDE"].yaw == pytest.approx(math.pi / 2, abs=0.1)
    assert s.last["HEARTBEAT"].custom_mode == 4
    # land: descends, touches down, disarms by itself
    assert s.cmd(21)[0].result == mavlink.MAV_RESULT_ACCEPTED
    out = s.run(25.0)
    assert s.last["EXTENDED_SYS_STATE"].landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
    assert not s.last["HEARTBEAT"].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert s.last["GLOBAL_POSITION_INT"].relative_alt == pytest.approx(0, abs=200)
    texts = [m.text for m in of_type(out, "STATUSTEXT")]
    assert any("isarm" in t for t in texts), texts        # the commander's own message relayed
    assert s.ep.handler_errors == 0 and s.ep.build_errors == 0


def test_px4_takeoff_with_nan_uses_mis_takeoff_alt():
    s = Stack(profile="px4")
    s.run(1.0)
    # WP_ACC_Z 2.5 m/s^2: the take-off ends WP_RADIUS_M short of the goal and Hold stops
    # within its braking distance, 3.25 m at 2.5 m/s^2 (3.14 m at PX4's MPC_ACC_UP_MAX 4)
    s.session.params.set("WP_ACC_Z", 2.5)
    s.send(s.gcs.mav.param_set_encode(1, 1, b"MIS_TAKEOFF_ALT", 3.5, mavlink.MAV_PARAM_TYPE_REAL32))
    s.run(0.01)
    assert s.last["PARAM_VALUE"].param_id in ("MIS_TAKEOFF_ALT", "PILOT_TKO_ALT_M")
    assert s.cmd(400, 1)[0].result == mavlink.MAV_RESULT_ACCEPTED
    assert s.cmd(22)[0].result == mavlink.MAV_RESULT_ACCEPTED           # every param NaN
    s.run(0.05)
    assert s.last["HEARTBEAT"].custom_mode == (4 << 16 | 2 << 24)       # AUTO.TAKEOFF
    s.run(8.0)
    assert s.last["GLOBAL_POSITION_INT"].relative_alt == pytest.approx(3500, abs=300)
    # MAVSDK's hold in px4: AUTO.LOITER -> BRAKE, holds position
    assert s.cmd(176, 1, 4, 3)[0].result == mavlink.MAV_RESULT_ACCEPTED
    s.run(3.0)
    assert s.last["HEARTBEAT"].custom_mode == (4 << 16 | 3 << 24)
    assert s.last["GLOBAL_POSITION_INT"].relative_alt == pytest.approx(3500, abs=300)


def test_px4_reposition_flies_in_hold_and_a_stream_shows_offboard():
    """MAVSDK's goto_location is a DO_REPOSITION: PX4 flies it in Hold (AUTO.LOITER), and a
    Hold asked for meanwhile does not stop it; a setpoint stream is Offboard."""
    hold, offboard = 4 << 16 | 3 << 24, 6 << 16
    s = Stack(profile="px4")
    s.run(1.0)
    home = s.last["GLOBAL_POSITION_INT"]
    assert s.cmd(400, 1)[0].result == mavlink.MAV_RESULT_ACCEPTED
    assert s.cmd(22, 0, 0, 0, NAN, NAN, NAN, home.alt / 1000.0 + 5.0)[0].result == mavlink.MAV_RESULT_ACCEPTED
    s.run(8.0)
    assert s.last["HEARTBEAT"].custom_mode == hold                   # Takeoff ends in Hold
    lat, lon = home.lat + 900, home.lon                              # ~10 m north
    ack, _ = s.cmd(mavlink.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, lat / 1e7, lon / 1e7, home.alt / 1000.0 + 5.0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    s.run(1.0)
    assert s.session.commander.mode == "GUIDED" and s.last["HEARTBEAT"].custom_mode == hold
    assert s.cmd(176, 1, 4, 3)[0].result == mavlink.MAV_RESULT_ACCEPTED   # Hold again: no stop
    s.run(8.0)
    assert s.last["LOCAL_POSITION_NED"].x == pytest.approx(10.0, abs=0.5)
    sp = lambda: s.send(s.gcs.mav.set_position_target_local_ned_encode(
        0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b0000_1111_1111_1000, 10.0, 5.0, -5.0,
        0, 0, 0, 0, 0, 0, 0, 0))
    s.run(0.5, every_tick=sp)
    assert s.last["HEARTBEAT"].custom_mode == offboard


def test_refusals_carry_the_commanders_reason():
    s = Stack()
    s.run(0.5)
    ack, out = s.cmd(22, 0, 0, 0, 0, 0, 0, 5.0)            # take-off while disarmed
    assert ack.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert "armed" in of_type(out, "STATUSTEXT")[0].text
    ack, out = s.cmd(176, 1, 3)                            # AUTO without a mission
    assert ack.result == mavlink.MAV_RESULT_FAILED         # ArduCopter's answer
    assert "mission" in of_type(out, "STATUSTEXT")[0].text.lower()
    # a gain set in flight acts at once: the store holds it
    s.send(s.gcs.mav.param_set_encode(1, 1, b"PSC_Z_IMAX", 3.0, mavlink.MAV_PARAM_TYPE_REAL32))
    s.run(0.01)
    assert s.session.params["PSC_Z_IMAX"] == 3.0


def test_three_clients_at_once_on_the_real_stack():
    """A script flies (GUIDED setpoints), a station fetches every parameter and sets one,
    a third client sends garbage-grade input: each gets its own answers, the flight goes on."""
    s = Stack()
    station = Client(sysid=255, compid=190, peer="station")
    rogue = Client(sysid=17, compid=42, peer="rogue")
    s.run(1.0)
    s.cmd(176, 1, 4)
    s.cmd(400, 1)
    s.cmd(22, NAN, NAN, NAN, NAN, NAN, NAN, 4.0)
    s.run(6.0)
    station.send(s.ep, station.mav.param_request_list_encode(1, 1), s.t_us)
    got = {"station": [], "mavsdk": [], "rogue": []}
    ticks = [0]

    def traffic():
        ticks[0] += 1
        if ticks[0] % 50 == 0:
            s.send(s.gcs.mav.set_position_target_local_ned_encode(
                0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0x9F8, 0.0, 3.0, -4.0, 0, 0, 0, 0, 0, 0, 0, 0))
            rogue.send(s.ep, rogue.mav.set_position_target_local_ned_encode(
                0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0x9F8, NAN, 1e12, -4.0, 0, 0, 0, 0, 0, 0, 0, 0), s.t_us)
            rogue.send(s.ep, rogue.mav.command_long_encode(1, 1, 31337, 0, *([NAN] * 7)), s.t_us)
        if ticks[0] == 300:
            station.send(s.ep, station.mav.param_set_encode(1, 1, b"WP_SPD", 6.0,
                                                            mavlink.MAV_PARAM_TYPE_REAL32), s.t_us)

    end = s.t_us + 8_000_000
    while s.t_us < end:
        traffic()
        s.vehicle.step()
        for m, peer in s.gcs.wire(s.ep.poll(s.t_us)):
            s.last[m.get_type()] = m
            for who in got:
                if peer in (None, who):
                    got[who].append(m)
    count = s.ep.param_protocol.count
    station_params = {m.param_index for m in got["station"] if m.get_type() == "PARAM_VALUE"}
    assert station_params == set(range(count))
    # the script sees only the change (under both its names), not the station's fetch
    assert {m.param_id for m in got["mavsdk"] if m.get_type() == "PARAM_VALUE"} == {"WP_SPD", "WPNAV_SPEED"}
    assert s.session.params["WP_SPD"] == 6.0
    rogue_acks = [m for m in got["rogue"] if m.get_type() == "COMMAND_ACK"]
    assert rogue_acks and all(a.result == mavlink.MAV_RESULT_UNSUPPORTED and a.target_system == 17
                              for a in rogue_acks)
    assert not [m for m in got["mavsdk"] if m.get_type() == "COMMAND_ACK"]
    lp = s.last["LOCAL_POSITION_NED"]
    assert lp.y == pytest.approx(3.0, abs=0.3) and lp.z == pytest.approx(-4.0, abs=0.3)
    assert s.ep.handler_errors == 0
