"""Black-box: `mavquad run` on its default sensors (realistic, as SITL) with the clients' own readiness checks:
MAVSDK's health (is_global_position_ok, is_home_position_ok: health_all_ok) and DroneKit's
is_armable become true within a few seconds of vehicle time, and the usual flow (arm,
take-off, land) works on the estimator.  A pymavlink observer on a second link records
the vehicle time (time_boot_ms) at which the estimator's flags and SYS_STATUS's GPS health
first read ready."""
from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import pytest
from pymavlink import mavutil

from mavquad.host.run_process import RunProcess, free_udp_port
from support.mavsdk_session import PREAMBLE, read_steps
from support.observer import Observer as BaseObserver

pytestmark = pytest.mark.blackbox
mavlink = mavutil.mavlink
READY_S = 5.0            # "within a few seconds of vehicle time after boot"


class Observer(BaseObserver):
    def __init__(self, port: int):
        self.t_ms = 0
        self.ekf_ready_ms = self.gps_health_ms = self.est_ready_ms = None
        self.max_alt_m = 0.0
        super().__init__(port)

    def on_message(self, m):
        t = m.get_type()
        if hasattr(m, "time_boot_ms"):
            self.t_ms = max(self.t_ms, m.time_boot_ms)
        if t == "EKF_STATUS_REPORT" and m.flags & mavlink.EKF_PRED_POS_HORIZ_ABS and self.ekf_ready_ms is None:
            self.ekf_ready_ms = self.t_ms
        elif t == "ESTIMATOR_STATUS" and m.flags & mavlink.EKF_POS_HORIZ_ABS and self.est_ready_ms is None:
            self.est_ready_ms = self.t_ms
        elif (t == "SYS_STATUS" and m.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_GPS
              and self.gps_health_ms is None):
            self.gps_health_ms = self.t_ms
        elif t == "GLOBAL_POSITION_INT":
            self.max_alt_m = max(self.max_alt_m, m.relative_alt / 1000.0)


MAVSDK_SESSION = PREAMBLE + r'''
say(step="health_all_ok", ok=bool(until(tel.health_all_ok, 30)))
act.set_takeoff_altitude(5.0)
act.arm()
say(step="armed", ok=bool(until(tel.armed, 10)))
act.takeoff()
say(step="takeoff", alt=until(lambda: tel.position().relative_altitude_m > 4.5 and tel.position().relative_altitude_m, 60))
act.land()
say(step="landed", disarmed=until(lambda: not tel.armed(), 90) is not None)
sdk.destroy()
'''


@pytest.mark.skipif(importlib.util.find_spec("mavsdk") is None, reason="mavsdk is not installed")
@pytest.mark.parametrize("profile", ["px4", "ardupilot"])
def test_mavsdk_health_arm_takeoff_land_on_realistic_sensors(profile):
    port = free_udp_port()
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--link", "udpin:127.0.0.1:0",
                    "--profile", profile, "--speed", "2", "--seed", "7")     # run's default sensors
    obs = Observer(rp.port(1))
    try:
        out = subprocess.run([sys.executable, "-c", MAVSDK_SESSION, f"udpin://127.0.0.1:{port}"],
                             capture_output=True, text=True, timeout=240)
        steps, report = read_steps(out, rp)
        assert steps.get("health_all_ok", {}).get("ok"), report
        assert steps.get("armed", {}).get("ok"), report
        assert steps.get("takeoff", {}).get("alt"), report
        assert steps.get("landed", {}).get("disarmed"), report
        assert obs.gps_health_ms is not None and obs.gps_health_ms < READY_S * 1000, obs.gps_health_ms
        ready = obs.est_ready_ms if profile == "px4" else obs.ekf_ready_ms
        assert ready is not None and ready < READY_S * 1000, ready
        assert obs.max_alt_m > 4.5
    finally:
        obs.close()
        rp.stop()


DRONEKIT_SESSION = r'''
import json, sys, time
from dronekit import connect, VehicleMode
def say(**kw):
    print(json.dumps(kw), flush=True)
v = connect(sys.argv[1], wait_ready=True, timeout=60)
deadline = time.monotonic() + 30
while not v.is_armable and time.monotonic() < deadline:
    time.sleep(0.1)
say(step="is_armable", ok=bool(v.is_armable), fix=v.gps_0.fix_type, sats=v.gps_0.satellites_visible,
    ekf_ok=bool(v.ekf_ok))
v.mode = VehicleMode("GUIDED")
v.armed = True
deadline = time.monotonic() + 20
while not v.armed and time.monotonic() < deadline:
    time.sleep(0.1)
say(step="armed", ok=bool(v.armed))
v.simple_takeoff(5)
deadline = time.monotonic() + 60
while v.location.global_relative_frame.alt < 4.5 and time.monotonic() < deadline:
    time.sleep(0.1)
say(step="takeoff", alt=v.location.global_relative_frame.alt)
v.close()
'''


@pytest.mark.skipif(importlib.util.find_spec("dronekit") is None, reason="dronekit2 is not installed")
def test_dronekit_is_armable_and_takes_off_on_realistic_sensors():
    rp = RunProcess("--link", "tcpin:127.0.0.1:0", "--link", "udpin:127.0.0.1:0", "--speed", "2",
                    "--sensors", "realistic", "--seed", "8")      # the flag, as the default
    obs = Observer(rp.port(1))
    try:
        out = subprocess.run([sys.executable, "-c", DRONEKIT_SESSION, f"tcp:127.0.0.1:{rp.port(0)}"],
                             capture_output=True, text=True, timeout=240)
        steps, report = read_steps(out, rp)
        assert steps.get("is_armable", {}).get("ok"), report
        assert steps["is_armable"]["fix"] == 3 and steps["is_armable"]["sats"] == 10, report
        assert steps.get("armed", {}).get("ok"), report
        assert steps.get("takeoff", {}).get("alt", 0) >= 4.5, report
        assert obs.ekf_ready_ms is not None and obs.ekf_ready_ms < READY_S * 1000, obs.ekf_ready_ms
    finally:
        obs.close()
        rp.stop()


def _banner(rp) -> list[str]:
    return [line for line in rp.stderr_lines if "sensors" in line]


def test_the_banner_names_the_sensors_and_which_choice_won(tmp_path):
    """run's default is realistic; a SIM_SENSORS in --params wins over it (named in the
    banner); --sensors wins over the file, which it does not rewrite."""
    parm = tmp_path / "v.parm"
    parm.write_text("SIM_SENSORS 0\n")
    cases = [((), "sensors realistic", False),
             (("--params", str(parm)), "sensors ideal", True),
             (("--params", str(parm), "--sensors", "realistic"), "sensors realistic", False),
             (("--sensors", "ideal"), "sensors ideal", False)]
    for args, want, named in cases:
        with RunProcess("--link", "udpin:127.0.0.1:0", "--quiet", *args) as rp:
            assert rp.alive(), rp.stderr
            lines = _banner(rp)
        assert want in lines[0], (args, rp.stderr)
        assert any(f"SIM_SENSORS in {parm}" in line for line in lines) == named, (args, rp.stderr)
        assert parm.read_text() == "SIM_SENSORS 0\n", args        # a start-up choice is not saved
    with RunProcess("--count", "2", "--link", "udpin:127.0.0.1:0", "--quiet",
                    banner_timeout_s=30) as rp:
        assert rp.alive(), rp.stderr
        vehicles = [line for line in _banner(rp) if line.startswith("mavquad: vehicle sysid")]
    assert len(vehicles) == 2 and all("sensors realistic" in line for line in vehicles), rp.stderr
