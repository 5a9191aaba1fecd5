"""Transports, connection strings and the telemetry log, without a vehicle."""
from __future__ import annotations

import os
import select
import socket
import time

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import all as mavlink

from mavquad.io.tlog import TlogWriter, tlog_path
from mavquad.transports import LinkError, LinkURLError, open_link, parse_link_url
from mavquad.transports.channel import Channel, signing_timestamp_now
from mavquad.transports.stream import StreamWriter


# --- connection strings -------------------------------------------------------------------
@pytest.mark.parametrize("url, kind, host, port", [
    ("udpout:127.0.0.1:14550", "udpout", "127.0.0.1", 14550),
    ("udpin:0.0.0.0:14540", "udpin", "0.0.0.0", 14540),
    ("udp:127.0.0.1:5000", "udpin", "127.0.0.1", 5000),
    ("tcpin:localhost:5760", "tcpin", "localhost", 5760),
    ("udpin://127.0.0.1:14540", "udpin", "127.0.0.1", 14540),
    ("UDPOUT:127.0.0.1:1", "udpout", "127.0.0.1", 1),
    ("udpin::14550", "udpin", "127.0.0.1", 14550),      # empty host stays on loopback
])
def test_network_urls(url, kind, host, port):
    spec = parse_link_url(url)
    assert (spec.kind, spec.host, spec.port) == (kind, host, port)


@pytest.mark.parametrize("url, device, baud", [
    ("/dev/ttyUSB0,57600", "/dev/ttyUSB0", 57600),
    ("/dev/ttyACM0", "/dev/ttyACM0", 57600),
    ("serial:/dev/ttyUSB0:115200", "/dev/ttyUSB0", 115200),
    ("serial:///dev/ttyS1:921600", "/dev/ttyS1", 921600),
])
def test_serial_urls(url, device, baud):
    spec = parse_link_url(url)
    assert (spec.kind, spec.device, spec.baud) == ("serial", device, baud)


@pytest.mark.parametrize("url", [
    "", "udpout", "udpout:127.0.0.1", "udpout:127.0.0.1:abc", "udpout:127.0.0.1:70000",
    "bogus:1.2.3.4:5", "udpin:1.2.3.4:5:6", "/dev/ttyUSB0,fast", "serial:", "udpout:127.0.0.1:0",
    "udpin:[::1]:14550", "udpin:ho st:1", "tcp:127.0.0.1:5760",
])
def test_bad_urls_one_line(url):
    with pytest.raises(LinkURLError) as e:
        parse_link_url(url)
    assert "\n" not in str(e.value) and str(e.value)


# --- channel --------------------------------------------------------------------------------
def _heartbeat():
    return mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)


def _packet(msg=None, sysid=255, compid=190, mav1=False, seq=0):
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.seq = seq
    return bytes((msg or _heartbeat()).pack(mav, force_mavlink1=mav1))


def test_channel_decodes_v2_and_v1():
    ch = Channel(1, stream=False)
    msgs, errors = ch.decode(_packet())
    assert [m.get_type() for m in msgs] == ["HEARTBEAT"] and errors == 0
    msgs, errors = ch.decode(_packet(mav1=True))
    assert [m.get_type() for m in msgs] == ["HEARTBEAT"] and errors == 0


def test_channel_counts_bad_input():
    ch = Channel(1, stream=False)
    good = _packet()
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    unknown = bytearray(good)
    unknown[7:10] = bytes([0xEE, 0xEE, 0x00])        # msgid 61166: not in any dialect
    for data in (b"\x00garbage\xff", bytes(bad_crc), good[:-3], bytes(unknown), b"\xfd"):
        msgs, errors = ch.decode(data)
        assert msgs == [] and errors >= 1, data
    # a truncated datagram does not swallow the next one
    msgs, errors = ch.decode(good)
    assert len(msgs) == 1 and errors == 0


def test_channel_stream_reassembles_split_packets():
    ch = Channel(1, stream=True)
    data = _packet() + _packet(seq=1)
    got = []
    for i in range(len(data)):
        msgs, errors = ch.decode(data[i:i + 1])
        assert errors == 0
        got += msgs
    assert [m.get_seq() for m in got] == [0, 1]


def test_channel_sequence_and_ids():
    ch = Channel(7, stream=False)
    rx = mavlink.MAVLink(None)
    seqs = []
    for _ in range(300):
        m = rx.parse_char(ch.encode(_heartbeat()))
        assert (m.get_srcSystem(), m.get_srcComponent()) == (7, 1)
        seqs.append(m.get_seq())
    assert seqs[:3] == [0, 1, 2] and seqs[256] == 0


def test_channel_signing():
    key = bytes(range(32))
    vehicle = Channel(1, stream=False)
    vehicle.set_signing(key)
    # unsigned input is refused once a key is set, counted once by signing (not a bad packet)
    msgs, errors = vehicle.decode(_packet())
    assert msgs == [] and errors == 0 and vehicle.guard.refused == {"unsigned": 1}
    # signed input with the key passes; the vehicle's output is signed and verifies
    gcs = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    gcs.signing.secret_key = key
    gcs.signing.sign_outgoing = True
    gcs.signing.timestamp = signing_timestamp_now()
    msgs, errors = vehicle.decode(bytes(_heartbeat().pack(gcs)))
    assert len(msgs) == 1 and msgs[0].get_signed() and errors == 0
    m = gcs.parse_char(vehicle.encode(_heartbeat()))
    assert m is not None and m.get_signed()
    wrong = Channel(1, stream=False)
    wrong.set_signing(bytes(32))
    assert wrong.decode(bytes(_heartbeat().pack(gcs)))[0] == []


def test_stream_writer_keeps_packets_whole():
    sink = bytearray()
    budget = [5]

    def write_some(data):
        n = min(budget[0], len(data))
        sink.extend(data[:n])
        budget[0] -= n
        return n

    w = StreamWriter(write_some, cap=12)
    w.write(b"AAAAAAAA")           # 5 written, 3 pending
    w.write(b"BBBB")               # pending 7
    w.write(b"CCCCCCCC")           # would exceed the cap: dropped whole
    assert w.dropped == 8 and w.pending == 7
    budget[0] = 100
    w.flush()
    assert bytes(sink) == b"AAAAAAAABBBB"


# --- links ------------------------------------------------------------------------------------
def _recv_all(link, timeout=1.0):
    got = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        r, _, _ = select.select(link.fds(), [], [], 0.05)
        for fd in r:
            got += link.read(fd)
        if got:
            return got
    return got


@pytest.mark.blackbox
def test_udpout_sends_first_and_hears_the_station():
    station = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    station.bind(("127.0.0.1", 0))
    station.settimeout(1.0)
    link = open_link(f"udpout:127.0.0.1:{station.getsockname()[1]}")
    try:
        assert link.describe().startswith("udpout:127.0.0.1:")
        assert link.sock.getsockname()[0] == "127.0.0.1"       # loopback only
        assert link.send(_heartbeat()) is not None
        data, addr = station.recvfrom(1024)
        assert mavlink.MAVLink(None).parse_char(data).get_type() == "HEARTBEAT"
        station.sendto(_packet(), addr)
        got = _recv_all(link)
        assert got and got[0].msgs[0].get_type() == "HEARTBEAT"
    finally:
        link.close()
        station.close()


@pytest.mark.blackbox
def test_udpout_reads_only_its_station():
    """Another local socket cannot speak as the station (issue 13: one wrong-key packet
    from any socket claiming the station's ids locked the station out)."""
    station = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    station.bind(("127.0.0.1", 0))
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    other.bind(("127.0.0.1", 0))
    station.settimeout(1.0)
    link = open_link(f"udpout:127.0.0.1:{station.getsockname()[1]}")
    try:
        link.send(_heartbeat())
        _, addr = station.recvfrom(1024)
        other.sendto(_packet(), addr)
        station.sendto(_packet(), addr)
        got = []
        deadline = time.monotonic() + 2
        while len(got) < 1 and time.monotonic() < deadline:
            got += [m for rec in _recv_all(link) for m in rec.msgs]
        time.sleep(0.05)
        got += [m for rec in _recv_all(link) for m in rec.msgs]
        assert len(got) == 1 and link.foreign_datagrams == 1
    finally:
        link.close()
        station.close()
        other.close()


@pytest.mark.blackbox
def test_udpin_peers_only_from_valid_messages_and_fanout():
    link = open_link("udpin:127.0.0.1:0")
    port = int(link.describe().rsplit(":", 1)[1])
    a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for s in (a, b):
        s.bind(("127.0.0.1", 0))
        s.settimeout(1.0)
    try:
        a.sendto(b"\x01\x02garbage", ("127.0.0.1", port))
        got = _recv_all(link)
        assert got[0].errors >= 1 and link.peers() == []
        a.sendto(_packet(), ("127.0.0.1", port))
        b.sendto(_packet(mav1=True), ("127.0.0.1", port))
        deadline = time.monotonic() + 1
        while len(link.peers()) < 2 and time.monotonic() < deadline:
            _recv_all(link, 0.1)
        assert sorted(link.peers()) == sorted([a.getsockname(), b.getsockname()])
        link.send(_heartbeat())
        for s in (a, b):
            assert mavlink.MAVLink(None).parse_char(s.recvfrom(1024)[0]) is not None
        # a reply to one peer reaches only that peer
        link.send(_heartbeat(), a.getsockname())
        assert a.recvfrom(1024)
        b.settimeout(0.2)
        with pytest.raises(socket.timeout):
            b.recvfrom(1024)
        # a peer whose socket closed is dropped on the ICMP port-unreachable
        b_addr = b.getsockname()
        b.close()
        for _ in range(3):
            link.send(_heartbeat())
            time.sleep(0.05)
            _recv_all(link, 0.1)
        if os.uname().sysname == "Linux":
            assert b_addr not in link.peers() and b_addr in link.gone
        assert a.getsockname() in link.peers()
    finally:
        link.close()
        a.close()


@pytest.mark.blackbox
def test_udpin_port_in_use_is_a_one_line_error():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    try:
        with pytest.raises(LinkError, match="already in use"):
            open_link(f"udpin:127.0.0.1:{s.getsockname()[1]}")
    finally:
        s.close()


@pytest.mark.blackbox
def test_tcpin_clients_and_disconnect():
    link = open_link("tcpin:127.0.0.1:0")
    port = int(link.describe().rsplit(":", 1)[1])
    try:
        c1 = socket.create_connection(("127.0.0.1", port))
        c2 = socket.create_connection(("127.0.0.1", port))
        deadline = time.monotonic() + 1
        while len(link.peers()) < 2 and time.monotonic() < deadline:
            r, _, _ = select.select(link.fds(), [], [], 0.05)
            for fd in r:
                link.read(fd)
        assert len(link.peers()) == 2
        data = _packet()
        c1.sendall(data[:5])
        time.sleep(0.05)
        c1.sendall(data[5:] + b"junk")
        got = []
        deadline = time.monotonic() + 1
        while not any(g.msgs for g in got) and time.monotonic() < deadline:
            r, _, _ = select.select(link.fds(), [], [], 0.05)
            for fd in r:
                got += link.read(fd)
        assert [m.get_type() for g in got for m in g.msgs] == ["HEARTBEAT"]
        link.send(_heartbeat())
        link.flush()
        for c in (c1, c2):
            c.settimeout(1)
            assert mavlink.MAVLink(None).parse_char(c.recv(1024)) is not None
        c2.close()
        deadline = time.monotonic() + 1
        while len(link.peers()) > 1 and time.monotonic() < deadline:
            r, _, _ = select.select(link.fds(), [], [], 0.05)
            for fd in r:
                link.read(fd)
        assert len(link.peers()) == 1 and len(link.gone) == 1
        for _ in range(10):
            link.send(_heartbeat())          # sending to the survivors still works
        c1.close()
    finally:
        link.close()


@pytest.mark.blackbox
def test_tcpin_port_in_use():
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    try:
        with pytest.raises(LinkError, match="already in use"):
            open_link(f"tcpin:127.0.0.1:{s.getsockname()[1]}")
    finally:
        s.close()


def test_missing_serial_device_is_a_one_line_error(tmp_path):
    with pytest.raises(LinkError) as e:
        open_link(f"{tmp_path}/ttyNOPE,57600")
    assert "ttyNOPE" in str(e.value) and "\n" not in str(e.value)


def test_serial_over_pty():
    master, slave = os.openpty()
    link = open_link(f"serial:{os.ttyname(slave)}:115200")
    try:
        link.send(_heartbeat())
        link.flush()
        r, _, _ = select.select([master], [], [], 1)
        assert r
        parser = mavlink.MAVLink(None)
        assert parser.parse_char(os.read(master, 1024)).get_type() == "HEARTBEAT"
        os.write(master, _packet()[:4])
        os.write(master, _packet()[4:])
        got = []
        deadline = time.monotonic() + 1
        while not got and time.monotonic() < deadline:
            r, _, _ = select.select(link.fds(), [], [], 0.05)
            for fd in r:
                got += [m for rec in link.read(fd) for m in rec.msgs]
        assert [m.get_type() for m in got] == ["HEARTBEAT"]
    finally:
        link.close()
        os.close(master)
        os.close(slave)


# --- tlog --------------------------------------------------------------------------------------
def test_tlog_is_readable_by_pymavlink(tmp_path):
    (tmp_path / "logs").mkdir()
    path = tlog_path(tmp_path / "logs", when=0)
    assert path.suffix == ".tlog" and path.parent.is_dir()
    ch = Channel(1, stream=False)
    epoch_us = 1_700_000_000_000_000
    with TlogWriter(path, epoch_us=epoch_us) as log:
        for i in range(5):
            log.write(i * 100_000, ch.encode(_heartbeat()))
        log.write(600_000, _packet(mavlink.MAVLink_ping_message(1, 2, 0, 0)))
    assert tlog_path(tmp_path / "logs", when=0) != path     # never reused
    mlog = mavutil.mavlink_connection(str(path))
    types, stamps = [], []
    while True:
        m = mlog.recv_match()
        if m is None:
            break
        types.append(m.get_type())
        stamps.append(m._timestamp)
    assert types == ["HEARTBEAT"] * 5 + ["PING"]
    assert stamps[1] - stamps[0] == pytest.approx(0.1)
    assert stamps[0] == pytest.approx(epoch_us / 1e6)


def test_signing_refuses_replayed_and_stale_timestamps():
    key = bytes(range(32))
    vehicle = Channel(1, stream=False)
    vehicle.set_signing(key)
    gcs = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    gcs.signing.secret_key = key
    gcs.signing.sign_outgoing = True
    gcs.signing.timestamp = 1                     # far in the past: a stale new stream
    assert vehicle.decode(bytes(_heartbeat().pack(gcs)))[0] == []
    gcs.signing.timestamp = signing_timestamp_now()
    pkt = bytes(_heartbeat().pack(gcs))
    assert len(vehicle.decode(pkt)[0]) == 1
    assert vehicle.decode(pkt)[0] == []            # replay


def test_serial_device_going_away_quiets_the_link():
    master, slave = os.openpty()
    link = open_link(f"{os.ttyname(slave)},57600")
    os.close(slave)
    os.close(master)                       # the other end goes away (EIO on the slave)
    try:
        deadline = time.monotonic() + 1
        while not link.dead and time.monotonic() < deadline:
            link.send(_heartbeat())
            link.flush()
            for fd in select.select(link.fds(), [], [], 0.05)[0]:
                link.read(fd)
        assert link.dead and link.fds() == [] and link.peers() == []
        link.send(_heartbeat())            # sending to a dead link is harmless
    finally:
        link.close()


@pytest.mark.blackbox
def test_packetised_udp_sends_a_poll_as_one_datagram_of_whole_messages():      # BEHAVIOUR row 39
    """The ardupilot profile's UDP links pack a poll's messages into one datagram per peer
    (ArduPilot SITL: AP_HAL_SITL/UARTDriver.cpp _timer_tick, mavlink_packetise), never over
    MAX_PACKED_DATAGRAM bytes; unpacked (px4: mavlink_main.cpp send_finish) one each."""
    from mavquad.transports.udp import MAX_PACKED_DATAGRAM
    station = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    station.bind(("127.0.0.1", 0))
    station.settimeout(1.0)
    link = open_link(f"udpout:127.0.0.1:{station.getsockname()[1]}")
    try:
        texts = [mavlink.MAVLink_statustext_message(6, f"text {i:03d} {'x' * 40}".encode()) for i in range(40)]
        link.packetise = True
        for m in texts[:3]:
            link.send(m)
        link.flush()
        data, _ = station.recvfrom(65535)
        got = mavlink.MAVLink(None).parse_buffer(data)
        assert [m.text[:8] for m in got] == ["text 000", "text 001", "text 002"]
        for m in texts:                    # 40 x 61 bytes: more than one datagram holds
            link.send(m)
        link.flush()
        sizes, names = [], []
        parser = mavlink.MAVLink(None)
        while len(names) < 40:
            data, _ = station.recvfrom(65535)
            sizes.append(len(data))
            names += [m.text[:8] for m in parser.parse_buffer(data)]
        assert names == [f"text {i:03d}" for i in range(40)]
        assert len(sizes) == 2 and max(sizes) <= MAX_PACKED_DATAGRAM
        link.packetise = False
        link.send(texts[0])
        link.send(texts[1])
        assert len(mavlink.MAVLink(None).parse_buffer(station.recvfrom(65535)[0])) == 1
        assert len(mavlink.MAVLink(None).parse_buffer(station.recvfrom(65535)[0])) == 1
    finally:
        link.close()
        station.close()
