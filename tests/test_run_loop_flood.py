"""The run loop under a flood, on fake wall time: input that never stops arriving, each
message costing wall time to read and to handle, must leave the vehicle its clock (at least
0.9 of real time at 1x) and its heartbeat (no gap over 1.5 s), and take no more than its
budget of the loop's time (mavquad/host/input_budget.py).  The real thing, at a socket, is
tools/flood.py; here time is fake, so the figures are exact and the test cannot be flaky.
"""
from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import all as mavlink

from mavquad.host.clock import RealTimeClock
from mavquad.host.input_budget import INPUT_SHARE
from mavquad.host.runtime import RunLoop
from mavquad.transports.base import Link, Received
from mavquad.transports.url import LinkSpec


class FakeWall:
    """Wall time that passes when the loop waits (select's timeout) and when work is done
    (`spend`), never otherwise."""

    def __init__(self):
        self.ns = 0

    def monotonic_ns(self) -> int:
        return self.ns

    def spend(self, ns: int) -> None:
        self.ns += ns

    def sleep(self, s: float) -> None:
        self.ns += round(s * 1e9)

    def select(self, rlist, wlist, xlist, timeout):
        if rlist:                             # a flood: something is always there
            return list(rlist), [], []
        self.ns += round(timeout * 1e9)
        return [], [], []


class FloodLink(Link):
    """A udpin-like link whose socket always holds another datagram, each costing
    `read_ns` of wall time to read and decode, `per_datagram` messages in each."""

    def __init__(self, wall: FakeWall, read_ns: int, per_datagram: int = 1, link_id: int = 0):
        super().__init__(LinkSpec(kind="udpin", host="fake", port=1), 1, link_id)
        self.wall, self.read_ns, self.per_datagram = wall, read_ns, per_datagram
        self.datagrams = 0
        self._msg = mavlink.MAVLink_command_long_message(1, 1, 179, 0, 0, 0, 0, 0, float("nan"), 0, 0)
        self._msg._header = mavlink.MAVLink_header(76, srcSystem=66, srcComponent=1)
        self._add_peer("flooder")
        self._add_peer("bystander")

    def fds(self):
        return [self]

    def fileno(self):
        return 99

    def read(self, fd):
        for _ in range(64):
            self.wall.spend(self.read_ns)
            self.datagrams += 1
            yield Received("flooder", [self._msg] * self.per_datagram, 0)

    def _write(self, key, data):
        self.wall.spend(2_000)                # a sendto

    def close(self):
        pass


class CostlyVehicle:
    def __init__(self, wall: FakeWall, step_ns: int):
        self.t_us, self.wall, self.step_ns = 0, wall, step_ns

    def step(self) -> None:
        self.wall.spend(self.step_ns)
        self.t_us += 1000


class FloodedEndpoint:
    """Handles each message in `handle_ns`; a HEARTBEAT every vehicle second, and notes
    the fake wall time it went out."""

    def __init__(self, wall: FakeWall, handle_ns: int):
        self.wall, self.handle_ns = wall, handle_ns
        self.handled = 0
        self.heartbeats_wall_ns: list[int] = []
        self._next_hb_us = 0

    def handle(self, msg, peer, now_us):
        self.wall.spend(self.handle_ns)
        self.handled += 1

    def poll(self, now_us):
        if now_us >= self._next_hb_us:
            self._next_hb_us += 1_000_000
            self.heartbeats_wall_ns.append(self.wall.ns)
            return [(mavlink.MAVLink_heartbeat_message(2, 3, 81, 0, 3, 3), None)]
        return []

    def count_comm_error(self, n=1, peer=None):
        pass

    def peer_gone(self, peer):
        pass


def _flood(read_ns: int, handle_ns: int, per_datagram: int = 1, wall_s: float = 10.0, speed=1.0):
    wall = FakeWall()
    vehicle = CostlyVehicle(wall, step_ns=20_000)
    endpoint = FloodedEndpoint(wall, handle_ns)
    link = FloodLink(wall, read_ns, per_datagram)
    clock = RealTimeClock(speed, 0, period_us=1000, sleep=wall.sleep, monotonic_ns=wall.monotonic_ns)
    loop = RunLoop(vehicle, endpoint, [link], tick_us=1000, clock=clock, select_fn=wall.select,
                   log=lambda text: None)
    stats = loop.run(should_stop=lambda: wall.ns >= wall_s * 1e9)
    gaps = [b - a for a, b in zip(endpoint.heartbeats_wall_ns, endpoint.heartbeats_wall_ns[1:])]
    return stats, endpoint, link, max(gaps) * 1e-9


@pytest.mark.parametrize("read_ns, handle_ns, per_datagram", [
    (10_000, 90_000, 1),        # DO_SET_HOME NaN: parse + refusal + ACK, one per datagram
    (40_000, 0, 1),             # mutated frames: read, parsed, refused by CRC (issue 13: ~40 us)
    (20_000_000, 50_000, 300),  # jumbo datagrams: 20 ms to parse, 300 commands in each
])
def test_a_flood_leaves_the_vehicle_its_clock_and_heartbeat(read_ns, handle_ns, per_datagram):
    stats, endpoint, link, worst_gap_s = _flood(read_ns, handle_ns, per_datagram)
    assert stats.vehicle_s >= 0.9 * stats.wall_s
    assert worst_gap_s <= 1.5
    assert stats.slips == 0
    # input was served (not starved) and kept to its share of the loop's time, about
    assert endpoint.handled > 0 or handle_ns == 0
    assert link.datagrams * per_datagram > 10_000
    assert stats.input_s <= (INPUT_SHARE + 0.1) * stats.wall_s



class PoliteLink(FloodLink):
    """A second link whose client sends one command every `period_ns` of wall time (a
    ground station beside the flooder, on its own socket)."""

    def __init__(self, wall: FakeWall, period_ns: int, link_id: int):
        super().__init__(wall, read_ns=10_000, link_id=link_id)
        self.period_ns, self.sent, self._next_ns = period_ns, 0, 0

    def fileno(self):
        return 100 + self.link_id

    def read(self, fd):
        while self.wall.ns >= self._next_ns:      # what the kernel holds for us by now
            self._next_ns += self.period_ns
            self.sent += 1
            self.wall.spend(self.read_ns)
            yield Received("polite", [self._msg], 0)


class PeerCountingEndpoint(FloodedEndpoint):
    def __init__(self, wall, handle_ns):
        super().__init__(wall, handle_ns)
        self.by_peer: dict = {}

    def handle(self, msg, peer, now_us):
        super().handle(msg, peer, now_us)
        self.by_peer[peer[1]] = self.by_peer.get(peer[1], 0) + 1


@pytest.mark.parametrize("flood_first", [True, False])
def test_a_flood_on_one_link_does_not_starve_another(flood_first):
    """Each wake reads the ready links in turn from where the last one stopped: a flood on
    one socket that uses the whole input budget every time must not keep the loop from
    ever reading the other socket (its client would hear nothing, its kernel buffer fill)."""
    wall = FakeWall()
    vehicle = CostlyVehicle(wall, step_ns=20_000)
    endpoint = PeerCountingEndpoint(wall, handle_ns=90_000)
    flood = FloodLink(wall, 10_000, link_id=0 if flood_first else 1)
    polite = PoliteLink(wall, period_ns=100_000_000, link_id=1 if flood_first else 0)
    links = [flood, polite] if flood_first else [polite, flood]
    clock = RealTimeClock(1.0, 0, period_us=1000, sleep=wall.sleep, monotonic_ns=wall.monotonic_ns)
    loop = RunLoop(vehicle, endpoint, links, tick_us=1000, clock=clock, select_fn=wall.select,
                   log=lambda text: None)
    stats = loop.run(should_stop=lambda: wall.ns >= 10e9)
    assert stats.vehicle_s >= 0.9 * stats.wall_s
    assert endpoint.by_peer.get("flooder", 0) > 1_000          # the flood was served too
    # every polite command was handled (the last may still be in flight)
    assert endpoint.by_peer.get("polite", 0) >= polite.sent - 1 >= 99
