"""Benchmark of mavquad's Python API (issue 12):

1. a 60 s flight through the lockstep connection (mavquad.connect): take-off to 10 m,
   goto 30 m north / 20 m east, land, on the ground until 60 s of vehicle time; wall time,
   CPU time and the real-time factor; twice with the same seed, to show the bytes match;
2. with --vehicle: the first HEARTBEAT of `mavquad.Vehicle()` (a `mavquad run` child)
   after the constructor was called, and the time until the context manager returns.

The vehicles fly on `--sensors realistic` (connect()'s and run's default: the sensor models
and the estimator), or on what --sensors says.

    python tools/bench_lockstep.py [--repeat N] [--profile ardupilot|px4] [--vehicle]
                                   [--sensors realistic|ideal]
"""
from __future__ import annotations

import argparse
import hashlib
import statistics
import sys
import time

from pymavlink import mavutil

import mavquad

POS_ONLY = 0b110111111000


def flight(profile: str, seed: int, sensors: str = "realistic") -> tuple[float, float, float, str, dict]:
    """(wall s, cpu s, vehicle s, sha256 of every byte received, events [vehicle s])."""
    w0, c0 = time.perf_counter(), time.process_time()
    c = mavquad.connect(profile=profile, seed=seed, sensors=sensors)
    digest = hashlib.sha256()
    orig = c.recv

    def recv(n=None):
        data = orig(n)
        digest.update(data)
        return data
    c.recv = recv
    ev = {}
    try:
        c.wait_heartbeat(timeout=5)
        c.advance(2.0)
        c.set_mode("GUIDED")
        c.arducopter_arm()
        c.recv_match(type="HEARTBEAT", condition="HEARTBEAT.base_mode & 128", blocking=True, timeout=5)
        ev["armed"] = round(c.time_s, 3)
        c.mav.command_long_send(c.target_system, c.target_component,
                                mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 10.0)
        c.recv_match(type="GLOBAL_POSITION_INT", condition="GLOBAL_POSITION_INT.relative_alt > 9700",
                     blocking=True, timeout=30)
        ev["at 10 m"] = round(c.time_s, 3)
        c.mav.set_position_target_local_ned_send(0, c.target_system, c.target_component,
                                                 mavutil.mavlink.MAV_FRAME_LOCAL_NED, POS_ONLY,
                                                 30.0, 20.0, -10.0, 0, 0, 0, 0, 0, 0, 0, 0)
        c.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=40,
                     condition="abs(LOCAL_POSITION_NED.x - 30) < 0.5 and abs(LOCAL_POSITION_NED.y - 20) < 0.5")
        ev["at goal"] = round(c.time_s, 3)
        c.set_mode("LAND")
        c.recv_match(type="HEARTBEAT", condition="not HEARTBEAT.base_mode & 128", blocking=True, timeout=40)
        ev["disarmed"] = round(c.time_s, 3)
        t = c.truth
        ev["landed at N,E"] = (round(t.position_ned_m[0], 2), round(t.position_ned_m[1], 2))
        c.advance(max(0.0, 60.0 - c.time_s))
        vehicle_s = c.time_s
    finally:
        c.close()
    return time.perf_counter() - w0, time.process_time() - c0, vehicle_s, digest.hexdigest(), ev


def first_heartbeat(profile: str, sensors: str = "realistic") -> tuple[float, float]:
    """(s to the first HEARTBEAT read by a pymavlink client, s for Vehicle() to return)."""
    t0 = time.perf_counter()
    with mavquad.Vehicle(profile=profile, sensors=sensors) as v:
        t_ready = time.perf_counter() - t0
        c = mavutil.mavlink_connection(v.connection_string("pymavlink"), source_system=255)
        try:
            c.wait_heartbeat(timeout=10)
            t_hb = time.perf_counter() - t0
        finally:
            c.close()
    return t_hb, t_ready


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", default="ardupilot", choices=["ardupilot", "px4"])
    ap.add_argument("--vehicle", action="store_true", help="also time Vehicle()'s first heartbeat")
    ap.add_argument("--sensors", default="realistic", choices=["realistic", "ideal"],
                    help="what the vehicles fly on [realistic: connect()'s and run's default]")
    args = ap.parse_args(argv)
    walls, cpus, digests = [], [], set()
    print(f"lockstep flight, profile {args.profile}, sensors {args.sensors}: take-off 10 m, goto (30, 20), land, "
          "to 60 s of vehicle time")
    for i in range(args.repeat):
        wall, cpu, vs, digest, ev = flight(args.profile, seed=1, sensors=args.sensors)
        walls.append(wall)
        cpus.append(cpu)
        digests.add(digest)
        print(f"  run {i + 1}: vehicle {vs:.1f} s, wall {wall:.2f} s, cpu {cpu:.2f} s, "
              f"real-time factor {vs / wall:.1f}x (per CPU second {vs / cpu:.1f}x); events {ev}; bytes sha256 {digest[:16]}")
    med = statistics.median(walls)
    print(f"median wall {med:.2f} s: {60.0 / med:.1f}x real time "
          f"({60.0 / statistics.median(cpus):.1f}x per CPU second); "
          f"{'identical bytes in every run' if len(digests) == 1 else 'BYTES DIFFER between runs'}")
    if args.vehicle:
        hbs, readies = [], []
        for _ in range(args.repeat):
            hb, ready = first_heartbeat(args.profile, args.sensors)
            hbs.append(hb)
            readies.append(ready)
        # the vehicle heartbeats at 1 Hz of vehicle time from t = 0: a client that connects
        # after the first one waits for the second (1 s at speed 1)
        print(f"Vehicle(): returned after {statistics.median(readies) * 1e3:.0f} ms (median of "
              f"{args.repeat}), first HEARTBEAT read after {statistics.median(hbs) * 1e3:.0f} ms "
              f"(min {min(hbs) * 1e3:.0f}, max {max(hbs) * 1e3:.0f})")
    return 0 if len(digests) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
