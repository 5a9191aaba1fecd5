"""Black-box: a MAVSDK (4.x, the native binding) session against `mavquad run`: connect,
health_all_ok, arm, take-off, offboard position setpoints, land, disarmed at the end.

MAVSDK runs in a child process (its C++ core owns threads that must not outlive a test),
printing one JSON line per step; a pymavlink observer on a second link checks what the
vehicle did: altitude reached, position tracked, mode in the heartbeat.
"""
from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from mavquad.host.run_process import RunProcess, free_udp_port
from support.mavsdk_session import PREAMBLE
from support.observer import Observer as BaseObserver

pytestmark = [pytest.mark.blackbox,
              pytest.mark.skipif(importlib.util.find_spec("mavsdk") is None,
                                 reason="mavsdk is not installed")]
mavlink = mavutil.mavlink

SESSION = PREAMBLE + r'''
from mavsdk.plugins.offboard import Offboard, PositionNedYaw
off = Offboard(system)
say(step="health_all_ok", ok=bool(until(tel.health_all_ok, 30)))
act.set_takeoff_altitude(5.0)
act.arm()
say(step="armed", ok=bool(until(tel.armed, 10)))
act.takeoff()
alt = until(lambda: tel.position().relative_altitude_m > 4.5 and tel.position().relative_altitude_m, 60)
say(step="takeoff", alt=alt)
off.set_position_ned(PositionNedYaw(0.0, 0.0, -5.0, 0.0))
off.start()
say(step="offboard", ok=bool(until(off.is_active, 10)))
off.set_position_ned(PositionNedYaw(5.0, 0.0, -5.0, 0.0))
north = until(lambda: abs(tel.position_velocity_ned().position.north_m - 5.0) < 0.3
              and tel.position_velocity_ned().position.north_m, 60)
say(step="offboard_north", north=north)
off.stop()
act.land()
disarmed = until(lambda: not tel.armed(), 90) is not None
say(step="landed", disarmed=disarmed and not tel.armed(), alt=tel.position().relative_altitude_m)
sdk.destroy()
'''


class Observer(BaseObserver):
    """A pymavlink client on another link that records the vehicle's telemetry."""

    def __init__(self, port: int):
        self.modes: set[int] = set()
        self.max_alt_m = 0.0
        self.max_north_m = -1e9
        self.armed_seen = False
        self.last_hb = None
        super().__init__(port)

    def on_message(self, m):
        t = m.get_type()
        if t == "HEARTBEAT":
            self.last_hb = m
            self.modes.add(m.custom_mode)
            self.armed_seen |= bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        elif t == "GLOBAL_POSITION_INT":
            self.max_alt_m = max(self.max_alt_m, m.relative_alt / 1000.0)
        elif t == "LOCAL_POSITION_NED":
            self.max_north_m = max(self.max_north_m, m.x)


@pytest.mark.parametrize("profile, transport", [("ardupilot", "udp"), ("px4", "udp"),
                                                ("ardupilot", "tcp")])
def test_mavsdk_arm_takeoff_offboard_land(profile, transport):
    if transport == "udp":
        port = free_udp_port()
        vehicle_link, sdk_url = f"udpout:127.0.0.1:{port}", f"udpin://127.0.0.1:{port}"
    else:
        vehicle_link, sdk_url = "tcpin:127.0.0.1:0", None
    rp = RunProcess("--link", vehicle_link, "--link", "udpin:127.0.0.1:0",
                    "--profile", profile, "--speed", "2")
    if sdk_url is None:
        sdk_url = f"tcpout://127.0.0.1:{rp.port(0)}"          # MAVSDK as the TCP client
    obs = Observer(rp.port(1))
    try:
        out = subprocess.run([sys.executable, "-c", SESSION, sdk_url],
                             capture_output=True, text=True, timeout=240)
        steps = {}
        for line in out.stdout.splitlines():
            if line.startswith("{"):
                d = json.loads(line)
                steps[d.pop("step")] = d
        report = f"{steps}\n{out.stderr[-3000:]}\n{rp.stderr}"
        assert steps.get("autopilot", {}).get("ok"), report
        assert steps.get("health_all_ok", {}).get("ok"), report
        assert steps.get("armed", {}).get("ok"), report
        assert steps.get("takeoff", {}).get("alt"), report
        assert steps.get("offboard", {}).get("ok"), report
        assert steps.get("offboard_north", {}).get("north"), report
        assert steps.get("landed", {}).get("disarmed"), report
        time.sleep(0.5)
        # what the vehicle did, seen from another link
        assert obs.armed_seen and obs.max_alt_m > 4.5 and obs.max_north_m > 4.5
        assert obs.last_hb is not None
        assert not obs.last_hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        if profile == "ardupilot":
            assert 4 in obs.modes                        # GUIDED (offboard and take-off)
        else:
            assert (6 << 16) in obs.modes                # PX4 OFFBOARD main mode
    finally:
        obs.close()
        rp.stop()
