"""Cross-track error on straight legs in AUTO (issue 4's figure; target max < 0.5 m at 5 m/s).

The real Session in memory on vehicle time (lockstep, as tests/test_mission_auto.py flies):
a mission file loaded with --mission's loader, take-off to 10 m, a waypoint at the start
of the leg, LEG_M away and back again, LAND.  Still air.  For each speed (WP_SPD) it prints
the max and RMS horizontal distance of the true position (the plant's state, not the
estimate) from the straight line between the leg's ends while that leg is the current
item, the max altitude error there, and the vehicle time the whole mission took.

    /work/venv/bin/python tools/bench_mission.py [--leg 100] [--speeds 5,10] [--heading 30]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from firmware_sim import frames  # noqa: E402
from mavquad.session import Session  # noqa: E402

HOME = (47.397742, 8.545594, 488.0)
ALT_M = 10.0


def write_mission(path: str, leg_m: float, heading_deg: float) -> list[tuple[float, float]]:
    """Take-off, A (10 m east of home), B (leg_m further on the heading), A again, LAND.
    Returns the NED (n, e) of A and B."""
    h = math.radians(heading_deg)
    a = (0.0, 10.0)
    b = (a[0] + leg_m * math.cos(h), a[1] + leg_m * math.sin(h))
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]:.8f}\t{HOME[1]:.8f}\t{HOME[2]:f}\t1",
             f"1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t{ALT_M:f}\t1"]
    for seq, (n, e) in enumerate((a, b, a), start=2):
        lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
        hold = 2.0 if seq == 2 else 0.0           # settle at A before the first leg
        lines.append(f"{seq}\t0\t3\t16\t{hold:f}\t0\t0\t0\t{lat:.8f}\t{lon:.8f}\t{ALT_M:f}\t1")
    lines.append("5\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return [a, b]


def cross_track_m(p, a, b) -> float:
    """Horizontal distance of p from the line through a and b."""
    dn, de = b[0] - a[0], b[1] - a[1]
    return abs((p[0] - a[0]) * de - (p[1] - a[1]) * dn) / math.hypot(dn, de)


def fly(speed_m_s: float, leg_m: float, heading_deg: float, limit_s: float = 600.0) -> dict:
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "legs.waypoints")
        a, b = write_mission(path, leg_m, heading_deg)
        s = Session([], home=HOME, mission_path=path)
    c, v = s.commander, s.vehicle
    v.params.update({"WP_SPD": speed_m_s})
    while v.t_us < 1_000_000:                  # sensors and estimator up, as the tests do
        v.step()
        s.endpoint.poll(v.t_us)
    reason = c.set_mode("AUTO") or c.arm()
    if reason:
        raise SystemExit(f"cannot arm: {reason}")
    legs = {3: (a, b), 4: (b, a)}              # current item -> the leg flown towards it
    xte = {3: [], 4: []}
    alt_err = vmax = 0.0
    end = int(limit_s * 1e6)
    poll_us = 0
    while v.t_us < end:
        v.step()
        if v.t_us >= poll_us:                  # keep the endpoint's queues drained
            s.endpoint.poll(v.t_us)
            poll_us = v.t_us + 100_000
        cur = c.mission.current
        if cur in legs and c.mode == "AUTO":
            st = v.plant.state
            n, e, dn = frames.ned_from_paper(st[0], st[1], st[2])
            xte[cur].append(cross_track_m((n, e), *legs[cur]))
            alt_err = max(alt_err, abs(-dn - ALT_M))
            vmax = max(vmax, math.hypot(st[3], st[4]))
        if not c.armed and v.t_us > 5_000_000:
            break
    samples = xte[3] + xte[4]
    return {"speed": speed_m_s, "max": max(samples), "rms": math.sqrt(sum(x * x for x in samples) / len(samples)),
            "max_out": max(xte[3]), "max_back": max(xte[4]), "alt": alt_err, "vmax": vmax,
            "t_s": v.t_us / 1e6, "done": not c.armed, "mode": c.mode}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--leg", type=float, default=100.0, help="leg length [m]")
    ap.add_argument("--speeds", default="5,10", help="WP_SPD values [m/s], comma-separated")
    ap.add_argument("--heading", type=float, default=30.0, help="leg heading [deg from north]")
    args = ap.parse_args()
    print(f"straight legs of {args.leg:g} m each way on heading {args.heading:g} deg at {ALT_M:g} m, "
          "still air, AUTO, lockstep; cross-track of the true position while the leg is current")
    print(f"{'WP_SPD':>7} {'max xte m':>10} {'rms xte m':>10} {'max out':>8} {'max back':>9} "
          f"{'max alt err m':>14} {'peak m/s':>9} {'mission s':>10}")
    for speed in (float(x) for x in args.speeds.split(",")):
        r = fly(speed, args.leg, args.heading)
        end = "" if r["done"] else f"  (not finished: {r['mode']})"
        print(f"{speed:>7.1f} {r['max']:>10.3f} {r['rms']:>10.3f} {r['max_out']:>8.3f} {r['max_back']:>9.3f} "
              f"{r['alt']:>14.3f} {r['vmax']:>9.2f} {r['t_s']:>10.1f}{end}")


if __name__ == "__main__":
    main()
