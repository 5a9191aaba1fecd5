"""MAVLink 2 signing as the MAVLink guide says (transports/signing.py), in process: each
finding of issue 13's "Signing can be bypassed or jammed" has a test here that failed before
(per-peer signing state, pymavlink recording a timestamp before checking the signature, any
peer's unsigned SETUP_SIGNING, nothing persisted, a log line per packet) and passes now.
The same attacks against a `mavquad run` child: test_signing_blackbox.py."""
from __future__ import annotations

import os
import stat

import pytest
from pymavlink.dialects.v20 import all as mavlink

import mavquad
from mavquad.host.session import Session, SessionError
from mavquad.io.signing_file import SigningState, read_signing_file, write_signing_file
from mavquad.transports.channel import Channel
from mavquad.transports.memory import MemoryLink
from mavquad.transports.signing import (ALLOW_UNSIGNED, BAD_SIGNATURE, BEFORE_RESTART, LOG_EVERY_S,
                                        REPLAY, RESTART_MARGIN, STALE_STREAM, UNSIGNED, SigningGuard,
                                        signing_timestamp_now)

M = mavlink
KEY = bytes(range(32))
OTHER = bytes(range(1, 33))


def gcs(key=KEY, link_id=0, sysid=255, compid=190, timestamp=None):
    g = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    g.signing.secret_key, g.signing.sign_outgoing, g.signing.link_id = key, key is not None, link_id
    g.signing.timestamp = signing_timestamp_now() if timestamp is None else timestamp
    return g


def arm(g) -> bytes:
    return bytes(M.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(g))


def heartbeat(g) -> bytes:
    return bytes(M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(g))


class Vehicle:
    """One guard and the channels of several peers and links, as a Session wires them."""

    def __init__(self, profile="ardupilot", links=2, wall=None):
        self.lines = []
        self.t = [0.0]
        self.guard = SigningGuard(ALLOW_UNSIGNED[profile], log=self.lines.append,
                                  wall=wall or (lambda: self.t[0]))
        self.states = [self.guard.attach(i) for i in range(links)]
        self.guard.set_key(KEY)

    def peer(self, link=0, stream=False) -> Channel:
        return Channel(1, stream=stream, link_id=link, guard=self.guard, signing=self.states[link])


def taken(ch: Channel, data: bytes) -> int:
    return len(ch.decode(data)[0])


# --- one replay table for the vehicle ----------------------------------------------------
def test_a_replay_from_a_new_udp_port_or_tcp_connection_is_refused():
    v = Vehicle()
    station, new_port, tcp_conn = v.peer(0), v.peer(0), v.peer(1, stream=True)
    pkt = arm(gcs())
    assert taken(station, pkt) == 1
    # before: every peer had fresh signing state accepting any stream up to 60 s old
    assert taken(new_port, pkt) == 0 and taken(tcp_conn, pkt) == 0
    assert v.guard.refused == {REPLAY: 2}


def test_a_new_stream_over_a_minute_old_is_refused():
    v = Vehicle()
    assert taken(v.peer(), heartbeat(gcs(timestamp=signing_timestamp_now() - 61 * 100_000))) == 0
    assert v.guard.refused == {STALE_STREAM: 1}
    assert taken(v.peer(), heartbeat(gcs(timestamp=signing_timestamp_now() - 59 * 100_000))) == 1


# --- the signature before any timestamp --------------------------------------------------
def test_a_wrong_key_packet_cannot_jam_the_station_stream():
    v = Vehicle()
    station = v.peer()
    # an attacker claims the station's ids and link id with a far-future timestamp and a
    # wrong key; pymavlink recorded that timestamp before checking the signature
    assert taken(station, heartbeat(gcs(key=OTHER, timestamp=2 ** 47))) == 0
    assert v.guard.streams == {} and v.guard.refused == {BAD_SIGNATURE: 1}
    g = gcs()
    assert taken(station, arm(g)) == 1
    # and on an existing stream too
    assert taken(station, heartbeat(gcs(key=OTHER, timestamp=2 ** 47))) == 0
    assert taken(station, arm(g)) == 1


def test_pymavlink_alone_records_the_timestamp_before_the_signature():
    """Why the guard exists: pymavlink 2.4's check_signature, on its own, is jammed."""
    plain = M.MAVLink(None)
    plain.signing.secret_key = KEY
    plain.robust_parsing = True
    plain.parse_buffer(heartbeat(gcs(key=OTHER, timestamp=2 ** 47)))
    got = plain.parse_buffer(heartbeat(gcs())) or []
    assert [m.get_type() for m in got] == ["BAD_DATA"]


# --- the allow-unsigned list -------------------------------------------------------------
@pytest.mark.parametrize("profile, allowed", [
    ("ardupilot", {"RADIO_STATUS", "RADIO"}),                    # GCS_Signing.cpp accept_list
    ("px4", {"RADIO_STATUS", "ADSB_VEHICLE", "COLLISION"}),      # mavlink_sign_control.cpp
])
def test_only_the_profiles_list_is_taken_unsigned(profile, allowed):     # BEHAVIOUR row 36
    v = Vehicle(profile)
    plain = gcs(key=None)
    msgs = {
        "RADIO_STATUS": M.MAVLink_radio_status_message(200, 190, 50, 0, 0, 0, 0),
        "RADIO": M.MAVLink_radio_message(200, 190, 50, 0, 0, 0, 0),
        "ADSB_VEHICLE": M.MAVLink_adsb_vehicle_message(1, 0, 0, 0, 0, 0, 0, 0, b"X", 0, 0, 0, 0),
        "COLLISION": M.MAVLink_collision_message(0, 1, 0, 0, 0, 0, 0),
        "HEARTBEAT": M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3),
        "COMMAND_LONG": M.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
    }
    got = {name for name, m in msgs.items() if taken(v.peer(), bytes(m.pack(plain)))}
    assert got == allowed
    assert v.guard.refused == {UNSIGNED: len(msgs) - len(allowed)}


# --- counted once, logged rate-limited ---------------------------------------------------
def test_every_refusal_counted_once_and_logged_at_most_every_10_s():
    v = Vehicle()
    ch = v.peer()
    plain, wrong = gcs(key=None), gcs(key=OTHER)
    for _ in range(500):
        ch.decode(arm(plain))
        ch.decode(arm(wrong))
    assert v.guard.refused == {UNSIGNED: 500, BAD_SIGNATURE: 500}
    assert ch.errors_in == 0                           # not also counted as bad packets
    assert len(v.lines) == 1 and "COMMAND_LONG" in v.lines[0]
    v.t[0] = LOG_EVERY_S
    v.guard.refresh()
    assert len(v.lines) == 2 and "999 more" in v.lines[1], v.lines


def _setup(key, g=None, ts=1):
    g = g or gcs(key=None)
    return bytes(M.MAVLink_setup_signing_message(1, 1, list(key), ts).pack(g))


def _handle_setup(v, ch, data):
    """The parser applies a SETUP_SIGNING as it decodes it (channel.py), logging changes."""
    return ch.decode(data)[0]


def test_setup_signing_only_signed_once_a_key_is_set():
    v = Vehicle()
    ch = v.peer()
    _handle_setup(v, ch, _setup(OTHER))                  # any peer, unsigned: refused
    assert v.guard.key == KEY and v.guard.refused == {UNSIGNED: 1}
    _handle_setup(v, ch, _setup(OTHER, gcs(key=OTHER)))  # signed with another key: refused
    assert v.guard.key == KEY
    _handle_setup(v, ch, _setup(OTHER, gcs()))           # signed with the key: taken
    assert v.guard.key == OTHER and v.lines[-1].startswith("signing on")


def test_a_key_change_applies_to_the_next_packet_of_the_same_read():
    v = Vehicle()
    ch = v.peer(stream=True)                             # one TCP read with both packets
    g = gcs()
    data = _setup(OTHER, g)
    g.signing.secret_key = OTHER
    msgs, _ = ch.decode(data + arm(g))
    assert [m.get_type() for m in msgs] == ["SETUP_SIGNING", "COMMAND_LONG"] and v.guard.key == OTHER


def test_a_zero_key_flood_logs_no_line_per_packet():
    v = Vehicle()
    v.guard.set_key(None)
    ch = v.peer()
    for _ in range(1000):                                # signing off: nothing changes
        _handle_setup(v, ch, _setup(bytes(32)))
    assert v.lines == [] and v.guard.key is None
    _handle_setup(v, ch, _setup(KEY))                    # the first key, while off
    for _ in range(1000):                                # signed now: unsigned ones refused
        _handle_setup(v, ch, _setup(bytes(32)))
    assert v.guard.key == KEY and v.guard.refused_total == 1000
    assert len(v.lines) == 2, v.lines                    # "signing on" and one refusal line


# --- persisted: after a restart ----------------------------------------------------------
def _session(tmp_path, **kw):
    link = MemoryLink(1)
    return Session([link], params_path=str(tmp_path / "v.parm"), **kw), link


def test_key_and_timestamp_survive_a_restart(tmp_path):
    s, link = _session(tmp_path)
    try:
        m = link.channel("client")._mav
        g = gcs(key=None)
        link.feed(_setup(KEY, g, ts=signing_timestamp_now()))
        for rec in link.read():
            for msg in rec.msgs:
                s.loop._setup_signing(link, msg)
        assert s.signing.key == KEY
        path = tmp_path / "v.parm.signing"
        assert read_signing_file(path).key == KEY                    # written at once
        assert stat.S_IMODE(os.stat(path).st_mode) & 0o077 == 0      # the owner's only
        signed = gcs()
        captured = arm(signed)
        assert len(m.parse_buffer(captured) or []) == 1
    finally:
        s.close()
    saved = read_signing_file(path).timestamp
    assert saved >= signing_timestamp_now() - 100_000
    s, link = _session(tmp_path)
    try:
        assert s.signing.key == KEY and s.signing.floor == saved + RESTART_MARGIN
        ch = link.channel("client")
        assert ch.decode(arm(gcs(key=None)))[0] == []       # unsigned ARM: refused (before: armed)
        assert ch.decode(captured)[0] == []                 # the pre-restart replay: refused
        assert s.signing.refused == {UNSIGNED: 1, BEFORE_RESTART: 1}
    finally:
        s.close()


def test_a_station_catches_up_after_a_restart(tmp_path):
    """The floor refuses a station's clock-time packets until it has seen the vehicle's
    signed output (pymavlink moves its timestamp up to what it accepts), as the guide's
    timestamp rules make every peer do."""
    write_signing_file(tmp_path / "v.parm.signing", SigningState(KEY, signing_timestamp_now()))
    s, link = _session(tmp_path)
    try:
        ch = link.channel("client")
        g = gcs()
        assert ch.decode(arm(g))[0] == []
        g.signing.secret_key = KEY
        g.parse_buffer(link.channel("client").encode(M.MAVLink_heartbeat_message(2, 3, 0, 0, 0, 3)))
        assert len(ch.decode(arm(g))[0]) == 1
    finally:
        s.close()


@pytest.mark.parametrize("text, words", [
    ("key 1234\n", "v.parm.signing:1: the key must be 64 hex digits"),
    (f"key {KEY.hex()}\ntimestamp soon\n", "v.parm.signing:2: the timestamp must be"),
    ("timestamp 5\n", "no 'key' line"),
    (f"# c\nkey {KEY.hex()}\nkey {KEY.hex()}\n", "v.parm.signing:3: key given twice"),
])
def test_a_damaged_signing_file_stops_the_start_with_its_line(tmp_path, text, words):
    (tmp_path / "v.parm.signing").write_text(text)
    with pytest.raises(SessionError, match=words):
        Session([], params_path=str(tmp_path / "v.parm"))


def test_signing_key_option_starts_signed(tmp_path):
    path = tmp_path / "k.key"
    path.write_text(f"key {KEY.hex()}\n")               # a user's own file: the key alone
    s = Session([MemoryLink(1)], signing_path=str(path))
    try:
        assert s.signing.key == KEY and any("signing on" in w for w in s.warnings)
    finally:
        s.close()
    state = read_signing_file(path)
    assert state.key == KEY and state.timestamp > 0     # the timestamp saved at exit


def test_lockstep_client_setup_signing_then_unsigned_arm_refused():
    c = mavquad.connect()
    try:
        c.wait_heartbeat(timeout=0)
        c.mav.setup_signing_send(1, 1, list(KEY), signing_timestamp_now())
        c.setup_signing(KEY, sign_outgoing=True)
        assert c.recv_match(type="HEARTBEAT", blocking=True, timeout=2).get_signed()
        c.setup_signing(None, sign_outgoing=False)
        c.mav.signing.secret_key = None
        c.mav.command_long_send(1, 1, 400, 0, 1, 21196, 0, 0, 0, 0, 0)
        assert c.recv_match(type="COMMAND_ACK", blocking=True, timeout=1) is None
        assert c.stats()["signing_refused"] == 1
    finally:
        c.close()
