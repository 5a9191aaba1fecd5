#!/usr/bin/env python3
"""What the vehicle does when a motor fails (figures printed, nothing asserted).

Through the lockstep connection (vehicle time; the same figures on any machine): take off
to 20 m in GUIDED (ardupilot) / Takeoff (px4), hover 15 s, then motor 1 (the front rotor)
at a thrust factor (SIM_ENGINE_FAIL=1 with SIM_ENGINE_MUL in the ardupilot profile,
MAV_CMD_INJECT_FAILURE motor off for 0 in px4), 20 s more.  Per factor: the outcome (holds,
or crashes: when, at what touchdown speed, how far from where it hovered), the worst
position and heading error while it held, the texts the autopilot sent, and whether it
ended armed.

Usage: python tools/bench_failures.py [--factors 1,0.8,0.7,0.6,0.5,0] [--profile ardupilot|px4|both]
"""
from __future__ import annotations

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pymavlink import mavutil  # noqa: E402

import mavquad  # noqa: E402

L = mavutil.mavlink
NAN = math.nan


def hover(profile: str):
    c = mavquad.connect(profile=profile, params={"SYS_FAILURE_EN": 1} if profile == "px4" else None)
    c.wait_heartbeat(timeout=2)
    c.advance(3)
    if profile == "ardupilot":
        c.set_mode("GUIDED")
        c.advance(0.2)
    c.arducopter_arm()
    c.advance(0.5)
    c.mav.command_long_send(1, 1, L.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, NAN, NAN, NAN,
                            20.0 if profile == "ardupilot" else 508.0)
    c.advance(15)
    return c


def fail_motor(c, profile: str, factor: float) -> None:
    if profile == "ardupilot":
        c.param_set_send("SIM_ENGINE_MUL", factor)
        c.param_set_send("SIM_ENGINE_FAIL", 1)
    elif factor == 0.0:
        c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, L.FAILURE_UNIT_SYSTEM_MOTOR,
                                L.FAILURE_TYPE_OFF, 1, 0, 0, 0, 0)
    else:                       # PX4 has no partial motor failure: the SIM_* parameter
        c.param_set_send("SIM_ENGINE_MUL", factor)
        c.param_set_send("SIM_ENGINE_FAIL", 1)


def run(profile: str, factor: float) -> dict:
    c = hover(profile)
    t0 = c.time_s
    start = c.truth
    yaw0 = start.attitude_rad[2]
    fail_motor(c, profile, factor)
    texts, worst_m, worst_yaw_deg = [], 0.0, 0.0
    crash_t = None
    plant = c._session.plant
    while c.time_s - t0 < 20.0:
        for m in c.advance(0.1):
            if m.get_type() == "STATUSTEXT":
                texts.append(f"{c.time_s - t0:.1f} s {m.text}")
        t = c.truth
        if plant.crashed:
            crash_t = crash_t if crash_t is not None else c.time_s - t0
            continue
        worst_m = max(worst_m, math.dist(t.position_ned_m, start.position_ned_m))
        dyaw = math.degrees(math.atan2(math.sin(t.attitude_rad[2] - yaw0), math.cos(t.attitude_rad[2] - yaw0)))
        worst_yaw_deg = max(worst_yaw_deg, abs(dyaw))
    end = c.truth
    out = {"factor": factor, "crashed": plant.crashed, "crash_after_s": crash_t,
           "crash": plant.crash_reason, "worst_m": worst_m, "worst_yaw_deg": worst_yaw_deg,
           "end_from_hover_m": math.dist(end.position_ned_m[:2], start.position_ned_m[:2]),
           "armed": c._session.commander.armed, "texts": texts}
    c.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--factors", default="1,0.8,0.7,0.6,0.5,0")
    ap.add_argument("--profile", default="both", choices=["ardupilot", "px4", "both"])
    args = ap.parse_args()
    profiles = ["ardupilot", "px4"] if args.profile == "both" else [args.profile]
    print("motor 1 (front) at a thrust factor after 15 s hovering at 20 m, 20 s observed (vehicle time)")
    for profile in profiles:
        print(f"\n{profile}:")
        print("  factor  outcome                                  worst err  yaw err  armed  texts")
        for f in (float(v) for v in args.factors.split(",")):
            r = run(profile, f)
            if r["crashed"]:
                what = (f"crash after {r['crash_after_s']:.1f} s ({r['crash']}), "
                        f"{r['end_from_hover_m']:.0f} m away")
            else:
                what = "holds"
            print(f"  {f:6.2f}  {what:40s} {r['worst_m']:7.2f} m {r['worst_yaw_deg']:6.1f}  "
                  f"{str(r['armed']):5s}  {'; '.join(r['texts'][:3])}")


if __name__ == "__main__":
    main()
