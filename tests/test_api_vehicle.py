"""mavquad.Vehicle: `mavquad run` as a child on free loopback ports, driven from the API
(black-box: a child process and sockets)."""
from __future__ import annotations

import os

import pytest
from pymavlink import mavutil

import mavquad
from mavquad.api import VehicleError

pytestmark = pytest.mark.blackbox


def test_vehicle_tcp_and_udp_clients_params_truth_and_stop(tmp_path):
    with mavquad.Vehicle(profile="ardupilot", speed=4, params={"PILOT_TKO_ALT_M": 4.0},
                         home=(46.0, 7.0, 500.0), log_dir=tmp_path) as v:
        assert v.alive and v.connection_string() == f"tcp:127.0.0.1:{v.port('tcp')}"
        assert v.connection_string("mavsdk") == f"tcpout://127.0.0.1:{v.port('tcp')}"
        assert v.connection_string("mavproxy", "udp") == f"udpout:127.0.0.1:{v.port('udp')}"
        own_dir = os.path.dirname(v.params)
        c = mavutil.mavlink_connection(v.connection_string(), source_system=255)
        u = mavutil.mavlink_connection(v.connection_string(transport="udp"), source_system=250)
        try:
            assert c.wait_heartbeat(timeout=10) is not None
            u.mav.heartbeat_send(6, 8, 0, 0, 0)          # over UDP the client speaks first
            assert u.wait_heartbeat(timeout=10) is not None
            c.param_fetch_one("PILOT_TKO_ALT_M")
            pv = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=5)
            assert pv is not None and pv.param_value == 4.0
            t0 = v.truth
            assert t0.source == "telemetry" and t0.on_ground is True
            # the estimate at boot on run's default realistic sensors: 4.5e-6 deg is 0.5 m,
            # beyond the estimator's 0.13 m RMS (ideal sensors: the plant to float32)
            assert t0.lat_deg == pytest.approx(46.0, abs=4.5e-6) and t0.alt_m == pytest.approx(500.0, abs=0.5)
            # take off with pymavlink: the truth side channel sees the climb
            assert c.recv_match(type="SYS_STATUS", blocking=True, timeout=10)
            c.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
            for _ in range(10):
                c.set_mode("GUIDED")
                c.arducopter_arm()
                if c.recv_match(type="HEARTBEAT", blocking=True, timeout=3,
                                condition="HEARTBEAT.base_mode & 128"):
                    break
            c.mav.command_long_send(1, 0, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 0)
            assert c.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=30,
                                condition="GLOBAL_POSITION_INT.relative_alt > 3800")
            c.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=5)
            t1 = v.truth
            assert t1.t_s > t0.t_s and t1.altitude_m > 3.0 and t1.on_ground is False
            assert v.tlog_path and v.tlog_path.startswith(str(tmp_path))
        finally:
            c.close()
            u.close()
    assert v.stop() == 0 and not v.alive                 # orderly, and idempotent
    assert not os.path.exists(own_dir)                   # the mapping's own .parm is gone
    assert os.path.getsize(v.tlog_path) > 1000


def test_bad_input_is_one_clear_error(tmp_path):
    with pytest.raises(ValueError, match="unknown mavquad profile 'arducopter'"):
        mavquad.Vehicle(profile="arducopter")
    with pytest.raises(ValueError, match="speed 0 out of range"):
        mavquad.Vehicle(speed=0)
    with pytest.raises(ValueError, match="params: X = nan"):
        mavquad.Vehicle(params={"X": float("nan")})
    with pytest.raises(VehicleError, match="mavquad run did not start.*--mission"):
        mavquad.Vehicle(mission=tmp_path / "missing.plan")
    v = mavquad.Vehicle(start=False)
    with pytest.raises(ValueError, match="client 'qgc'"):
        v.connection_string("qgc")
    with pytest.raises(VehicleError, match="not started"):
        v.connection_string()
    assert v.stop() is None
