#!/usr/bin/env python3
"""Benchmarks of a fleet in one `mavquad run --count N` process (figures printed, nothing
asserted):

1. per N (default 1, 10, 50, 100): the fleet at --speed 1, landed, every vehicle streaming
   its default telemetry to one ground station socket (all on one udp port, as QGC on 14550
   receives a PX4 multi-vehicle SITL): the real-time factor held (vehicle s / wall s, from
   the loop's --stats), slips, tick lateness p99, the process's CPU per vehicle per vehicle
   second (user + system from /proc), and the packets per second the station received;
2. the largest N held at 1x (factor >= 0.98 and no slip), by bisection over N;
3. --physics: the plant's cost per vehicle step, scalar Plant vs the fleet's numpy batch,
   at N = 1 .. 200 (where batching pays: mavquad.sim.fleet_physics.BATCH_MIN_VEHICLES).

Sensors: the fleet flies on `--sensors realistic` (run's default: every vehicle its own
sensor models and estimator), or on each of a list, one after the other in the same run
(`--sensors ideal,realistic`: the two costs side by side, under the same machine load).

Usage: python tools/bench_fleet.py [--counts 1,10,50,100] [--seconds S] [--no-search] [--hover]
                                   [--sensors realistic|ideal|ideal,realistic]
                                   [--processes P] [--physics] [--profile px4|ardupilot]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import socket
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from mavquad.host.run_process import RunProcess  # noqa: E402

CLK_TCK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


class Station:
    """One ground-station socket for the whole fleet (as QGC on 14550): decodes with
    pymavlink, knows each vehicle's address from its heartbeat, can command them all."""

    def __init__(self):
        from pymavlink import mavutil
        self.mavlink = mavutil.mavlink
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.parser = self.mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.encoder = self.mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self.addr: dict[int, tuple] = {}
        self.rel_alt_m: dict[int, float] = {}
        self.acked: dict[tuple, int] = {}
        self.packets = 0

    def drain(self, decode: bool = True) -> None:
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except BlockingIOError:
                return
            self.packets += 1
            if not decode:
                continue
            for m in self.parser.parse_buffer(data) or []:
                s, t = m.get_srcSystem(), m.get_type()
                if t == "HEARTBEAT":
                    self.addr[s] = addr
                elif t == "GLOBAL_POSITION_INT":
                    self.rel_alt_m[s] = m.relative_alt * 1e-3
                elif t == "COMMAND_ACK":
                    self.acked[(s, m.command)] = m.result

    def command(self, sysid: int, cmd: int, *p: float) -> None:
        params = list(p) + [0.0] * (7 - len(p))
        msg = self.encoder.command_long_encode(sysid, 1, cmd, 0, *params)
        self.sock.sendto(msg.pack(self.encoder), self.addr[sysid])

    def set_mode_guided(self, sysid: int) -> None:
        msg = self.encoder.set_mode_encode(sysid, 1, 4)
        self.sock.sendto(msg.pack(self.encoder), self.addr[sysid])

    def take_off_all(self, n: int, profile: str, timeout_s: float = 120.0) -> bool:
        """Arm every vehicle and take it off (ardupilot: GUIDED, 5 m; px4: Takeoff, 2.5 m)."""
        L = self.mavlink
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.drain()
            up = [s for s in range(1, n + 1) if self.rel_alt_m.get(s, 0.0) > 2.0]
            if len(up) == n:
                return True
            for s in range(1, n + 1):
                if s not in self.addr or s in up:
                    continue
                if profile == "ardupilot":
                    self.set_mode_guided(s)
                if self.acked.get((s, L.MAV_CMD_COMPONENT_ARM_DISARM)) != 0:
                    self.command(s, L.MAV_CMD_COMPONENT_ARM_DISARM, 1)
                elif self.acked.get((s, L.MAV_CMD_NAV_TAKEOFF)) != 0:
                    self.command(s, L.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan,
                                 5.0 if profile == "ardupilot" else math.nan)
            time.sleep(0.2)
        return False

    def close(self) -> None:
        self.sock.close()


def fleet_run(n: int, seconds: float, profile: str, hover: bool = False, processes: int = 1,
              sensors: str = "realistic") -> dict:
    """N vehicles at 1x for `seconds` of wall time after start-up, telemetry to one station
    (hover: every vehicle armed and hovering first); processes > 1 splits the fleet over
    that many `mavquad run --count` processes (--instance offsets: sysids stay 1..N), one
    per core.  The factor is the worst process's, the CPU their sum."""
    station = Station()
    port = station.port
    share = [n // processes + (1 if k < n % processes else 0) for k in range(processes)]
    procs = []
    first = 0
    for count in share:
        procs.append(RunProcess("--count", str(count), "--instance", str(first), "--profile", profile,
                                "--quiet", "--stats", "--link", f"udpout:127.0.0.1:{port}",
                                "--port-step", "0", "--sensors", sensors, banner_timeout_s=120))
        first += count
    try:
        for proc in procs:
            if not proc.alive():
                raise RuntimeError(proc.stderr)
        time.sleep(1.0)                              # past start-up
        flying = station.take_off_all(n, profile) if hover else None
        if hover and not flying:
            raise RuntimeError(f"not all {n} vehicles took off")
        time.sleep(1.0 if hover else 0.0)
        station.drain(decode=False)
        station.packets = 0
        c0, t0 = sum(cpu_s(p.proc.pid) for p in procs), time.monotonic()
        while time.monotonic() - t0 < seconds:
            station.drain(decode=False)
            time.sleep(0.005)
        c1, t1 = sum(cpu_s(p.proc.pid) for p in procs), time.monotonic()
        packets = station.packets
    finally:
        for proc in procs:
            proc.stop(signal.SIGINT, timeout_s=30)
        station.close()
    stats = []
    for proc in procs:
        for line in proc.stderr_lines:
            if line.startswith("{"):
                stats.append(json.loads(line))
    wall = t1 - t0
    return {"n": n, "factor": min((s.get("realtime_factor", 0.0) for s in stats), default=0.0),
            "slips": sum(s.get("slips", 0) for s in stats) if stats else None,
            "late_p99_us": max((s.get("late_p99_us", 0) for s in stats), default=None),
            "cpu_us_per_vehicle_s": 1e6 * (c1 - c0) / (wall * n),       # at 1x: vehicle s = wall s
            "cpu_share": (c1 - c0) / wall, "station_pkts_s": packets / wall}


def held(r: dict) -> bool:
    return r["factor"] >= 0.98 and not r["slips"]


def largest_held(lo: int, hi: int, seconds: float, profile: str, hover: bool,
                 processes: int = 1, sensors: str = "realistic") -> tuple[int, list]:
    """Bisection for the largest N held at 1x, given lo held and hi not."""
    tried = []
    while hi - lo > max(1, lo // 20):
        mid = (lo + hi) // 2
        r = fleet_run(mid, seconds, profile, hover, processes, sensors)
        tried.append(r)
        print(f"  N = {mid} ({sensors}): factor {r['factor']:.3f}, slips {r['slips']} "
              f"(load {os.getloadavg()[0]:.1f})", flush=True)
        lo, hi = (mid, hi) if held(r) else (lo, mid)
    return lo, tried


def physics_costs(counts=(1, 5, 10, 20, 30, 50, 100, 200), steps: int = 3000) -> list[tuple]:
    import numpy as np

    from firmware_sim.airframe import TABLE_3_1
    from firmware_sim.types import MotorCommand
    from mavquad.sim.fleet_physics import FleetPhysics
    from mavquad.sim.plant import Plant, hover_state

    class V:
        def __init__(self, k):
            self.plant = Plant(TABLE_3_1, rng=np.random.default_rng(k))
            self.plant.reset(hover_state(0.0, 0.0, 10.0))
            self.dt_s = 1e-3
            self.motor_command = MotorCommand(*([TABLE_3_1.hover_w_sq] * 4))

    out = []
    for n in counts:
        row = [n]
        for batch_min in (10**9, 1):                 # scalar, batched
            vs = [V(k) for k in range(n)]
            f = FleetPhysics(vs, batch_min=batch_min)
            t = time.perf_counter()
            for i in range(steps):
                if i % 3 == 0:                       # the 400 Hz attitude loop's new command
                    for v in vs:
                        v.motor_command = MotorCommand(*v.motor_command)
                f.step()
            row.append((time.perf_counter() - t) / steps / n * 1e6)
        out.append(tuple(row))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--counts", default="1,10,50,100")
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds measured per run")
    ap.add_argument("--profile", default="px4", choices=["px4", "ardupilot"])
    ap.add_argument("--no-search", action="store_true", help="skip the largest-N search")
    ap.add_argument("--processes", type=int, default=1,
                    help="split the fleet over this many processes (--instance offsets)")
    ap.add_argument("--hover", action="store_true",
                    help="every vehicle armed and hovering (else landed) while measured")
    ap.add_argument("--physics", action="store_true", help="only the plant's scalar/batch costs")
    ap.add_argument("--sensors", default="realistic", metavar="LIST",
                    help="what the fleet flies on: realistic (run's default), ideal, or a list "
                         "measured one after the other, e.g. ideal,realistic [realistic]")
    args = ap.parse_args()
    if args.physics:
        print("plant step per vehicle [us]: N, scalar, batched")
        for n, scalar, batched in physics_costs():
            print(f"  {n:4d}  {scalar:6.2f}  {batched:6.2f}")
        return
    counts = [int(c) for c in args.counts.split(",")]
    choices = [x.strip() for x in args.sensors.split(",") if x.strip()]
    if not choices or any(x not in ("ideal", "realistic") for x in choices):
        ap.error(f"--sensors {args.sensors!r}: ideal, realistic or a list of them")
    print(f"fleet at --speed 1 in {args.processes} process(es), "
          f"{'hovering' if args.hover else 'landed'}, profile {args.profile}, "
          f"sensors {' and '.join(choices)} (rows interleaved), default telemetry to one station, "
          f"{args.seconds:g} s measured per run (2 cores; numbers move with other load)")
    print("   N  sensors    factor  slips  late_p99_us  cpu_us/vehicle_s  cpu_share  station_pkts/s")
    results = {s: [] for s in choices}
    for n in counts:
        for sensors in choices:
            r = fleet_run(n, args.seconds, args.profile, args.hover, args.processes, sensors)
            results[sensors].append(r)
            print(f"{n:4d}  {sensors:9s}  {r['factor']:6.3f}  {r['slips']!s:>5}  {r['late_p99_us']!s:>11}  "
                  f"{r['cpu_us_per_vehicle_s']:16.0f}  {r['cpu_share']:9.2f}  {r['station_pkts_s']:14.0f}  "
                  f"(load {os.getloadavg()[0]:.1f})", flush=True)
    if args.no_search:
        return
    for sensors in choices:
        ok = [r["n"] for r in results[sensors] if held(r)]
        bad = [r["n"] for r in results[sensors] if not held(r)]
        if not bad:
            print(f"largest fleet held at 1x ({sensors}): at least {max(counts)} (every count held)")
            continue
        lo = max([n for n in ok if n < min(bad)], default=1)
        best, _ = largest_held(lo, min(bad), args.seconds, args.profile, args.hover, args.processes,
                               sensors)
        print(f"largest fleet held at 1x ({sensors}): {best} vehicles", flush=True)


if __name__ == "__main__":
    main()
