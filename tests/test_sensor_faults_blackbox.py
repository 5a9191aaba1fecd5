"""Black-box: sensor faults on `mavquad run --sensors realistic` through the clients' own
ways in (issue 11 part 3).

- px4, MAVSDK's failure plugin (the sync MAVSDK-Python here; its inject() raises on any
  result but SUCCESS): GPS WRONG and then STUCK are accepted after SYS_FAILURE_EN 1, the
  estimator flags the wrong fix a glitch (ESTIMATOR_STATUS's ESTIMATOR_GPS_GLITCH) and,
  once it believes it (7 s), LOCAL_POSITION_NED jumps by the 70 m; OK undoes it.
- ardupilot, pymavlink and ArduPilot SITL's SIM_* parameters: SIM_GPS_GLITCH_X moves the
  fix ("GPS Glitch or Compass error", then "Glitch cleared"), SIM_BARO_DISABLE takes the
  barometer's health out of SYS_STATUS and the vehicle holds its height on the GPS
  vertical velocity without a failsafe.

A pymavlink observer on a second link records what the vehicle sent, in vehicle time
(time_boot_ms); nothing here asserts wall-clock time."""
from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from mavquad.host.run_process import RunProcess, free_udp_port
from support.mavsdk_session import PREAMBLE, read_steps
from support.observer import Observer as BaseObserver

pytestmark = pytest.mark.blackbox
mavlink = mavutil.mavlink


class Observer(BaseObserver):
    def __init__(self, port: int):
        self.t_ms = 0
        self.texts: list[tuple[int, str]] = []
        self.glitch_ms: list[int] = []
        self.local: list[tuple[int, float, float, float]] = []
        self.baro_health: list[tuple[int, bool]] = []
        self.alt: list[tuple[int, float]] = []
        self.modes: list[int] = []
        super().__init__(port)

    def on_message(self, m):
        t = m.get_type()
        if hasattr(m, "time_boot_ms"):
            self.t_ms = max(self.t_ms, m.time_boot_ms)
        if t == "STATUSTEXT":
            self.texts.append((self.t_ms, m.text))
        elif t in ("ESTIMATOR_STATUS", "EKF_STATUS_REPORT"):
            bit = mavlink.ESTIMATOR_GPS_GLITCH if t == "ESTIMATOR_STATUS" else mavlink.EKF_GPS_GLITCHING
            if m.flags & bit:
                self.glitch_ms.append(self.t_ms)
        elif t == "LOCAL_POSITION_NED":
            self.local.append((m.time_boot_ms, m.x, m.y, m.z))
        elif t == "SYS_STATUS":
            self.baro_health.append((self.t_ms, bool(m.onboard_control_sensors_health
                                                     & mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE)))
        elif t == "GLOBAL_POSITION_INT":
            self.alt.append((m.time_boot_ms, m.relative_alt / 1000.0))
        elif t == "HEARTBEAT" and m.type != mavlink.MAV_TYPE_GCS:
            self.modes.append(m.custom_mode)

    def wait_t(self, t_ms: int, timeout_s: float = 120.0) -> bool:
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while self.t_ms < t_ms and time.monotonic() < deadline:
                self.cond.wait(0.2)
        return self.t_ms >= t_ms


MAVSDK_SESSION = PREAMBLE + r'''
from mavsdk.plugins.failure import Failure, FailureUnit, FailureType
from mavsdk.plugins.param import Param
Param(system).set_param_int("SYS_FAILURE_EN", 1)
say(step="health_all_ok", ok=bool(until(tel.health_all_ok, 30)))
act.set_takeoff_altitude(10.0)
act.arm()
act.takeoff()
say(step="takeoff", alt=until(lambda: tel.position().relative_altitude_m > 9.5 and tel.position().relative_altitude_m, 60))
fail = Failure(system)
def inject(kind):
    try:
        fail.inject(FailureUnit.SENSOR_GPS, getattr(FailureType, kind), 0)
        return "SUCCESS"                 # anything else raises
    except Exception as e:
        return f"error: {e}"
say(step="wrong", result=inject("WRONG"))
time.sleep(6.0)                  # --speed 2: 12 s of vehicle time
say(step="stuck", result=inject("STUCK"))
time.sleep(1.0)
say(step="ok", result=inject("OK"))
sdk.destroy()
'''


@pytest.mark.skipif(importlib.util.find_spec("mavsdk") is None, reason="mavsdk is not installed")
def test_mavsdk_failure_plugin_gps_wrong_and_stuck_on_px4():
    port = free_udp_port()
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--link", "udpin:127.0.0.1:0",
                    "--profile", "px4", "--speed", "2", "--sensors", "realistic", "--seed", "3")
    obs = Observer(rp.port(1))
    try:
        out = subprocess.run([sys.executable, "-c", MAVSDK_SESSION, f"udpin://127.0.0.1:{port}"],
                             capture_output=True, text=True, timeout=240)
        steps, report = read_steps(out, rp)
        assert steps.get("takeoff", {}).get("alt"), report
        for step in ("wrong", "stuck", "ok"):
            assert steps.get(step, {}).get("result") == "SUCCESS", report
        assert obs.glitch_ms, report                              # rejected: a GPS glitch
        t0 = obs.glitch_ms[0]
        xy = [(t, x, y) for t, x, y, _ in obs.local if t >= t0 - 1000]
        before = next((x, y) for t, x, y in xy if t >= t0 - 1000)
        jumped = [t for t, x, y in xy if math.hypot(x - before[0], y - before[1]) > 50.0]
        assert jumped and 6000 <= jumped[0] - t0 <= 10000, (t0, jumped[:3], report)
    finally:
        obs.close()
        rp.stop()


def _guided_takeoff(c, alt_m: float):
    c.wait_heartbeat(timeout=30)
    mode = c.mode_mapping()["GUIDED"]
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        c.mav.set_mode_send(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)
        c.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        m = c.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if m and m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
            break
    c.mav.command_long_send(1, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, alt_m)


def test_pymavlink_sim_gps_glitch_and_baro_disable_on_ardupilot():
    rp = RunProcess("--link", "tcpin:127.0.0.1:0", "--link", "udpin:127.0.0.1:0", "--speed", "2",
                    "--sensors", "realistic", "--seed", "4")
    obs = Observer(rp.port(1))
    c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{rp.port(0)}", source_system=255, dialect="all")
    try:
        _guided_takeoff(c, 10.0)
        assert obs.wait_t(obs.t_ms + 20_000), rp.stderr[-2000:]
        assert max(a for _, a in obs.alt[-20:]) > 9.0, obs.alt[-5:]
        t0 = obs.t_ms
        c.param_set_send("SIM_GPS_GLITCH_X", 0.0003)              # 33 m north, degrees as SITL's
        assert obs.wait_t(t0 + 12_000)
        said = [(t - t0, x) for t, x in obs.texts if t >= t0]
        words = [x for _, x in said]
        assert "GPS Glitch or Compass error" in words and "Glitch cleared" in words, said
        assert [t for t, x in said if x == "Glitch cleared"][0] >= 6000, said
        assert "EKF variance" not in words, said
        t1 = obs.t_ms
        c.param_set_send("SIM_BARO_DISABLE", 1)
        assert obs.wait_t(t1 + 20_000)
        health = [ok for t, ok in obs.baro_health if t >= t1 + 2000]
        assert health and not any(health), obs.baro_health[-5:]
        alts = [a for t, a in obs.alt if t >= t1]
        assert min(alts) > 6.0 and max(alts) < 14.0, (min(alts), max(alts))   # no failsafe, no crash
        assert not any("Failsafe" in x for t, x in obs.texts if t >= t1), obs.texts[-5:]
    finally:
        c.close()
        obs.close()
        rp.stop()
