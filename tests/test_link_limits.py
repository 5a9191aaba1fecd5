"""The links' bounds on loopback sockets, in process (transports/limits.py): UDP peers
capped with the idlest evicted, TCP clients capped and idle ones closed, datagrams the
kernel dropped counted (SO_RXQ_OVFL)."""
from __future__ import annotations

import socket
import sys
import time

import pytest
from pymavlink.dialects.v20 import all as mavlink

from mavquad.transports import LinkLimits, open_link

pytestmark = pytest.mark.blackbox


def _heartbeat(sysid: int = 255) -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=190)
    return mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mav)


def _read_all(link) -> list:
    out = []
    for _ in range(200):
        got = [r for fd in link.fds() for r in link.read(fd)]
        if not got:
            break
        out += got
    return out


def _senders(n: int):
    socks = []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    return socks


def test_udp_peers_past_the_limit_are_refused_while_the_others_speak():
    link = open_link("udpin:127.0.0.1:0", 1, 0, LinkLimits(udp_max_peers=4, udp_evict_idle_s=3600))
    port = link.sock.getsockname()[1]
    socks = _senders(10)
    try:
        for s in socks:
            s.sendto(_heartbeat(), ("127.0.0.1", port))
        recs = _read_all(link)
        assert len(link.peers()) == 4 and link.peers_refused == 6
        assert sum(1 for r in recs if r.msgs) == 4           # refused senders' messages dropped
        assert any("(--udp-max-peers)" in n for n in link.notes)
    finally:
        for s in socks:
            s.close()
        link.close()


def test_a_new_udp_peer_takes_the_place_of_the_idlest():
    link = open_link("udpin:127.0.0.1:0", 1, 0, LinkLimits(udp_max_peers=4, udp_evict_idle_s=0.0))
    port = link.sock.getsockname()[1]
    socks = _senders(10)
    try:
        for s in socks:
            s.sendto(_heartbeat(), ("127.0.0.1", port))
            _read_all(link)
        kept = {p[1] for p in link.peers()}
        assert kept == {s.getsockname()[1] for s in socks[-4:]}   # the last four
        assert link.peers_evicted == 6 and len(link.gone) == 6     # each gone told to the loop
    finally:
        for s in socks:
            s.close()
        link.close()


def test_tcp_clients_past_the_limit_are_closed_and_idle_ones_too():
    link = open_link("tcpin:127.0.0.1:0", 1, 0, LinkLimits(tcp_max_clients=2, tcp_idle_timeout_s=0.2))
    port = link.server.getsockname()[1]
    clients = [socket.create_connection(("127.0.0.1", port)) for _ in range(3)]
    try:
        time.sleep(0.05)
        link.read(link.server)
        assert len(link.peers()) == 2 and link.clients_refused == 1
        clients[0].sendall(_heartbeat())             # this one speaks MAVLink
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and len(link.peers()) > 1:
            for fd in link.fds()[1:]:
                link.read(fd)
            link.housekeeping()
            clients[0].sendall(_heartbeat())
            time.sleep(0.05)
        assert len(link.peers()) == 1 and link.clients_idle_closed == 1
        assert any("(--tcp-idle-timeout)" in n for n in link.notes)
        assert any("(--tcp-max-clients)" in n for n in link.notes)
    finally:
        for c in clients:
            c.close()
        link.close()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SO_RXQ_OVFL is Linux's")
def test_datagrams_the_kernel_dropped_are_counted():
    link = open_link("udpin:127.0.0.1:0", 1, 0)
    link.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)     # a small buffer
    port = link.sock.getsockname()[1]
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        hb = _heartbeat()
        for _ in range(2000):                        # far more than 4 KiB holds
            s.sendto(hb, ("127.0.0.1", port))
        got = sum(len(r.msgs) for r in _read_all(link))
        s.sendto(hb, ("127.0.0.1", port))            # the count comes with a datagram
        got += sum(len(r.msgs) for r in _read_all(link))
        assert got < 2001 and link.kernel_drops > 0
        assert got + link.kernel_drops == 2001
    finally:
        s.close()
        link.close()
