#!/usr/bin/env python3
"""Flood `mavquad run` at its socket and print what a bystander ground station sees
(figures printed, nothing asserted; issue 13's measurements):

  --mode mutated   valid frames of every type the vehicle handles, mutated (bytes flipped,
                   truncated, spliced), from one UDP socket as fast as it can send;
  --mode set-home  COMMAND_LONG DO_SET_HOME with NaN coordinates, as fast as it can (each
                   one refused: ACK to the sender, a STATUSTEXT held back per peer);
  --mode acks      N clients x R COMMAND_LONG/s each (not a flood: the ACK round trip p99).

The flooder runs in its own process; the bystander (this process) sends a HEARTBEAT every
second and measures, from the vehicle's ATTITUDE time_boot_ms against its own clock, the
vehicle's speed (vehicle seconds per wall second: mean over the flood and the worst 2 s),
the longest gap between HEARTBEATs it received, and how many STATUSTEXTs reached it.  At
exit the vehicle's own --stats line adds what its loop counted (kernel drops, input time).
The machine is shared: run it more than once and quote the spread.

Usage: python tools/flood.py [--mode mutated|set-home|acks] [--seconds S] [--speed X]
                             [--clients N --rate R] [--link udpin|tcpin] [--apart] [--tree DIR]
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import random
import select
import socket
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pymavlink import mavutil  # noqa: E402

from mavquad.host.run_process import RunProcess  # noqa: E402

mavlink = mavutil.mavlink
GCS = (mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def _handled_frames(rng: random.Random) -> list[bytes]:
    """One valid frame per message type the vehicle handles (fields random), to mutate."""
    import firmware_sim.mavlink  # noqa: F401  (the dialect's extra messages)
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
    from support.fuzz_target import _CLASSES
    mav = mavlink.MAVLink(None, srcSystem=66, srcComponent=1)
    frames = []
    for cls in _CLASSES:
        payload = bytes(rng.getrandbits(8) for _ in range(cls.unpacker.size))
        msg = cls.__new__(cls)
        mavlink.MAVLink_message.__init__(msg, cls.id, cls.msgname)
        frames.append(msg._pack(mav, cls.crc_extra, payload))
    return frames


def _mutate(rng: random.Random, frame: bytes, frames: list[bytes]) -> bytes:
    b = bytearray(frame)
    kind = rng.randrange(4)
    if kind == 0:                                   # flip a few bytes
        for _ in range(rng.randrange(1, 4)):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
    elif kind == 1:                                 # truncate
        del b[rng.randrange(1, len(b)):]
    elif kind == 2:                                 # splice with another frame
        other = rng.choice(frames)
        b = b[:rng.randrange(len(b))] + other[rng.randrange(len(other)):]
    else:                                           # random length field
        if len(b) > 1:
            b[1] = rng.randrange(256)
    return bytes(b)


def flooder(port: int, mode: str, seconds: float, counter, transport: str) -> None:
    """Send as fast as one process can for `seconds`; the count goes to `counter`."""
    rng = random.Random(1)
    if transport == "tcpin":
        sock = socket.create_connection(("127.0.0.1", port))
        send = sock.sendall
    else:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.connect(("127.0.0.1", port))
        sock.setblocking(False)
        send = sock.send
    if mode == "set-home":
        mav = mavlink.MAVLink(None, srcSystem=66, srcComponent=1)
        batch = [mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 0, math.nan, math.nan, math.nan).pack(mav)
            for _ in range(256)]
    else:
        frames = _handled_frames(rng)
        batch = [_mutate(rng, rng.choice(frames), frames) for _ in range(4096)]
    n = 0
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        for data in batch:
            try:
                send(data)
                n += 1
            except (BlockingIOError, InterruptedError):
                pass
            except ConnectionRefusedError:
                pass
    counter.value = n
    sock.close()


class Bystander:
    """A ground station on the same link: HEARTBEAT once a second, counts what it gets."""

    def __init__(self, port: int):
        self.c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                            dialect="all")
        self.c.mav.heartbeat_send(*GCS)
        if self.c.wait_heartbeat(timeout=15) is None:
            raise RuntimeError("no heartbeat from the vehicle")
        self.stamps: list[tuple[float, float]] = []     # (wall s, vehicle s) per ATTITUDE
        self.heartbeats: list[float] = []
        self.heartbeats_vehicle: list[float] = []
        self.texts = 0
        self.sys_status = None
        self.drop_rate_max = 0               # the highest drop_rate_comm seen [c%]
        self.commands = self.acks = 0        # one REQUEST_MESSAGE a second, and its ACKs

    def listen(self, seconds: float) -> None:
        c = self.c
        t_end = time.monotonic() + seconds
        next_hb = 0.0
        while (now := time.monotonic()) < t_end:
            if now >= next_hb:
                c.mav.heartbeat_send(*GCS)
                c.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                        mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
                self.commands += 1
                next_hb = now + 1.0
            m = c.recv_match(blocking=True, timeout=0.05)
            if m is None:
                continue
            t = time.monotonic()
            kind = m.get_type()
            if kind == "ATTITUDE":
                self.stamps.append((t, m.time_boot_ms / 1000.0))
            elif kind == "HEARTBEAT" and m.get_srcComponent() == 1:
                self.heartbeats.append(t)
                # the vehicle time it went out at: the last ATTITUDE's (10 Hz) time_boot_ms
                self.heartbeats_vehicle.append(self.stamps[-1][1] if self.stamps else 0.0)
            elif kind == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
                self.acks += 1
            elif kind == "STATUSTEXT":
                self.texts += 1
            elif kind == "SYS_STATUS":
                self.sys_status = m
                self.drop_rate_max = max(self.drop_rate_max, m.drop_rate_comm)

    def speed(self, t0: float, t1: float) -> tuple[float, float]:
        """Vehicle speed over [t0, t1]: mean, and the worst 2 s window."""
        s = [(w, v) for w, v in self.stamps if t0 <= w <= t1]
        if len(s) < 2:
            return float("nan"), float("nan")
        mean = (s[-1][1] - s[0][1]) / (s[-1][0] - s[0][0])
        worst = math.inf
        j = 0
        for i in range(len(s)):
            while j < len(s) and s[j][0] - s[i][0] < 2.0:
                j += 1
            if j >= len(s):
                break
            worst = min(worst, (s[j][1] - s[i][1]) / (s[j][0] - s[i][0]))
        return mean, worst

    def worst_gap(self, t0: float, t1: float) -> float:
        hb = [t0] + [t for t in self.heartbeats if t0 <= t <= t1] + [t1]
        return max(b - a for a, b in zip(hb, hb[1:]))

    def worst_gap_vehicle(self, t0: float, t1: float) -> float:
        """The same gap in vehicle time (to tell a late vehicle from a late delivery)."""
        hb = [v for t, v in zip(self.heartbeats, self.heartbeats_vehicle) if t0 <= t <= t1]
        return max((b - a for a, b in zip(hb, hb[1:])), default=float("nan"))


def _tree_env(tree: str | None) -> dict:
    """RunProcess arguments that run another checkout's mavquad (cwd too: `python -m` puts
    the working directory before PYTHONPATH on sys.path)."""
    return {"env": {"PYTHONPATH": tree}, "cwd": tree} if tree else {}


def flood(mode: str, seconds: float, speed: float, transport: str, tree: str | None,
          apart: bool = False) -> None:
    """apart: the flooder on the first link, the bystander on a second udpin link (its own
    socket: whether the loop still reads it)."""
    link = "tcpin:127.0.0.1:0" if transport == "tcpin" else "udpin:127.0.0.1:0"
    args = ["--link", "udpin:127.0.0.1:0", "--speed", f"{speed:g}", "--quiet", "--stats"]
    if transport == "tcpin" or apart:
        args += ["--link", link]
    rp = RunProcess(*args, **_tree_env(tree))
    flood_port, by_port = (rp.port(0), rp.port(1)) if apart else (rp.port(1 if transport == "tcpin" else 0), rp.port(0))
    if apart and transport == "tcpin":
        raise SystemExit("--apart floods the udpin link")
    try:
        by = Bystander(by_port)
        by.listen(2.0)                                   # before: the undisturbed speed
        counter = mp.Value("q", 0)
        proc = mp.Process(target=flooder, args=(flood_port, mode, seconds, counter, transport))
        texts0, commands0, acks0 = by.texts, by.commands, by.acks
        t0 = time.monotonic()
        proc.start()
        by.listen(seconds)
        t1 = time.monotonic()                    # the figures are over [t0, t1]
        while proc.is_alive() and time.monotonic() < t1 + 10:
            by.listen(0.2)                       # a TCP flooder may still be blocked in send
        proc.join(1)
        by.listen(1.0)
    finally:
        rp.stop()
    stats = {}
    for line in rp.stderr_lines:
        if line.startswith("{"):
            stats = json.loads(line)
    mean, worst = by.speed(t0, t1)
    sent = counter.value
    print(f"flood {mode} over {transport} at --speed {speed:g}, {seconds:g} s: "
          f"{sent:,} frames sent ({sent / (t1 - t0):,.0f}/s from one process)")
    print(f"  vehicle speed (vehicle s per wall s / --speed): mean {mean / speed:.3f}, "
          f"worst 2 s {worst / speed:.3f}")
    print(f"  worst HEARTBEAT gap at the bystander: {by.worst_gap(t0, t1):.2f} s wall "
          f"({by.worst_gap_vehicle(t0, t1):.2f} s of vehicle time); "
          f"STATUSTEXTs it received during the flood: {by.texts - texts0}; its commands "
          f"answered {by.acks - acks0} of {by.commands - commands0}")
    if by.sys_status is not None:
        print(f"  SYS_STATUS: errors_comm {by.sys_status.errors_comm} (last; modulo 65536), "
              f"drop_rate_comm up to {by.drop_rate_max / 100:.1f} % during the flood")
    print(f"  vehicle loop: msgs_in {stats.get('msgs_in')}, comm_errors {stats.get('comm_errors')}, "
          f"kernel_drops {stats.get('kernel_drops')}, input {stats.get('input_s')} s of "
          f"{stats.get('wall_s')} s, budget_waits {stats.get('budget_waits')}, "
          f"slips {stats.get('slips')}, tick lateness p99 {stats.get('late_p99_us')} us")


def acks(clients: int, rate: float, seconds: float, tree: str | None) -> None:
    """`clients` stations, each `rate` COMMAND_LONG/s; the ACK round trip per command."""
    with RunProcess("--link", "udpin:127.0.0.1:0", "--quiet", **_tree_env(tree)) as rp:
        port = rp.port(0)
        cs = []
        for i in range(clients):
            c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=200 + i,
                                           dialect="all")
            c.mav.heartbeat_send(*GCS)
            cs.append(c)
        for c in cs:
            if c.wait_heartbeat(timeout=15) is None:
                raise RuntimeError("no heartbeat")
        cmd = mavlink.MAV_CMD_REQUEST_MESSAGE
        outstanding = {i: [] for i in range(clients)}
        lat: list[float] = []
        sent = 0
        period = 1.0 / rate
        next_send = [time.monotonic() + i * period / clients for i in range(clients)]
        by_fd = {c.port.fileno(): i for i, c in enumerate(cs)}
        t_end = time.monotonic() + seconds
        while (now := time.monotonic()) < t_end or any(outstanding.values()) and now < t_end + 2:
            for i, c in enumerate(cs):
                if now < t_end and now >= next_send[i]:
                    c.mav.command_long_send(1, 1, cmd, 0, mavlink.MAVLINK_MSG_ID_HOME_POSITION,
                                            0, 0, 0, 0, 0, 0)
                    outstanding[i].append(time.monotonic())
                    next_send[i] += period
                    sent += 1
            wait = max(0.0, min(next_send) - time.monotonic())
            r, _, _ = select.select([c.port for c in cs], [], [], min(wait, 0.01))
            for sock in r:
                i = by_fd[sock.fileno()]
                while (m := cs[i].recv_msg()) is not None:
                    if m.get_type() == "COMMAND_ACK" and m.command == cmd and outstanding[i]:
                        lat.append(time.monotonic() - outstanding[i].pop(0))
    lat.sort()
    p = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))] * 1000 if lat else float("nan")  # noqa: E731
    print(f"ACKs, {clients} clients x {rate:g} msg/s for {seconds:g} s: {len(lat):,} of {sent:,} "
          f"answered; round trip median {p(0.5):.2f} ms, p99 {p(0.99):.2f} ms, max {p(1.0):.2f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", choices=("mutated", "set-home", "acks"), default="mutated")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--link", choices=("udpin", "tcpin"), default="udpin",
                    help="where the flooder sends (the bystander is on udpin)")
    ap.add_argument("--apart", action="store_true",
                    help="the bystander on a second udpin link, the flooder on the first")
    ap.add_argument("--clients", type=int, default=10)
    ap.add_argument("--rate", type=float, default=200.0, help="per client, --mode acks")
    ap.add_argument("--tree", metavar="DIR", help="run that checkout's mavquad (e.g. the tree "
                                                  "before a change) instead of this one")
    args = ap.parse_args()
    tree = os.path.abspath(args.tree) if args.tree else None
    if tree:
        print(f"vehicle: {tree}")
    if args.mode == "acks":
        acks(args.clients, args.rate, args.seconds, tree)
    else:
        flood(args.mode, args.seconds, args.speed, args.link, tree, args.apart)


if __name__ == "__main__":
    main()
