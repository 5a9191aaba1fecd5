"""Black-box: ArduCopter's FOLLOW (mode 23) on `mavquad run`, with a pymavlink script as the
lead vehicle (system 2) streaming GLOBAL_POSITION_INT and another as the ground station.
Wall-clock timeouts are generous guards, never figures under test."""
from __future__ import annotations

import time

import pytest
from pymavlink import mavutil

from firmware_sim import frames
from mavquad.host.run_process import RunProcess
from mavquad.host.session import DEFAULT_HOME
from support.pymavlink_client import command, connect_udp, guided_takeoff, recv, wait_vehicle_heartbeat

pytestmark = pytest.mark.blackbox
mavlink = mavutil.mavlink


def _set(c, name, value):
    c.mav.param_set_send(1, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
    assert recv(c, "PARAM_VALUE", cond=lambda m: m.param_id == name and m.param_value == value), name


def test_follow_a_pymavlink_lead():
    with RunProcess("--link", "udpin:127.0.0.1:0", "--speed", "4") as rp:
        gcs = connect_udp(rp.port(0))
        assert wait_vehicle_heartbeat(gcs) is not None, rp.stderr
        lead = mavutil.mavlink_connection(f"udpout:127.0.0.1:{rp.port(0)}", source_system=2,
                                          source_component=1, dialect="all")
        lat, lon, _ = frames.global_from_ned(15.0, 0.0, 0.0, *DEFAULT_HOME)

        def report():                   # a lead parked 15 m north of home, on the ground
            lead.mav.global_position_int_send(0, round(lat * 1e7), round(lon * 1e7),
                                              round(DEFAULT_HOME[2] * 1000), 0, 0, 0, 0, 0)

        for name, value in (("FOLL_ENABLE", 1), ("FOLL_OFS_X", -5.0), ("FOLL_OFS_Z", -5.0)):
            _set(gcs, name, value)
        ack = guided_takeoff(gcs, 5.0)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
        assert recv(gcs, "GLOBAL_POSITION_INT", 30, lambda m: m.relative_alt > 4700) is not None
        report()
        ack = command(gcs, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 23)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
        at = None
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and at is None:
            report()
            lp = recv(gcs, "LOCAL_POSITION_NED", 0.2)
            if lp is not None and abs(lp.x - 10.0) < 0.5 and abs(lp.y) < 0.5 and abs(lp.z + 5.0) < 0.5:
                at = lp
        assert at is not None, "did not reach 5 m south of and 5 m above the lead"
        hb = recv(gcs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1)
        assert hb.custom_mode == 23 and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
