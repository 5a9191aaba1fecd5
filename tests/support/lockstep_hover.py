"""A lockstep vehicle (mavquad.connect) armed and hovering after a take-off: the start of
the failure and sensor-fault tests (tests/test_failures.py, tests/test_sensor_faults.py)."""
from __future__ import annotations

import math

import pytest
from pymavlink import mavutil

import mavquad

L = mavutil.mavlink
HOME_ALT_M = 488.0          # connect()'s default home (PX4 SITL's Zurich), AMSL


def hover(profile: str, *, sensors: str, boot_s: float, tolerance_m: float, alt_m: float = 20.0,
          **connect_kwargs):
    """Boot for boot_s (GUIDED in ardupilot), arm, take off to alt_m and hover 15 s; the
    true altitude is checked to tolerance_m.  connect_kwargs go to mavquad.connect."""
    c = mavquad.connect(profile=profile, sensors=sensors, **connect_kwargs)
    c.wait_heartbeat(timeout=2)
    c.advance(boot_s)
    if profile == "ardupilot":
        c.set_mode("GUIDED")
        c.advance(0.2)
    c.arducopter_arm()
    c.advance(0.5)
    nan = math.nan
    c.mav.command_long_send(1, 1, L.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, nan, nan, nan,
                            alt_m if profile == "ardupilot" else HOME_ALT_M + alt_m)
    c.advance(15)
    assert c.truth.altitude_m == pytest.approx(alt_m, abs=tolerance_m)
    return c
