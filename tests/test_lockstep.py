"""mavquad.connect(): the lockstep connection -- pymavlink's own mavfile on an in-process
vehicle whose time passes only while the client waits.  In process, no socket, no child."""
from __future__ import annotations

import math
import time

import pytest
from pymavlink import mavutil

import mavquad
from mavquad.api import LockstepConnection, LockstepTimeout

POS_ONLY = 0b110111111000              # SET_POSITION_TARGET_LOCAL_NED: position bits only
TURBULENT = {"SIM_TURB_SIGMA": 2.0, "SIM_DRAG_X": 0.3, "SIM_DRAG_Y": 0.3, "SIM_DRAG_Z": 0.3}


def take_off(c: LockstepConnection, alt_m: float = 10.0) -> None:
    """GUIDED, arm (once the vehicle's sensors report), take off and climb to alt_m."""
    c.wait_heartbeat(timeout=5)
    c.advance(2.0)                                   # pre-arm: sensor data first
    c.set_mode("GUIDED")
    c.arducopter_arm()
    assert c.recv_match(type="HEARTBEAT", blocking=True, timeout=3,
                        condition="HEARTBEAT.base_mode & 128") is not None
    c.mav.command_long_send(c.target_system, c.target_component,
                            mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, alt_m)
    ack = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=2)
    assert ack is not None and ack.result == 0, ack
    assert c.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=30,
                        condition=f"GLOBAL_POSITION_INT.relative_alt > {(alt_m - 0.3) * 1000}")


def goto(c: LockstepConnection, n: float, e: float, d: float) -> None:
    c.mav.set_position_target_local_ned_send(0, c.target_system, c.target_component,
                                             mavutil.mavlink.MAV_FRAME_LOCAL_NED, POS_ONLY,
                                             n, e, d, 0, 0, 0, 0, 0, 0, 0, 0)


def script(c: LockstepConnection) -> list[bytes]:
    """A short flight; every message's bytes as the client received them."""
    got = [m.get_msgbuf() for m in c.advance(0.0)]
    take_off(c, 5.0)
    goto(c, 8.0, -3.0, -5.0)
    got += [m.get_msgbuf() for m in c.advance(6.0)]
    c.set_mode("LAND")
    got += [m.get_msgbuf() for m in c.advance(4.0)]
    return got


def recorded(seed: int, params=TURBULENT) -> list[bytes]:
    c = mavquad.connect(profile="ardupilot", seed=seed, params=params)
    raw = []
    orig = c.recv
    c.recv = lambda n=None: (lambda d: (raw.append(d), d)[1])(orig(n))   # every byte read
    try:
        script(c)
    finally:
        c.close()
    return raw


def test_same_seed_same_bytes_and_wall_clock_does_not_matter(monkeypatch):
    first = b"".join(recorded(7))
    # the second run on a wall clock that jumps 10 s at every read: a machine 1000x slower
    # or a stalled process gives the same messages, because no wall time reaches them
    fake = {"t": 1.7e9}

    def jumping():
        fake["t"] += 10.0
        return fake["t"]
    monkeypatch.setattr(time, "time", jumping)
    monkeypatch.setattr(time, "monotonic", jumping)
    monkeypatch.setattr(time, "perf_counter", jumping)
    second = b"".join(recorded(7))
    monkeypatch.undo()
    assert len(first) > 20_000
    assert first == second
    # the seed reaches the plant (turbulence): another seed flies differently
    assert b"".join(recorded(8)) != first


def test_recv_match_advances_vehicle_time_only_while_waiting():
    c = mavquad.connect()
    try:
        hb = c.wait_heartbeat(timeout=0)              # queued at t = 0, no time passes
        assert hb is not None and c.time_us == 0 and c.target_system == 1
        assert c.flightmode == "STABILIZE"
        c.advance(0.0)
        assert c.recv_match(type="HEARTBEAT", blocking=False) is None and c.time_us == 0
        # the next heartbeat comes at 1 Hz: returned as soon as it is sent
        hb = c.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
        assert hb is not None and 0.99 <= c.time_s <= 1.01, c.time_s
        assert hb._timestamp == pytest.approx(c.time_s)
        # nothing matches: exactly the timeout passes, in vehicle time
        t0 = c.time_us
        assert c.recv_match(type="NO_SUCH_MESSAGE", blocking=True, timeout=1.5) is None
        assert c.time_us - t0 == 1_500_000
        # a condition that never holds
        assert c.recv_match(type="HEARTBEAT", condition="HEARTBEAT.base_mode & 128",
                            blocking=True, timeout=2.0) is None
        assert c.time_us - t0 == 3_500_000
    finally:
        c.close()


def test_blocking_without_timeout_is_bounded():
    c = mavquad.connect(blocking_limit_s=3.0)
    try:
        with pytest.raises(LockstepTimeout, match="NO_SUCH_MESSAGE.*3 s of vehicle time"):
            c.recv_match(type="NO_SUCH_MESSAGE", blocking=True)
        assert c.time_s == pytest.approx(3.0)
    finally:
        c.close()


def test_take_off_goto_land_with_pymavlinks_own_helpers():
    c = mavquad.connect(profile="ardupilot", home=(46.0, 7.0, 500.0))
    try:
        assert "GUIDED" in c.mode_mapping()
        take_off(c, 10.0)
        assert c.flightmode == "GUIDED" and c.motors_armed()
        assert c.truth.altitude_m == pytest.approx(10.0, abs=0.5)
        goto(c, 20.0, 10.0, -10.0)
        assert c.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=30,
                            condition="abs(LOCAL_POSITION_NED.x - 20) < 0.3 and "
                                      "abs(LOCAL_POSITION_NED.y - 10) < 0.3")
        t = c.truth
        assert t.source == "plant"
        assert t.position_ned_m[0] == pytest.approx(20.0, abs=0.4)
        assert t.position_ned_m[1] == pytest.approx(10.0, abs=0.4)
        assert t.lat_deg > 46.0 and t.lon_deg > 7.0 and t.alt_m == pytest.approx(510.0, abs=0.5)
        gp = c.messages["GLOBAL_POSITION_INT"]
        # the estimate (realistic sensors, run's default) against the plant: 5e-6 deg is
        # 0.55 m, four times the estimator's 0.13 m RMS (a frame error would be metres)
        assert gp.lat * 1e-7 == pytest.approx(t.lat_deg, abs=5e-6)
        c.set_mode("LAND")
        c.motors_disarmed_wait()                      # pymavlink's loop on wait_heartbeat
        assert c.truth.on_ground and c.truth.altitude_m == pytest.approx(0.0, abs=0.05)
        assert c.time_s < 120
    finally:
        c.close()


def test_bytes_go_through_the_vehicles_parser():
    c = mavquad.connect()
    try:
        c.wait_heartbeat(timeout=0)
        msg = c.mav.command_long_encode(1, 0, mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                        mavutil.mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                        0, 0, 0, 0, 0, 0)
        good = bytearray(msg.pack(c.mav))
        bad = bytearray(good)
        bad[-1] ^= 0xFF                               # a broken CRC: dropped, counted
        c.write(bytes(bad))
        assert c.stats()["comm_errors"] == 1
        assert c.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5) is None
        c.write(bytes(good[:7]))                      # split across writes: a stream link
        c.write(bytes(good[7:]))
        ack = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        assert ack is not None and ack.command == mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE
        # signing: the client's key reaches the vehicle by SETUP_SIGNING; it then signs
        key = bytes(range(32))
        c.mav.setup_signing_send(1, 1, list(key), 1)
        c.setup_signing(key, sign_outgoing=True)
        hb = c.recv_match(type="HEARTBEAT", blocking=True, timeout=2)
        assert hb is not None and hb.get_signed()
    finally:
        c.close()


def test_params_mapping_file_and_bad_input(tmp_path):
    c = mavquad.connect(params={"PILOT_TKO_ALT_M": 7.5})      # names as in a --params file
    try:
        c.param_fetch_one("PILOT_TKO_ALT_M")
        pv = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        assert pv.param_id == "PILOT_TKO_ALT_M" and pv.param_value == 7.5
    finally:
        c.close()
    parm = tmp_path / "v.parm"
    parm.write_text("PILOT_TKO_ALT_M 4.5\n")
    c = mavquad.connect(params=parm)
    try:
        c.param_set_send("PILOT_TKO_ALT_M", 6.0)
        assert c.recv_match(type="PARAM_VALUE", blocking=True, timeout=1).param_value == 6.0
    finally:
        c.close()                                     # saved on close, as mavquad run does
    assert "6" in parm.read_text()
    with pytest.raises(ValueError, match="unknown mavquad profile 'inav'"):
        mavquad.connect(profile="inav")
    with pytest.raises(ValueError, match="NO_SUCH_PARAM"):
        mavquad.connect(params={"NO_SUCH_PARAM": 1})
    with pytest.raises(ValueError, match="out of range"):
        mavquad.connect(home=(95.0, 0.0, 0.0))


def test_px4_profile_and_truth_at_rest():
    c = mavquad.connect(profile="px4")
    try:
        hb = c.wait_heartbeat(timeout=1)
        assert hb.autopilot == mavutil.mavlink.MAV_AUTOPILOT_PX4
        t = c.truth
        assert t.on_ground and t.position_ned_m == (0.0, 0.0, 0.0)
        assert all(math.isfinite(v) for v in t.attitude_rad)
        c.advance(1.0)
        assert c.truth.t_s == pytest.approx(1.0)
    finally:
        c.close()
