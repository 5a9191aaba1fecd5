"""Black-box: a MAVProxy session through its stdin, as a user types it (MAVLINK.md,
"Driving MAVProxy from a test"), with a pymavlink observer on a second link checking what
the vehicle really did."""
from __future__ import annotations

import importlib.util
import time

import pytest
from pymavlink import mavutil

from mavquad.host.run_process import RunProcess, free_udp_port

pytestmark = [pytest.mark.blackbox,
              pytest.mark.skipif(importlib.util.find_spec("MAVProxy") is None,
                                 reason="MAVProxy is not installed")]
mavlink = mavutil.mavlink

from support.mavproxy_driver import MavProxy  # noqa: E402




def _observer(port: int):
    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=200,
                                   source_component=190, dialect="all")
    c.mav.heartbeat_send(6, 8, 0, 0, 0)
    return c


def _recv(c, mtype, cond=lambda m: True, timeout=20.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type=mtype, blocking=True, timeout=0.5)
        if m is not None and m.get_srcSystem() == 1 and cond(m):
            return m
        if m is None:
            c.mav.heartbeat_send(6, 8, 0, 0, 0)
    return None


def test_mavproxy_fetch_set_guided_arm_takeoff(tmp_path):
    port = free_udp_port()
    mp = MavProxy(f"udpin:127.0.0.1:{port}", tmp_path)
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--link", "udpin:127.0.0.1:0")
    try:
        assert mp.expect("online system 1"), "\n".join(mp.lines) + rp.stderr
        obs = _observer(rp.port(1))
        assert _recv(obs, "HEARTBEAT") is not None
        mp.send("param fetch")
        line = mp.expect("Received")
        assert line is not None and "parameters" in line, "\n".join(mp.lines)
        fetched = int(line.split("Received")[1].split()[0])
        obs.mav.param_request_read_send(1, 1, b"", 0)
        first = _recv(obs, "PARAM_VALUE", lambda m: m.param_index == 0)
        assert first is not None and fetched == first.param_count     # every one of them
        mp.send("param set WP_SPD 6.5")
        obs.mav.param_request_read_send(1, 1, b"WP_SPD", -1)
        deadline = time.monotonic() + 10
        pv = None
        while time.monotonic() < deadline:
            pv = _recv(obs, "PARAM_VALUE", lambda m: m.param_id == "WP_SPD", 1.0)
            if pv is not None and abs(pv.param_value - 6.5) < 1e-6:
                break
            obs.mav.param_request_read_send(1, 1, b"WP_SPD", -1)
        assert pv is not None and pv.param_value == pytest.approx(6.5)
        mp.send("mode GUIDED")
        assert _recv(obs, "HEARTBEAT", lambda m: m.custom_mode == 4) is not None
        assert mp.expect("GUIDED>") is not None
        mp.send("arm throttle")
        armed = _recv(obs, "HEARTBEAT",
                      lambda m: m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        assert armed is not None, "\n".join(mp.lines)
        mp.send("takeoff 5")
        up = _recv(obs, "GLOBAL_POSITION_INT", lambda m: m.relative_alt > 4700, 30)
        assert up is not None, "\n".join(mp.lines)
        hb = _recv(obs, "HEARTBEAT")
        assert hb.custom_mode == 4 and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        assert any("NAV_TAKEOFF: ACCEPTED" in l for l in mp.lines)
    finally:
        mp.close()
        rp.stop()
    assert "Traceback" not in rp.stderr


def test_mavproxy_signing_setup_then_signed_commands_work(tmp_path):
    """`signing setup PASSPHRASE` sends SETUP_SIGNING (key = sha256) and signs from then on:
    the vehicle must verify MAVProxy's signatures (it refuses unsigned input after the
    setup) for the following mode change to happen."""
    port = free_udp_port()
    mp = MavProxy(f"udpin:127.0.0.1:{port}", tmp_path)
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--link", "udpin:127.0.0.1:0")
    try:
        assert mp.expect("online system 1"), "\n".join(mp.lines) + rp.stderr
        obs = _observer(rp.port(1))
        assert _recv(obs, "HEARTBEAT") is not None
        mp.send("signing setup mavquad-test")
        assert mp.expect("Setup signing key") is not None, "\n".join(mp.lines)
        deadline = time.monotonic() + 10
        while "signing on" not in rp.stderr and time.monotonic() < deadline:
            time.sleep(0.1)
        assert "signing on" in rp.stderr
        mp.send("mode GUIDED")
        assert _recv(obs, "HEARTBEAT", lambda m: m.custom_mode == 4) is not None, \
            "\n".join(mp.lines) + rp.stderr
        mp.send("mode LOITER")
        assert _recv(obs, "HEARTBEAT", lambda m: m.custom_mode == 5) is not None
    finally:
        mp.close()
        rp.stop()
