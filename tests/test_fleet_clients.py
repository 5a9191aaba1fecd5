"""Black-box: a fleet of 10 in one `mavquad run --count 10` (through `mavquad.Fleet`), with
MAVSDK (the 4.x native binding, one session each) flying a mission on two vehicles and
pymavlink a mission on a third, while pymavlink holds the seven others hovering: every
client talks to its own vehicle's port only, each mission is flown about its own vehicle's
home, and the hovering vehicles stay where they are (issue 12, part 1's "done when")."""
from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

import mavquad
from firmware_sim import frames
from support.mavsdk_session import PREAMBLE, read_steps

pytestmark = [pytest.mark.blackbox,
              pytest.mark.skipif(importlib.util.find_spec("mavsdk") is None,
                                 reason="mavsdk is not installed")]
mavlink = mavutil.mavlink
HOME = (47.397742, 8.545594, 488.0)
N = 10
SPEED = 2.0
MAVSDK_VEHICLES = (0, 5)          # fleet indices flown by MAVSDK
PYMAVLINK_MISSION = 8             # flown by a pymavlink mission
WAIT_S = 30.0                     # wall-clock guards, never figures under test

SESSION = PREAMBLE + r'''
from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
lat0, lon0, side_m, alt_m = (float(v) for v in sys.argv[2:6])
mis = Mission(system)
say(step="sysid", ok=True, sysid=system.get_system_id())
say(step="health_all_ok", ok=bool(until(tel.health_all_ok, 60)))
dlat = side_m / 111320.0
dlon = side_m / (111320.0 * math.cos(math.radians(lat0)))
square = [(dlat, 0.0), (dlat, dlon), (0.0, dlon)]
items = [MissionItem(latitude_deg=lat0 + a, longitude_deg=lon0 + b, relative_altitude_m=alt_m,
                     speed_m_s=5.0, is_fly_through=False, acceptance_radius_m=1.0)
         for a, b in square]
mis.set_return_to_launch_after_mission(False)
mis.upload_mission(MissionPlan(items))
act.arm()
say(step="armed", ok=bool(until(tel.armed, 20)))
mis.start_mission()
say(step="finished", ok=bool(until(mis.is_mission_finished, 200)))
pv = tel.position_velocity_ned().position
say(step="end", north=pv.north_m, east=pv.east_m, down=pv.down_m)
sdk.destroy()
'''


def _connect(member):
    c = mavutil.mavlink_connection(member.connection_string("pymavlink"), source_system=255,
                                   source_component=190, dialect="all")
    hb = c.wait_heartbeat(timeout=WAIT_S)
    assert hb is not None and hb.get_srcSystem() == member.sysid
    return c


def _ack(c, cmd, timeout=WAIT_S):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if m is not None and m.command == cmd:
            return m
    return None


def _arm(c):
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:            # pre-arm checks settle after boot
        c.mav.command_long_send(c.target_system, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                1, 0, 0, 0, 0, 0, 0)
        ack = _ack(c, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 3)
        if ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED:
            return
        time.sleep(0.3)
    pytest.fail(f"vehicle {c.target_system} did not arm")


def _hover(c):
    """PX4's way up from pymavlink: arm in Hold, NAV_TAKEOFF with no altitude (NaN: the
    default MIS_TAKEOFF_ALT, 2.5 m)."""
    _arm(c)
    nan = math.nan
    c.mav.command_long_send(c.target_system, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0,
                            0, 0, 0, nan, nan, nan, nan)
    ack = _ack(c, mavlink.MAV_CMD_NAV_TAKEOFF)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED


def _upload_mission(c, items):
    """The mission protocol from pymavlink's side: MISSION_COUNT, then each requested
    MISSION_ITEM_INT, until MISSION_ACK."""
    c.mav.mission_count_send(c.target_system, 1, len(items), 0)
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        m = c.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                         blocking=True, timeout=0.5)
        if m is None:
            continue
        if m.get_type() == "MISSION_ACK":
            return m.type
        seq, frame, cmd, p1, lat, lon, alt = items[m.seq]
        c.mav.mission_item_int_send(c.target_system, 1, m.seq, frame, cmd, 0, 1, p1, 0, 0,
                                    math.nan, lat, lon, alt, 0)
    return None


def test_ten_vehicles_two_mavsdk_missions_one_pymavlink_mission_seven_hover(tmp_path):
    with mavquad.Fleet(N, profile="px4", speed=SPEED, home=HOME, spacing_m=20.0,
                       log_dir=tmp_path / "logs") as fleet:
        homes = {}
        for m in fleet:
            t = m.truth
            homes[m.sysid] = (t.lat_deg, t.lon_deg)
        # the two MAVSDK sessions, each on its own vehicle, each a square of its own size
        sessions = {}
        for k, i in enumerate(MAVSDK_VEHICLES):
            m = fleet[i]
            lat, lon = homes[m.sysid]
            side, alt = 10.0 + 5.0 * k, 8.0 + 2.0 * k
            sessions[i] = (subprocess.Popen(
                [sys.executable, "-c", SESSION, m.connection_string("mavsdk"), repr(lat),
                 repr(lon), repr(side), repr(alt)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), side, alt)
        # pymavlink: seven hover, one flies a mission
        conns = {i: _connect(fleet[i]) for i in range(N) if i not in MAVSDK_VEHICLES}
        for i, c in conns.items():
            if i != PYMAVLINK_MISSION:
                _hover(c)
        c = conns[PYMAVLINK_MISSION]
        lat, lon = homes[fleet[PYMAVLINK_MISSION].sysid]
        ne = [(0.0, 0.0), (12.0, 0.0), (12.0, -12.0)]
        items = [(0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_TAKEOFF, 0.0,
                  int(lat * 1e7), int(lon * 1e7), 6.0)]
        for n, e in ne[1:]:
            la, lo, _ = frames.global_from_ned(n, e, 0.0, lat, lon, HOME[2])
            items.append((len(items), mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                          mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, int(la * 1e7), int(lo * 1e7), 6.0))
        assert _upload_mission(c, items) == mavlink.MAV_MISSION_ACCEPTED
        _arm(c)
        c.mav.command_long_send(c.target_system, 1, mavlink.MAV_CMD_MISSION_START, 0,
                                0, 0, 0, 0, 0, 0, 0)
        assert _ack(c, mavlink.MAV_CMD_MISSION_START).result == mavlink.MAV_RESULT_ACCEPTED
        reached = set()
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(reached) < len(items):
            r = c.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=0.5)
            if r is not None:
                reached.add(r.seq)
        assert reached == set(range(len(items))), reached
        end = fleet[PYMAVLINK_MISSION].truth
        assert math.hypot(end.position_ned_m[0] - 12.0, end.position_ned_m[1] + 12.0) < 1.5
        # the MAVSDK missions
        for i, (proc, side, alt) in sessions.items():
            out, err = proc.communicate(timeout=300)
            steps, report = read_steps(subprocess.CompletedProcess(proc.args, proc.returncode,
                                                                   out, err), fleet)
            assert steps["sysid"]["sysid"] == fleet[i].sysid, report
            for step in ("autopilot", "health_all_ok", "armed", "finished"):
                assert steps.get(step, {}).get("ok"), report
            # ended at the square's last corner (0, side) about its own vehicle's home
            e = steps["end"]
            assert math.hypot(e["north"], e["east"] - side) < 1.5 and abs(-e["down"] - alt) < 1.0, report
        # the seven hovering vehicles held their places above their own homes
        for i in conns:
            if i == PYMAVLINK_MISSION:
                continue
            t = fleet[i].truth
            n, e, _ = frames.ned_from_global(t.lat_deg, t.lon_deg, HOME[2], *homes[fleet[i].sysid], HOME[2])
            # on run's default realistic sensors both readings are estimates, each within
            # 0.3 m of the truth at worst (README): 0.6 m, against the 12 m a mission flies
            assert not t.on_ground and t.altitude_m == pytest.approx(2.5, abs=0.6), (i, t)
            assert math.hypot(n, e) < 0.6, (i, n, e)
        for c in conns.values():
            c.close()
        # each vehicle kept its own tlog
        assert all(p and p.endswith(".tlog") for p in fleet.tlog_paths)
        assert len(set(fleet.tlog_paths)) == N
