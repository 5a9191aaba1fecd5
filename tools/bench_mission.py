"""Cross-track error on straight legs in AUTO (issue 4's figure; target max < 0.5 m at 5 m/s).

The real Session in memory on vehicle time (lockstep, as tests/test_mission_auto.py flies):
a mission file loaded with --mission's loader, take-off to 10 m, a waypoint at the start
of the leg, LEG_M away and back again, LAND.  Still air.  For each speed (WP_SPD) it prints
the max and RMS horizontal distance of the true position (the plant's state, not the
estimate) from the straight line between the leg's ends while that leg is the current
item, the max altitude error there, and the vehicle time the whole mission took.

Corners (AUTO's pass-through waypoints): a square of --side m at 10 m flown from home round
its four corners and on to the first again, waypoints with an acceptance radius of --radius
m and no hold (each corner flown through on an arc within half the radius), against the
same mission with --hold s at each waypoint (each corner a stop).  For each corner it prints
the closest approach of the true position to the waypoint and the min horizontal speed
within radius + 0.5 m of it (while that waypoint or the next is the current item), and the
medians over the corners, and the vehicle time from arming to the mission's end.

    /work/venv/bin/python tools/bench_mission.py [--leg 100] [--speeds 5,10] [--heading 30]
        [--side 40] [--radius 2] [--hold 1] [--only legs|corners]
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pymavlink.dialects.v20 import all as mavlink  # noqa: E402

from firmware_sim import frames  # noqa: E402
from mavquad.host.session import Session  # noqa: E402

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


def write_square(path: str, side_m: float, radius_m: float, hold_s: float) -> list[tuple[float, float]]:
    """Take-off, then the corners (side, 0), (side, side), (0, side), (0, 0) and (side, 0)
    again [NED n, e from home]: the first four are the square's corners (seq 2..5), the
    fifth the end.  Returns the NED (n, e) of the waypoints, seq 2 first."""
    pts = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0), (side_m, 0.0)]
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]:.8f}\t{HOME[1]:.8f}\t{HOME[2]:f}\t1",
             f"1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t{ALT_M:f}\t1"]
    for seq, (n, e) in enumerate(pts, start=2):
        lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
        lines.append(f"{seq}\t0\t3\t16\t{hold_s:f}\t{radius_m:f}\t0\t0\t{lat:.8f}\t{lon:.8f}\t{ALT_M:f}\t1")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return pts


def fly_square(speed_m_s: float, side_m: float, radius_m: float, hold_s: float,
               limit_s: float = 600.0) -> dict:
    """The square at WP_SPD speed_m_s: per corner (seq 2..5) the closest approach and the
    min speed near it, and the time from arming to MISSION_STATE_COMPLETE."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "square.waypoints")
        pts = write_square(path, side_m, radius_m, hold_s)
        s = Session([], home=HOME, mission_path=path)
    c, v = s.commander, s.vehicle
    v.params.update({"WP_SPD": speed_m_s})
    while v.t_us < 1_000_000:
        v.step()
        s.endpoint.poll(v.t_us)
    reason = c.set_mode("AUTO") or c.arm()
    if reason:
        raise SystemExit(f"cannot arm: {reason}")
    corners = {seq: pts[seq - 2] for seq in range(2, 6)}
    closest = {seq: math.inf for seq in corners}
    vmin = {seq: math.inf for seq in corners}
    t0, end, poll_us = v.t_us, v.t_us + int(limit_s * 1e6), 0
    done = False
    while v.t_us < end:
        v.step()
        if v.t_us >= poll_us:
            s.endpoint.poll(v.t_us)
            poll_us = v.t_us + 100_000
        if c.mission.state == mavlink.MISSION_STATE_COMPLETE:
            done = True
            break
        cur = c.mission.current
        st = v.plant.state
        n, e, _ = frames.ned_from_paper(st[0], st[1], st[2])
        for seq in (cur, cur - 1):            # the corner ahead, and the one just passed
            if seq in corners:
                dist = math.hypot(n - corners[seq][0], e - corners[seq][1])
                closest[seq] = min(closest[seq], dist)
                if dist < radius_m + 0.5:
                    vmin[seq] = min(vmin[seq], math.hypot(st[3], st[4]))
    return {"closest": [closest[q] for q in sorted(corners)], "vmin": [vmin[q] for q in sorted(corners)],
            "t_s": (v.t_us - t0) / 1e6, "done": done, "mode": c.mode}


def corners(args) -> None:
    print(f"\ncorners: a {args.side:g} m square at {ALT_M:g} m, 4 corners then the first again, "
          f"acceptance radius {args.radius:g} m; pass-through (hold 0) vs hold {args.hold:g} s; "
          "true position; medians over the 4 corners")
    print(f"{'WP_SPD':>7} {'mission':>12} {'closest m (per corner)':>30} {'med':>6} "
          f"{'min m/s (per corner)':>28} {'med':>6} {'time s':>8}")
    for speed in (float(x) for x in args.speeds.split(",")):
        rows = {}
        for name, hold in (("pass", 0.0), (f"hold {args.hold:g} s", args.hold)):
            r = rows[name] = fly_square(speed, args.side, args.radius, hold)
            end = "" if r["done"] else f"  (not finished: {r['mode']})"
            print(f"{speed:>7.1f} {name:>12} {' '.join(f'{x:6.3f}' for x in r['closest']):>30} "
                  f"{statistics.median(r['closest']):>6.3f} {' '.join(f'{x:6.2f}' for x in r['vmin']):>28} "
                  f"{statistics.median(r['vmin']):>6.2f} {r['t_s']:>8.1f}{end}")
        saved = rows[f"hold {args.hold:g} s"]["t_s"] - rows["pass"]["t_s"]
        print(f"{speed:>7.1f} {'saved':>12} {'':>30} {'':>6} {'':>28} {'':>6} {saved:>8.1f}"
              f"  ({saved / 4:.2f} s a corner)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--leg", type=float, default=100.0, help="leg length [m]")
    ap.add_argument("--speeds", default="5,10", help="WP_SPD values [m/s], comma-separated")
    ap.add_argument("--heading", type=float, default=30.0, help="leg heading [deg from north]")
    ap.add_argument("--side", type=float, default=40.0, help="corners: the square's side [m]")
    ap.add_argument("--radius", type=float, default=2.0, help="corners: waypoint acceptance radius [m]")
    ap.add_argument("--hold", type=float, default=1.0, help="corners: hold of the stopping mission [s]")
    ap.add_argument("--only", choices=("legs", "corners"), help="run one of the two figures")
    args = ap.parse_args()
    if args.only != "corners":
        legs(args)
    if args.only != "legs":
        corners(args)


def legs(args) -> None:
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
