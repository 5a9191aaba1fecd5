"""Synchronous pymavlink client helpers for a `mavquad run` child process: connect to a
udpin link, wait for the vehicle's heartbeat, receive a message, send a command and get its
ACK.  Shared by test_run_pymavlink and test_mission_pymavlink (and any other black-box
test that needs no background reader; for that, see support.observer).  Timeouts are
generous wall-clock guards, never figures under test."""
from __future__ import annotations

import time

from pymavlink import mavutil

mavlink = mavutil.mavlink
WAIT_S = 15.0


def connect_udp(port: int, source_system: int = 255):
    """A pymavlink client of a udpin link: it speaks first, as pymavlink scripts do."""
    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=source_system,
                                   source_component=190, dialect="all")
    c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    return c


def wait_vehicle_heartbeat(c, timeout=WAIT_S):
    """The vehicle's heartbeat (sysid != our own), re-announcing ourselves meanwhile."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if m is not None and m.get_srcComponent() == 1:
            c.target_system, c.target_component = m.get_srcSystem(), 1
            return m
        c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    return None


def recv(c, mtype, timeout=WAIT_S, cond=lambda m: True):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type=mtype, blocking=True, timeout=min(0.5, deadline - time.monotonic()))
        if m is not None and cond(m):
            return m
    return None


def command(c, cmd, *params, timeout=WAIT_S):
    p = list(params) + [0.0] * (7 - len(params))
    c.mav.command_long_send(c.target_system, 1, cmd, 0, *p)
    return recv(c, "COMMAND_ACK", timeout, lambda m: m.command == cmd)


def guided_takeoff(c, alt_m: float = 5.0):
    """ArduCopter's way up: GUIDED (4), arm (retried while pre-arm checks settle), NAV_TAKEOFF
    to alt_m; returns the take-off's COMMAND_ACK (the caller asserts on it)."""
    c.mav.set_mode_send(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)       # GUIDED
    assert recv(c, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == 4)
    deadline = time.monotonic() + WAIT_S
    ack = None
    while time.monotonic() < deadline:            # pre-arm checks may need a moment
        ack = command(c, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        if ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED:
            break
        time.sleep(0.2)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    return command(c, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m)
