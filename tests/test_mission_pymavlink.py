"""Black-box: a pymavlink client uploads a QGC WPL 110 file with home at item 0 (loaded
with mavwp, sent as MAVProxy's `wp load` sends it) to `mavquad run`, takes off, switches
to AUTO and checks every waypoint was reached (MISSION_ITEM_REACHED) within its acceptance
radius, the mission ending as its last item says (RTL: disarmed at home).  Also
`mavquad run --mission FILE` with the same file, downloaded back."""
from __future__ import annotations

import math
import time

import pytest
from pymavlink import mavutil, mavwp

from mavquad.host.run_process import RunProcess
from support.mission_client import home_first_rows, wpl_text
from support.stack import HOME
from support.pymavlink_client import command, connect_udp, recv, wait_vehicle_heartbeat

pytestmark = pytest.mark.blackbox
mavlink = mavutil.mavlink
CORNERS = [(15.0, 0.0), (15.0, 15.0), (0.0, 15.0)]


def upload_wpl(c, loader):
    """MAVProxy's upload: MISSION_COUNT, then each requested item as MISSION_ITEM_INT."""
    c.mav.mission_count_send(c.target_system, 1, loader.count(), 0)
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        m = c.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True,
                         timeout=0.5)
        if m is None:
            continue
        if m.get_type() == "MISSION_ACK":
            return m
        w = loader.wp(m.seq)
        c.mav.mission_item_int_send(c.target_system, 1, w.seq, w.frame, w.command, w.current,
                                    w.autocontinue, w.param1, w.param2, w.param3, w.param4,
                                    int(round(w.x * 1e7)), int(round(w.y * 1e7)), w.z, 0)
    return None


def test_wpl_home_at_item_0_uploaded_and_flown(tmp_path):
    rows, _ = home_first_rows()
    path = tmp_path / "square.waypoints"
    path.write_text(wpl_text(rows))
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 6
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--speed", "3", "--home", ",".join(map(str, HOME)))
    try:
        c = connect_udp(rp.port(0))
        assert wait_vehicle_heartbeat(c) is not None, rp.stderr
        ack = upload_wpl(c, loader)
        assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED, rp.stderr
        assert command(c, 176, 1, 4).result == mavlink.MAV_RESULT_ACCEPTED          # GUIDED
        assert recv(c, "SYS_STATUS", cond=lambda m: m.onboard_control_sensors_health
                    & mavlink.MAV_SYS_STATUS_PREARM_CHECK) is not None
        assert command(c, 400, 1).result == mavlink.MAV_RESULT_ACCEPTED
        assert command(c, 22, 0, 0, 0, 0, 0, 0, 4.0).result == mavlink.MAV_RESULT_ACCEPTED
        assert recv(c, "GLOBAL_POSITION_INT", 30, lambda m: m.relative_alt > 3500) is not None
        assert command(c, 176, 1, 3).result == mavlink.MAV_RESULT_ACCEPTED          # AUTO
        reached, pos, disarmed = [], None, False
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and not disarmed:
            m = c.recv_match(type=["MISSION_ITEM_REACHED", "LOCAL_POSITION_NED", "HEARTBEAT"],
                             blocking=True, timeout=0.5)
            if m is None or m.get_srcSystem() != 1:
                continue
            if m.get_type() == "LOCAL_POSITION_NED":
                pos = (m.x, m.y, m.z)
            elif m.get_type() == "MISSION_ITEM_REACHED":
                reached.append((m.seq, pos))
            elif not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and reached:
                disarmed = True
        assert [s for s, _ in reached] == [1, 2, 3, 4, 5], (reached, rp.stderr)
        # radius 1.5 m; the last fix is up to 0.1 s of vehicle time old, at 5 m/s
        for (seq, p), (n, e) in zip(reached[1:4], CORNERS):
            assert math.hypot(p[0] - n, p[1] - e) < 1.5 + 0.6 and abs(-p[2] - 8.0) < 1.0, (seq, p)
        assert disarmed and pos is not None and math.hypot(pos[0], pos[1]) < 1.0
    finally:
        rp.stop()


def test_run_mission_option_then_download(tmp_path):
    rows, _ = home_first_rows()
    path = tmp_path / "square.waypoints"
    path.write_text(wpl_text(rows))
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--mission", str(path))
    try:
        assert "6 mission items" in rp.stderr, rp.stderr
        c = connect_udp(rp.port(0))
        assert wait_vehicle_heartbeat(c) is not None, rp.stderr
        c.mav.mission_request_list_send(c.target_system, 1, 0)
        count = recv(c, "MISSION_COUNT")
        assert count is not None and count.count == 6
        got = []
        for seq in range(6):
            c.mav.mission_request_int_send(c.target_system, 1, seq, 0)
            got.append(recv(c, "MISSION_ITEM_INT", cond=lambda m, s=seq: m.seq == s))
        assert [m.command for m in got] == [16, 22, 16, 16, 16, 20]
        assert got[0].frame == 0 and got[2].x == round(rows[2][8] * 1e7)
        cur = recv(c, "MISSION_CURRENT")
        # item 0 is home; nothing loaded before AUTO starts: seq 0 (AP_Mission.h get_current_nav_index)
        assert cur.seq == 0 and cur.total == 6
    finally:
        rp.stop()
