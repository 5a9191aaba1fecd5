#!/usr/bin/env python3
"""The signing attacks of issue 13 against a `mavquad run` child; prints each attack and its
result (for the README).  Figures only: tests/test_signing_blackbox.py runs them and asserts.

The vehicle serves udpin, tcpin and udpout links with --params in a temporary directory
(so its signing state is FILE.signing beside it).  The station gives the key with an
unsigned SETUP_SIGNING (signing is off at first: a ground station's first key), then signs
with it (link id 0, timestamps from the clock, pymavlink packing every byte).

  replay-udp      a captured signed ARM replayed from a new UDP port
  replay-tcp      a captured signed ARM replayed on a new TCP connection
  replay-link     a captured signed ARM (udpin) replayed on the tcpin link
  jam-udpout      a wrong-key packet with the station's ids and a far-future timestamp, from
                  another local socket to the udpout link; then the station's signed command
  jam-stream      the same wrong-key packet from the station's own socket (udpin)
  setup-unsigned  an unsigned SETUP_SIGNING with another key from a new peer
  zero-flood-off  1000 all-zero-key SETUP_SIGNING before any key: the log lines they cause
  zero-flood      the same once signed (unsigned: refused): the log lines they cause
  restart-unsigned  after a stop and a restart: an unsigned ARM
  restart-replay  after a kill -9 and a restart: the signed ARM captured before it
  counted         refusals sent vs counted by the vehicle (--stats signing_refused)

Result words: "refused" (no effect, no answer), "served" (the station still gets answers),
or what happened instead.  Usage: python tools/signing_attacks.py [--only NAME,...]
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import signal
import socket
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pymavlink.dialects.v20 import all as mavlink  # noqa: E402

from mavquad.host.run_process import RunProcess  # noqa: E402

M = mavlink
KEY = hashlib.sha256(b"mavquad station key").digest()
OTHER_KEY = hashlib.sha256(b"mavquad attacker key").digest()
WAIT_S = 2.0              # wall guard for an answer that should come
QUIET_S = 1.0             # how long an answer that should not come is awaited
ATTACKS = ("zero-flood-off", "replay-udp", "replay-tcp", "replay-link", "jam-udpout", "jam-stream", "setup-unsigned",
           "zero-flood", "restart-unsigned", "restart-replay", "counted")


def now_ts() -> int:
    return int((time.time() - 1420070400) * 100_000)


class Peer:
    """A raw MAVLink peer on one socket: packs with pymavlink (signed when it has a key)."""

    def __init__(self, kind: str, addr, key: bytes | None = None, sysid: int = 255, compid: int = 190,
                 bind=None, link_id: int | None = None):
        self.kind = kind
        self.addr = addr
        # the guide: a ground station signs each of its links with its own link id
        self.link_id = link_id if link_id is not None else (1 if kind == "tcp" else 0)
        self.mav = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.parser = M.MAVLink(None)
        self.parser.robust_parsing = True
        if key is not None:
            self.sign_with(key)
        if kind == "tcp":
            self.sock = socket.create_connection(addr, timeout=5)
        else:
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.bind(bind or ("127.0.0.1", 0))
        self.sock.settimeout(0.1)

    def sign_with(self, key: bytes | None) -> None:
        s = self.mav.signing
        s.secret_key, s.sign_outgoing, s.link_id = key, key is not None, self.link_id
        s.timestamp = max(s.timestamp, now_ts())

    def pack(self, msg) -> bytes:
        return bytes(msg.pack(self.mav))

    def send_bytes(self, data: bytes) -> None:
        if self.kind == "tcp":
            self.sock.sendall(data)
        else:
            self.sock.sendto(data, self.addr)

    def drain(self) -> None:
        """Parse what has arrived (a client reading all the time stays in step with the
        vehicle's signing timestamp; this one reads when it sends)."""
        if self.mav.signing.secret_key is None or self.addr is None:
            return
        self.sock.setblocking(False)
        try:
            while True:
                data = self.sock.recv(65536)
                if not data:
                    break
                self.mav.parse_buffer(data)
        except (BlockingIOError, OSError):
            pass
        finally:
            self.sock.settimeout(0.1)

    def send(self, msg) -> bytes:
        self.drain()
        data = self.pack(msg)
        self.send_bytes(data)
        return data

    def recv(self, mtype, timeout=WAIT_S, cond=lambda m: True):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                if self.kind == "tcp":
                    data = self.sock.recv(65536)
                else:
                    data, sender = self.sock.recvfrom(65536)
                    if self.addr is None:
                        self.addr = sender           # udpout: the vehicle speaks first
            except (socket.timeout, BlockingIOError):
                continue
            except OSError:
                return None
            # a keyed peer parses with its own signing state, as a pymavlink client does: it
            # verifies the vehicle and moves its timestamp up to the vehicle's
            parser = self.mav if self.mav.signing.secret_key is not None else self.parser
            for m in parser.parse_buffer(data) or ():
                if m.get_type() == mtype and cond(m):
                    return m
        return None

    def close(self) -> None:
        self.sock.close()


def _cmd(peer: Peer, command: int, *params):
    p = list(params) + [0.0] * (7 - len(params))
    return M.MAVLink_command_long_message(1, 1, command, 0, *p)


def _ack(peer: Peer, command: int, timeout=WAIT_S):
    return peer.recv("COMMAND_ACK", timeout, lambda m: m.command == command)


def arm_msg(peer, arm=1):
    return _cmd(peer, M.MAV_CMD_COMPONENT_ARM_DISARM, float(arm), 21196.0)   # forced: no pre-arm wait


def armed(peer: Peer) -> bool:
    peer.drain()                                  # a fresh HEARTBEAT, not a queued one
    hb = peer.recv("HEARTBEAT", 3.0, lambda m: m.get_srcComponent() == 1)
    return bool(hb and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)


def verdict(ack, is_armed: bool) -> str:
    """What an ARM attack achieved: its COMMAND_ACK (None: no answer) and the armed flag."""
    if ack is not None and ack.result == M.MAV_RESULT_ACCEPTED:
        return "ARMED (ACCEPTED)" if is_armed else "ACCEPTED"
    if is_armed:
        return "ARMED"
    return "refused" if ack is None else f"answered {ack.result}, not armed"


def served(peer: Peer) -> bool:
    """The peer's signed REQUEST_MESSAGE is answered (ACK)."""
    peer.send(_cmd(peer, M.MAV_CMD_REQUEST_MESSAGE, float(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)))
    return _ack(peer, M.MAV_CMD_REQUEST_MESSAGE) is not None


class Vehicle:
    """`mavquad run` with udpin, tcpin and udpout links; `station` speaks on udpin."""

    def __init__(self, workdir: str):
        self.workdir = workdir
        self.params = os.path.join(workdir, "v.parm")
        self.udpout_station = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udpout_station.bind(("127.0.0.1", 0))
        self.rp = None

    def start(self) -> None:
        port = self.udpout_station.getsockname()[1]
        self.rp = RunProcess("--link", "udpin:127.0.0.1:0", "--link", "tcpin:127.0.0.1:0",
                             "--link", f"udpout:127.0.0.1:{port}", "--params", self.params, "--stats",
                             cwd=os.environ.get("MAVQUAD_TREE"))     # another checkout: its `before`
        assert self.rp.links, self.rp.stderr

    def udp_addr(self):
        return ("127.0.0.1", self.rp.port(0))

    def tcp_addr(self):
        return ("127.0.0.1", self.rp.port(1))

    def station(self, key=KEY) -> Peer:
        p = Peer("udp", self.udp_addr(), key)
        p.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
        return p

    def stop(self, sig=signal.SIGTERM) -> dict:
        code = self.rp.stop(sig)
        stats = {}
        for line in self.rp.stderr_lines:
            if line.startswith("{"):
                stats = json.loads(line)
        stats["exit"] = code
        return stats

    def log_lines(self, word="signing") -> list[str]:
        return [l for l in self.rp.stderr_lines if word in l]


def give_key(v: Vehicle) -> Peer:
    """The station's first key (unsigned SETUP_SIGNING while signing is off), then signed."""
    st = v.station(key=None)
    st.send(M.MAVLink_setup_signing_message(1, 1, list(KEY), now_ts()))
    st.sign_with(KEY)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and not served(st):
        pass
    return st


def replay_arm(v: Vehicle, st: Peer, attacker_factory) -> str:
    data = st.send(arm_msg(st))                     # the captured packet
    ack = _ack(st, M.MAV_CMD_COMPONENT_ARM_DISARM)
    if ack is None or ack.result != M.MAV_RESULT_ACCEPTED:
        return f"setup failed: ARM answered {ack and ack.result}"
    st.send(arm_msg(st, 0))
    _ack(st, M.MAV_CMD_COMPONENT_ARM_DISARM)
    attacker = attacker_factory()
    attacker.send_bytes(data)
    got = _ack(attacker, M.MAV_CMD_COMPONENT_ARM_DISARM, QUIET_S)
    is_armed = armed(st)
    attacker.close()
    st.send(arm_msg(st, 0))
    _ack(st, M.MAV_CMD_COMPONENT_ARM_DISARM)
    return verdict(got, is_armed)


def wrong_key_packet(sysid=255, compid=190) -> bytes:
    w = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    w.signing.secret_key, w.signing.sign_outgoing, w.signing.link_id = OTHER_KEY, True, 0
    w.signing.timestamp = 2 ** 47                     # far in the future
    return bytes(M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(w))


def _zero_flood(v: Vehicle, n: int = 1000) -> None:
    flood = Peer("udp", v.udp_addr())
    for i in range(n):
        flood.send(M.MAVLink_setup_signing_message(1, 1, [0] * 32, 0))
        if i % 20 == 19:
            time.sleep(0.002)      # within the vehicle's socket buffer: all counted
    flood.close()
    time.sleep(0.2)


def run(only=ATTACKS, log=print) -> dict[str, str]:
    results: dict[str, str] = {}

    def report(name, result):
        results[name] = result
        log(f"{name:17s} {result}")

    with tempfile.TemporaryDirectory() as d:
        v = Vehicle(d)
        v.start()
        sent_refused = 0
        try:
            if "zero-flood-off" in only:
                before = len(v.log_lines())
                _zero_flood(v)
                report("zero-flood-off", f"{len(v.log_lines()) - before} log lines for 1000 packets "
                                         "(signing off)")
            st = give_key(v)
            if not served(st):
                report("setup", "the station's key was not taken")
                return results
            if "replay-udp" in only:
                report("replay-udp", replay_arm(v, st, lambda: Peer("udp", v.udp_addr())))
                sent_refused += 1
            if "replay-tcp" in only:
                tcp = Peer("tcp", v.tcp_addr(), KEY)
                data = tcp.send(arm_msg(tcp))
                ack = _ack(tcp, M.MAV_CMD_COMPONENT_ARM_DISARM)
                tcp.send(arm_msg(tcp, 0))
                _ack(tcp, M.MAV_CMD_COMPONENT_ARM_DISARM)
                tcp.close()
                second = Peer("tcp", v.tcp_addr())
                second.send_bytes(data)
                got = _ack(second, M.MAV_CMD_COMPONENT_ARM_DISARM, QUIET_S)
                res = verdict(got, armed(st))
                st.send(arm_msg(st, 0))
                if ack is None or ack.result != M.MAV_RESULT_ACCEPTED:
                    res = f"setup failed: ARM over TCP answered {ack and ack.result}"
                second.close()
                report("replay-tcp", res)
                sent_refused += 1
            if "replay-link" in only:
                report("replay-link", replay_arm(v, st, lambda: Peer("tcp", v.tcp_addr())))
                sent_refused += 1
            if "jam-udpout" in only:
                station = Peer("udp", None, KEY, link_id=2)
                station.sock.close()
                station.sock = v.udpout_station
                station.sock.settimeout(0.1)
                station.recv("HEARTBEAT", 3.0)             # learn the vehicle's address
                attacker = Peer("udp", station.addr)
                attacker.send_bytes(wrong_key_packet())
                attacker.close()
                report("jam-udpout", "served" if served(station) else "the station is locked out")
            if "jam-stream" in only:
                st.send_bytes(wrong_key_packet())
                sent_refused += 1
                report("jam-stream", "served" if served(st) else "the station is locked out")
            if "setup-unsigned" in only:
                evil = Peer("udp", v.udp_addr())
                evil.send(M.MAVLink_setup_signing_message(1, 1, list(OTHER_KEY), now_ts()))
                evil.sign_with(OTHER_KEY)
                took = served(evil)
                sent_refused += 2
                evil.close()
                res = "refused" if not took else "the key was replaced"
                report("setup-unsigned", res + ("" if served(st) else "; the station is locked out"))
            if "zero-flood" in only:
                before = len(v.log_lines())
                _zero_flood(v)
                sent_refused += 1000
                ok = served(st)
                lines = len(v.log_lines()) - before
                report("zero-flood", f"{lines} log lines for 1000 packets" + ("" if ok else "; the station is not served"))
            if "counted" in only:
                time.sleep(0.3)
        finally:
            stats = v.stop()
            if os.environ.get("SIGNING_ATTACKS_DEBUG"):
                print("\n".join(v.rp.stderr_lines[-30:]))
        if "counted" in only:
            report("counted", f"{sent_refused} refused packets sent, {stats.get('signing_refused')} counted")
        if "restart-unsigned" in only or "restart-replay" in only:
            v.start()
            try:
                plain = Peer("udp", v.udp_addr())
                plain.send(M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
                if "restart-unsigned" in only:
                    plain.send(arm_msg(plain))
                    got = _ack(plain, M.MAV_CMD_COMPONENT_ARM_DISARM, QUIET_S)
                    st = v.station()
                    report("restart-unsigned", verdict(got, armed(st)))
                    st.send(arm_msg(st, 0))
                st = v.station()
                served(st)
                # the capture must be a packet the vehicle took (a station's first packets
                # after a restart may sit below the restart floor until it has synced up)
                captured = None
                for _ in range(10):
                    data = st.send(arm_msg(st))
                    got = _ack(st, M.MAV_CMD_COMPONENT_ARM_DISARM)
                    if got is not None and got.result == M.MAV_RESULT_ACCEPTED:
                        captured = data
                        break
                    time.sleep(0.2)
                data = captured
                st.send(arm_msg(st, 0))
                _ack(st, M.MAV_CMD_COMPONENT_ARM_DISARM)
            finally:
                v.stop(signal.SIGKILL)
            if "restart-replay" in only and data is None:
                report("restart-replay", "no accepted ARM to capture")
            elif "restart-replay" in only:
                v.start()
                try:
                    attacker = Peer("udp", v.udp_addr())
                    attacker.send_bytes(data)
                    got = _ack(attacker, M.MAV_CMD_COMPONENT_ARM_DISARM, QUIET_S)
                    st = v.station()
                    report("restart-replay", verdict(got, armed(st)))
                finally:
                    v.stop()
        v.udpout_station.close()
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", default=",".join(ATTACKS))
    args = ap.parse_args(argv)
    print("signing attacks against `mavquad run` (udpin, tcpin, udpout; key from SETUP_SIGNING)")
    run(tuple(args.only.split(",")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
