"""The run loop against a fake endpoint, with pymavlink clients on loopback (and, for its
pacing, on fake wall time)."""
from __future__ import annotations

import socket
import threading
import time

import pytest
from pymavlink import mavutil

from mavquad.host.clock import RealTimeClock
from mavquad.host.runtime import RunLoop
from mavquad.io.tlog import TlogWriter
from mavquad.transports import open_link
from pymavlink.dialects.v20 import all as mavlink


# A stand-in for firmware_sim.mavlink.endpoint.MavlinkEndpoint (the same seam, tiny logic):
# HEARTBEAT at 1 Hz and SYS_STATUS at 2 Hz (vehicle time) to every peer, COMMAND_ACK to the
# sender of each COMMAND_LONG.

class FakeVehicle:
    def __init__(self, tick_us: int = 1000):
        self.t_us = 0
        self.tick_us = tick_us

    def step(self) -> None:
        self.t_us += self.tick_us


class FakeEndpoint:
    def __init__(self):
        self.errors = 0
        self.handled = []            # (type, peer, t_us)
        self.gone = []
        self._out = []
        self._next_hb = 0
        self._next_status = 0

    def handle(self, msg, peer, now_us: int) -> None:
        self.handled.append((msg.get_type(), peer, now_us))
        if msg.get_type() == "COMMAND_LONG":
            self._out.append((mavlink.MAVLink_command_ack_message(
                msg.command, 0, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()), peer))
        if msg.get_type() == "PING":
            raise RuntimeError("endpoint bug on PING")      # must not stop the loop

    def poll(self, now_us: int):
        out, self._out = self._out, []
        if now_us >= self._next_hb:
            self._next_hb += 1_000_000
            out.append((mavlink.MAVLink_heartbeat_message(2, 3, 81, 0, 3, 3), None))
        if now_us >= self._next_status:
            self._next_status += 500_000
            out.append((mavlink.MAVLink_sys_status_message(
                0, 0, 0, 0, 12000, -1, -1, 0, self.errors, 0, 0, 0, 0), None))
        return out

    def count_comm_error(self, n: int = 1, peer=None) -> None:
        self.errors += n

    def peer_gone(self, peer) -> None:
        self.gone.append(peer)


class Running:
    """A RunLoop in a thread; stop() ends it and returns the stats."""

    def __init__(self, urls, speed=1.0, tlog=None):
        self.links = [open_link(u, 1, i) for i, u in enumerate(urls)]
        self.vehicle = FakeVehicle()
        self.endpoint = FakeEndpoint()
        self.loop = RunLoop(self.vehicle, self.endpoint, self.links, tick_us=1000,
                            speed=speed, tlog=tlog)
        self.stats = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        self.stats = self.loop.run()

    def port(self, i):
        return int(self.links[i].describe().rsplit(":", 1)[1])

    def stop(self):
        self.loop.stop_requested = True
        self._thread.join(5)
        self.loop.close()
        return self.stats


def _free_udp_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.mark.blackbox
def test_udpin_clients_get_heartbeats_and_their_own_acks():
    run = Running(["udpin:127.0.0.1:0"], speed=4.0)
    try:
        port = run.port(0)
        a = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255)
        b = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=254)
        for c in (a, b):
            c.mav.heartbeat_send(6, 8, 0, 0, 0)
        for c in (a, b):
            assert c.wait_heartbeat(timeout=3) is not None
        a.mav.command_long_send(1, 1, 512, 0, 0, 0, 0, 0, 0, 0, 0)
        ack = a.recv_match(type="COMMAND_ACK", blocking=True, timeout=2)
        assert ack is not None and ack.command == 512 and ack.target_system == 255
        assert b.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5) is None
    finally:
        stats = run.stop()
    assert stats.ticks > 0 and stats.msgs_in >= 3


@pytest.mark.blackbox
def test_garbage_is_counted_and_the_loop_survives():
    run = Running(["udpin:127.0.0.1:0"], speed=4.0)
    try:
        port = run.port(0)
        junk = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for data in (b"\x00" * 10, b"\xfd\x09\x00", b"\xfe" + bytes(range(40)), b"hello"):
            junk.sendto(data, ("127.0.0.1", port))
        c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255)
        c.mav.ping_send(0, 0, 0, 0)            # the fake endpoint raises on PING
        c.mav.heartbeat_send(6, 8, 0, 0, 0)
        deadline = time.monotonic() + 3
        seen = 0
        while time.monotonic() < deadline:
            m = c.recv_match(type="SYS_STATUS", blocking=True, timeout=1)
            if m is not None and m.errors_comm >= 4:
                seen = m.errors_comm
                break
        assert seen >= 4
        # the junk sender never became a peer; the PING bug was reported and survived
        assert [p[1] for p in run.links[0].peers()] == [c.port.getsockname()[1]]
    finally:
        stats = run.stop()
    assert stats.handler_errors >= 1 and stats.comm_errors >= 4


@pytest.mark.blackbox
def test_udpout_station_and_tlog(tmp_path):
    station_port = _free_udp_port()
    station = mavutil.mavlink_connection(f"udpin:127.0.0.1:{station_port}", source_system=255)
    log = TlogWriter(tmp_path / "x.tlog")
    run = Running([f"udpout:127.0.0.1:{station_port}", "tcpin:127.0.0.1:0"], speed=10.0, tlog=log)
    try:
        assert station.wait_heartbeat(timeout=3) is not None
        station.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = station.recv_match(type="COMMAND_ACK", blocking=True, timeout=2)
        assert ack is not None and ack.command == 400
        tcp = mavutil.mavlink_connection(f"tcp:127.0.0.1:{run.port(1)}", source_system=250)
        assert tcp.wait_heartbeat(timeout=3) is not None
        tcp.mav.command_long_send(1, 1, 401, 0, 0, 0, 0, 0, 0, 0, 0)
        ack = tcp.recv_match(type="COMMAND_ACK", blocking=True, timeout=2)
        assert ack is not None and ack.command == 401
        tcp.close()
        deadline = time.monotonic() + 2
        while not run.endpoint.gone and time.monotonic() < deadline:
            time.sleep(0.05)
        assert run.endpoint.gone and run.endpoint.gone[0][0] == 1
    finally:
        run.stop()
        log.close()
    mlog = mavutil.mavlink_connection(str(tmp_path / "x.tlog"))
    types = []
    while (m := mlog.recv_match()) is not None:
        types.append((m.get_type(), m.get_srcSystem()))
    assert ("HEARTBEAT", 1) in types and ("COMMAND_LONG", 255) in types
    assert ("COMMAND_ACK", 1) in types and ("COMMAND_LONG", 250) in types


class FakeWall:
    """Wall time for the loop's clock that passes only while the loop waits: select()
    returns nothing ready after advancing it by the whole timeout."""

    def __init__(self):
        self.ns = 0

    def monotonic_ns(self) -> int:
        return self.ns

    def sleep(self, s: float) -> None:
        self.ns += round(s * 1e9)

    def select(self, rlist, wlist, xlist, timeout):
        self.ns += round(timeout * 1e9)
        return [], [], []


def test_speed_paces_vehicle_time():
    wall = FakeWall()
    vehicle = FakeVehicle()
    clock = RealTimeClock(20.0, vehicle.t_us, period_us=vehicle.tick_us, sleep=wall.sleep,
                          monotonic_ns=wall.monotonic_ns)
    loop = RunLoop(vehicle, FakeEndpoint(), [], tick_us=vehicle.tick_us, clock=clock,
                   select_fn=wall.select)
    stats = loop.run(should_stop=lambda: wall.ns >= 500_000_000)
    # 0.5 s of wall time at 20x is 10 s of vehicle time: faster than real time and not
    # unbounded, and on fake wall time exactly so, less the tick not yet due at the stop
    assert stats.wall_s == pytest.approx(0.5, abs=1e-9)
    assert 2.0 < stats.vehicle_s < 20.0
    assert 10.0 - 0.001 - 1e-9 <= stats.vehicle_s <= 10.0
    assert stats.slips == 0
