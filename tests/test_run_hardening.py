"""Black-box: `mavquad run` against a flood and against clients that hold resources
(issue 13, "A flood stops the clock" and "Resources without bounds").  Assertions count
messages and vehicle seconds (HEARTBEATs, one per vehicle second), never wall time; the
waits below are only deadlines for something to happen.  The figures (vehicle speed, worst
heartbeat gap, inputs per second) come from tools/flood.py."""
from __future__ import annotations

import math
import select
import socket
import time

import pytest
from pymavlink import mavutil

from firmware_sim.mavlink.outbox import REFUSAL_BURST, REFUSAL_TEXTS_PER_S
from mavquad.host.run_process import RunProcess

pytestmark = pytest.mark.blackbox
mavlink = mavutil.mavlink


def _station(port: int, sysid: int):
    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid, dialect="all")
    c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert c.wait_heartbeat(timeout=15) is not None
    return c


def _count(sock, counts: dict) -> None:
    """Count by type what arrived on `sock` (each datagram parsed on its own)."""
    while True:
        try:
            data = sock.recv(65535)
        except (BlockingIOError, InterruptedError):
            return
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        for m in parser.parse_buffer(data) or ():
            counts[m.get_type()] = counts.get(m.get_type(), 0) + 1


def test_a_do_set_home_nan_flood_gives_a_bystander_few_texts():
    with RunProcess("--link", "udpin:127.0.0.1:0", "--quiet") as rp:
        port = rp.port(0)
        bystander = _station(port, 255)
        flooder = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=66, dialect="all")
        flooder.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        counts: dict = {}
        acks: dict = {}
        sent = 0
        deadline = time.monotonic() + 60
        # 20,000 refused commands; the bystander counts what it gets meanwhile
        while sent < 20_000 and time.monotonic() < deadline:
            for _ in range(200):
                flooder.mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_HOME, 0,
                                              0, 0, 0, 0, math.nan, math.nan, math.nan)
            sent += 200
            _count(bystander.port, counts)
            _count(flooder.port, acks)
        end = time.monotonic() + 3
        while time.monotonic() < end:
            select.select([bystander.port], [], [], 0.1)
            _count(bystander.port, counts)
            _count(flooder.port, acks)
    vehicle_s = counts.get("HEARTBEAT", 0)        # one per vehicle second
    assert sent == 20_000 and vehicle_s >= 2
    assert acks.get("COMMAND_ACK", 0) >= 1000     # the flooder was answered (UDP may drop some)
    assert counts.get("STATUSTEXT", 0) <= REFUSAL_BURST + REFUSAL_TEXTS_PER_S * (vehicle_s + 1)


def test_idle_tcp_connections_do_not_lock_clients_out():
    with RunProcess("--link", "tcpin:127.0.0.1:0", "--tcp-idle-timeout", "2", "--quiet") as rp:
        port = rp.port(0)
        idle = [socket.create_connection(("127.0.0.1", port)) for _ in range(16)]
        try:
            served = None
            deadline = time.monotonic() + 30
            while served is None and time.monotonic() < deadline:
                c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255,
                                               dialect="all", autoreconnect=False)
                c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                try:
                    served = c.wait_heartbeat(timeout=1)
                except OSError:
                    served = None
                if served is None:
                    c.close()
                    time.sleep(0.5)
            assert served is not None
            # a client that speaks keeps its place past the idle timeout: 5 vehicle seconds
            beats = 0
            while beats < 5 and time.monotonic() < deadline + 30:
                c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                if c.recv_match(type="HEARTBEAT", blocking=True, timeout=1) is not None:
                    beats += 1
            assert beats == 5
            c.close()
        finally:
            for s in idle:
                s.close()
        log = rp.stderr
    assert "(--tcp-max-clients): refused" in log
    assert "no MAVLink message for 2 s (--tcp-idle-timeout)" in log


def test_a_thousand_udp_peers_get_telemetry_only_up_to_the_limit():
    with RunProcess("--link", "udpin:127.0.0.1:0", "--quiet") as rp:
        port = rp.port(0)
        probe = _station(port, 250)
        mav = mavlink.MAVLink(None, srcSystem=200, srcComponent=190)
        hb = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                               0, 0, 0, 3).pack(mav)
        socks = []
        try:
            for _ in range(1000):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                s.bind(("127.0.0.1", 0))
                s.setblocking(False)
                s.sendto(hb, ("127.0.0.1", port))
                socks.append(s)
            # 3 vehicle seconds, as the probe station sees them
            beats = 0
            deadline = time.monotonic() + 30
            while beats < 3 and time.monotonic() < deadline:
                probe.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                if probe.recv_match(type="HEARTBEAT", blocking=True, timeout=1) is not None:
                    beats += 1
            fed = 0
            for s in socks:
                got: dict = {}
                _count(s, got)
                fed += got.get("HEARTBEAT", 0) > 0
        finally:
            for s in socks:
                s.close()
        log = rp.stderr
    assert beats == 3
    assert 1 <= fed <= 15                  # 16 peers at most, the probe station is one
    assert "UDP peers (--udp-max-peers)" in log
