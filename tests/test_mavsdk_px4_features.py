"""Black-box: MAVSDK 4.x (the native binding) uses PX4 features against `mavquad run
--profile px4`, as its examples do: Action.do_orbit (PX4's Orbit), the gyro calibration of
the Calibration plugin (PX4's "[cal]" texts), Param.set_param_float on PX4's own names."""
from __future__ import annotations

import importlib.util
import subprocess
import sys

import pytest

from mavquad.host.run_process import RunProcess, free_udp_port
from support.mavsdk_session import PREAMBLE, read_steps

pytestmark = [pytest.mark.blackbox,
              pytest.mark.skipif(importlib.util.find_spec("mavsdk") is None,
                                 reason="mavsdk is not installed")]
HOME = (47.397742, 8.545594, 488.0)

SESSION = PREAMBLE + r'''
import threading
from mavsdk.plugins.calibration import Calibration
from mavsdk.plugins.param import Param
lat0, lon0 = float(sys.argv[2]), float(sys.argv[3])
say(step="health_all_ok", ok=bool(until(tel.health_all_ok, 30)))
par = Param(system)
par.set_param_float("MPC_XY_VEL_MAX", 8.0)
say(step="param", value=par.get_param_float("MPC_XY_VEL_MAX"))
cal = Calibration(system)
done = threading.Event()
seen = {"progress": [], "result": None}
def on_gyro(result, progress, _user_data):
    seen["result"] = getattr(result, "name", str(result))
    if progress is not None and progress.has_progress:
        seen["progress"].append(progress.progress)
    if seen["result"] != "NEXT":
        done.set()
try:
    cal.calibrate_gyro_async(on_gyro)
    done.wait(30)
except Exception as e:
    seen["error"] = repr(e)
say(step="gyro", **seen)
act.set_takeoff_altitude(6.0)
act.arm()
act.takeoff()
say(step="takeoff", ok=bool(until(lambda: tel.position().relative_altitude_m > 5.5, 60)))
dlat = 20.0 / 111320.0
act.do_orbit(8.0, 2.0, 0, lat0 + dlat, lon0, HOME_ALT + 6.0)
time.sleep(20)
far = []
for _ in range(40):
    p = tel.position_velocity_ned().position
    far.append(math.hypot(p.north_m - 20.0, p.east_m))
    time.sleep(0.1)
say(step="orbit", min=min(far), max=max(far), mode=getattr(tel.flight_mode(), "name", str(tel.flight_mode())))
act.land()
say(step="landed", ok=until(lambda: not tel.armed(), 120) is not None)
sdk.destroy()
'''.replace("HOME_ALT", str(HOME[2]))


def _fly(script):
    """`mavquad run --profile px4` and a MAVSDK child running `script`: its steps, a report."""
    port = free_udp_port()
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--profile", "px4", "--speed", "3",
                    "--home", ",".join(map(str, HOME)))
    try:
        out = subprocess.run([sys.executable, "-c", script, f"udpin://127.0.0.1:{port}",
                              str(HOME[0]), str(HOME[1])], capture_output=True, text=True, timeout=300)
    finally:
        rp.stop()
    return read_steps(out, rp)


def test_mavsdk_orbit_calibration_and_px4_params():
    steps, report = _fly(SESSION)
    assert steps.get("health_all_ok", {}).get("ok"), report
    assert steps.get("param", {}).get("value") == pytest.approx(8.0), report
    gyro = steps.get("gyro", {})
    assert gyro.get("result") == "SUCCESS" and gyro.get("progress"), report
    assert steps.get("takeoff", {}).get("ok"), report
    orbit = steps.get("orbit", {})
    assert 7.0 < orbit.get("min", 0) and orbit.get("max", 99) < 9.0, report
    # MAVSDK has no Orbit flight mode: PX4's POSCTL/ORBIT reads as POSCTL
    assert orbit.get("mode") == "POSCTL", report
    assert steps.get("landed", {}).get("ok"), report


FOLLOW = PREAMBLE + r'''
from mavsdk.plugins.follow_me import FollowMe, Config, TargetLocation
lat0, lon0 = float(sys.argv[2]), float(sys.argv[3])
say(step="health_all_ok", ok=bool(until(tel.health_all_ok, 30)))
fm = FollowMe(system)
fm.set_config(Config(follow_height_m=8.0, follow_distance_m=6.0, responsiveness=0.2,
                     altitude_mode=0, max_tangential_vel_m_s=5.0, follow_angle_deg=180.0))
say(step="config", distance=fm.get_config().follow_distance_m)
act.set_takeoff_altitude(5.0)
act.arm()
act.takeoff()
say(step="takeoff", ok=bool(until(lambda: tel.position().relative_altitude_m > 4.5, 60)))
north = 10.0
fm.start()                                   # (MAVSDK: NOT_ACTIVE for a target before start)
say(step="active", ok=bool(until(fm.is_active, 10)))     # the HEARTBEAT shows Follow Me
for _ in range(60):                          # the target walks north at 1.5 m/s (in vehicle time: x3)
    north += 1.5 * 0.1 * 3
    fm.set_target_location(TargetLocation(lat0 + north / 111320.0, lon0, HOME_ALT, 1.5, 0.0, 0.0))
    time.sleep(0.1)
p = tel.position_velocity_ned().position
say(step="follow", north=p.north_m, target=north, alt=-p.down_m, active=fm.is_active())
fm.stop()
act.land()
say(step="landed", ok=until(lambda: not tel.armed(), 120) is not None)
sdk.destroy()
'''.replace("HOME_ALT", str(HOME[2]))


def test_mavsdk_follow_me():
    steps, report = _fly(FOLLOW)
    assert steps.get("config", {}).get("distance") == pytest.approx(6.0), report
    assert steps.get("takeoff", {}).get("ok"), report
    assert steps.get("active", {}).get("ok"), report
    f = steps.get("follow", {})
    assert f.get("active") and abs(f["north"] - (f["target"] - 6.0)) < 4.0, report   # trailing, catching up
    assert abs(f["alt"] - 8.0) < 1.0, report
    assert steps.get("landed", {}).get("ok"), report
