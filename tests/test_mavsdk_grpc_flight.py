"""Black-box: MAVSDK-Python over gRPC (mavsdk_grpc, the API of MAVSDK-Python's examples)
flies `mavquad run --profile px4` with the calls of the examples goto.py and do_orbit.py:
Action.goto_location with an AMSL altitude (MAVSDK switches to Hold, then DO_REPOSITION in
COMMAND_INT frame GLOBAL), Action.do_orbit with an AMSL altitude (COMMAND_INT left at frame
GLOBAL_RELATIVE_ALT: PX4 reads z as AMSL whatever the frame), then Return.  The examples
themselves are third-party (tools/run_examples.py runs them); this is our script of the same
calls.  Its own mavsdk_server on a free gRPC port and a free UDP port: no fixed port."""
from __future__ import annotations

import importlib.util
import json
import socket
import subprocess
import sys

import pytest

from mavquad.host.run_process import RunProcess, free_udp_port
from support.mavsdk_session import read_steps

pytestmark = [pytest.mark.blackbox,
              pytest.mark.skipif(importlib.util.find_spec("mavsdk_grpc") is None,
                                 reason="mavsdk-grpc is not installed")]
HOME = (47.397742, 8.545594, 488.0)

SESSION = r'''
import asyncio, json, math, sys
from mavsdk_grpc import System
from mavsdk_grpc.action import OrbitYawBehavior

def say(**kw):
    print(json.dumps(kw), flush=True)

async def until(aiter, pred, limit):
    """The first item of a telemetry stream for which pred holds, or None after limit items."""
    n = 0
    async for x in aiter:
        if pred(x):
            return x
        n += 1
        if n >= limit:
            return None

async def main():
    drone = System(port=int(sys.argv[2]))
    await drone.connect(system_address=sys.argv[1])
    await until(drone.core.connection_state(), lambda s: s.is_connected, 10**6)
    await until(drone.telemetry.health(),
                lambda h: h.is_global_position_ok and h.is_home_position_ok, 10**6)
    home = await until(drone.telemetry.home(), lambda h: True, 1)
    tel = drone.telemetry
    await drone.action.arm()
    await drone.action.takeoff()
    p = await until(tel.position(), lambda p: p.relative_altitude_m > 2.0, 2000)
    say(step="takeoff", ok=p is not None)
    # goto.py: 15 m north of home, 12 m above it (goto_location takes AMSL)
    dlat = 15.0 / 111195.0
    await drone.action.goto_location(home.latitude_deg + dlat, home.longitude_deg,
                                     home.absolute_altitude_m + 12.0, 0)
    pv = await until(tel.position_velocity_ned(), lambda v: math.hypot(
        v.position.north_m - 15.0, v.position.east_m) < 0.5 and abs(-v.position.down_m - 12.0) < 0.5,
        3000)
    say(step="goto", ok=pv is not None,
        at=None if pv is None else [pv.position.north_m, pv.position.east_m, -pv.position.down_m])
    # do_orbit.py: radius 8 m round a point 25 m north of home, 10 m above home (AMSL given)
    await drone.action.do_orbit(8.0, 2.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                                home.latitude_deg + 25.0 / 111195.0, home.longitude_deg,
                                home.absolute_altitude_m + 10.0)
    radius = lambda v: math.hypot(v.position.north_m - 25.0, v.position.east_m)
    top = [0.0]
    def on_circle(v):
        top[0] = max(top[0], -v.position.down_m)
        return abs(radius(v) - 8.0) < 0.5 and abs(-v.position.down_m - 10.0) < 0.3
    got = await until(tel.position_velocity_ned(), on_circle, 5000)
    rs, hs, n = [], [], 0
    if got is not None:
        async for v in tel.position_velocity_ned():
            rs.append(radius(v))
            hs.append(-v.position.down_m)
            if len(rs) >= 150:
                break
    say(step="orbit", on=got is not None, top_before=top[0], r=[min(rs or [0]), max(rs or [0])],
        h=[min(hs or [0]), max(hs or [0])], mode=str(await until(tel.flight_mode(), lambda m: True, 1)))
    await drone.action.return_to_launch()
    a = await until(tel.armed(), lambda armed: not armed, 20000)
    say(step="rtl", disarmed=a is not None)

asyncio.run(asyncio.wait_for(main(), 400))
'''


def test_mavsdk_grpc_goto_orbit_and_return():
    port = free_udp_port()
    with socket.socket() as s:                  # a free TCP port for its gRPC server
        s.bind(("127.0.0.1", 0))
        grpc_port = s.getsockname()[1]
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--profile", "px4", "--speed", "3",
                    "--home", ",".join(map(str, HOME)))
    try:
        out = subprocess.run([sys.executable, "-c", SESSION, f"udpin://127.0.0.1:{port}",
                              str(grpc_port)], capture_output=True, text=True, timeout=450)
    finally:
        rp.stop()
    steps, report = read_steps(out, rp)
    assert steps.get("takeoff", {}).get("ok"), report
    assert steps.get("goto", {}).get("ok"), report
    orbit = steps.get("orbit", {})
    assert orbit.get("on"), report
    # the altitude is AMSL: 10 m above home, never the 498 m above it a relative reading gives
    assert orbit["top_before"] < 12.5, report
    assert 7.0 < orbit["r"][0] and orbit["r"][1] < 9.0, report
    assert 9.0 < orbit["h"][0] and orbit["h"][1] < 11.0, report
    # MAVSDK has no Orbit flight mode: PX4's POSCTL/ORBIT reads as POSCTL
    assert orbit["mode"] == "POSCTL", report
    assert steps.get("rtl", {}).get("disarmed"), report
