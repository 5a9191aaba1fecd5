#!/usr/bin/env python3
"""What the vehicle does when a motor fails (figures printed, nothing asserted).

Through the lockstep connection (vehicle time; the same figures on any machine): take off
to 20 m in GUIDED (ardupilot) / Takeoff (px4), hover 15 s, then motor 1 (the front rotor)
at a thrust factor (SIM_ENGINE_FAIL=1 with SIM_ENGINE_MUL in the ardupilot profile,
MAV_CMD_INJECT_FAILURE motor off for 0 in px4), 20 s more.  Per factor: the outcome (holds,
or crashes: when, at what touchdown speed, how far from where it hovered), the worst
position and heading error while it held, the texts the autopilot sent, and whether it
ended armed.

With --sensors (realistic sensors, seed 1): hover at 20 m in GUIDED (ardupilot) /
Takeoff-then-Hold (px4) for 15 s after the estimator settled, then one sensor fault
(px4: MAV_CMD_INJECT_FAILURE unit x type with SYS_FAILURE_EN 1; ardupilot, which has no
such command: the same fault set on the simulator's sensor model, what its SIM_*
parameters set for off), 30 s observed.  Per fault: the first text and when, the first mode change (a
failsafe) and when, the worst true horizontal and vertical distance from the hover point
and the estimator's worst error against the truth over the 30 s, whether it crashed.

Usage: python tools/bench_failures.py [--factors 1,0.8,0.7,0.6,0.5,0] [--profile ardupilot|px4|both]
       python tools/bench_failures.py --sensors [--units gps,baro] [--types stuck,wrong] [--profile ...]
"""
from __future__ import annotations

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pymavlink import mavutil  # noqa: E402

import mavquad  # noqa: E402
from mavquad.sim.sensors.faults import UNIT_FIELDS  # noqa: E402

L = mavutil.mavlink
NAN = math.nan


def hover(profile: str, sensors: str = "ideal", params: dict | None = None, boot_s: float = 3.0):
    """Armed and hovering at 20 m after take-off (realistic sensors: seed 1, a longer boot
    for the estimator)."""
    p = {"SYS_FAILURE_EN": 1} if profile == "px4" else {}
    p.update(params or {})
    c = mavquad.connect(profile=profile, sensors=sensors, params=p or None,
                        **({"seed": 1} if sensors == "realistic" else {}))
    c.wait_heartbeat(timeout=2)
    c.advance(boot_s)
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


UNITS = {"gyro": L.FAILURE_UNIT_SENSOR_GYRO, "accel": L.FAILURE_UNIT_SENSOR_ACCEL,
         "mag": L.FAILURE_UNIT_SENSOR_MAG, "baro": L.FAILURE_UNIT_SENSOR_BARO,
         "gps": L.FAILURE_UNIT_SENSOR_GPS}
TYPES = {"off": L.FAILURE_TYPE_OFF, "stuck": L.FAILURE_TYPE_STUCK, "garbage": L.FAILURE_TYPE_GARBAGE,
         "wrong": L.FAILURE_TYPE_WRONG, "slow": L.FAILURE_TYPE_SLOW, "delayed": L.FAILURE_TYPE_DELAYED,
         "intermittent": L.FAILURE_TYPE_INTERMITTENT}


def run_sensor(profile: str, unit: str, kind: str, observe_s: float = 30.0, sim_params=None) -> dict:
    """One sensor fault at 20 m: what the vehicle says and does (vehicle time)."""
    c = hover(profile, sensors="realistic", boot_s=5.0)
    s = c._session
    t0 = c.time_s
    start = c.truth.position_ned_m
    mode0 = s.autopilot.commander.mode
    if sim_params:
        for name, value in sim_params.items():
            c.param_set_send(name, value)
    elif profile == "px4":
        c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, UNITS[unit], TYPES[kind], 0, 0, 0, 0, 0)
    else:                   # ArduPilot has no MAV_CMD_INJECT_FAILURE: the simulator's own fault field
        model, attr = UNIT_FIELDS[unit]
        setattr(s.vehicle.sensors.units[model], attr, kind)
    texts, mode_t, mode = [], None, mode0
    worst_h = worst_v = est_h = est_v = yaw = 0.0
    psi0 = s.plant.state[8]
    crash_t = None
    fw = s.autopilot.firmware
    while c.time_s - t0 < observe_s:
        for m in c.advance(0.1):
            if m.get_type() == "STATUSTEXT" and m.text:
                texts.append((c.time_s - t0, m.text))
        now_mode = s.autopilot.commander.mode
        if mode_t is None and now_mode != mode0:
            mode_t, mode = c.time_s - t0, now_mode
        if s.plant.crashed:
            crash_t = crash_t if crash_t is not None else c.time_s - t0
            continue
        t = c.truth.position_ned_m
        worst_h = max(worst_h, math.hypot(t[0] - start[0], t[1] - start[1]))
        worst_v = max(worst_v, abs(t[2] - start[2]))
        e = fw.last_sample.estimate if fw.last_sample is not None else None
        if e is not None and math.isfinite(e.x_m):
            tx, ty, tz = s.plant.state[0], s.plant.state[1], s.plant.state[2]
            est_h = max(est_h, math.hypot(e.x_m - tx, e.y_m - ty))
            est_v = max(est_v, abs(e.z_m - tz))
        yaw = max(yaw, abs(math.degrees(math.atan2(math.sin(s.plant.state[8] - psi0), math.cos(s.plant.state[8] - psi0)))))
    out = {"profile": profile, "unit": unit, "kind": kind, "texts": texts, "mode_t": mode_t, "mode": mode,
           "worst_h": worst_h, "worst_v": worst_v, "yaw": yaw, "est_h": est_h, "est_v": est_v, "crash_t": crash_t,
           "crash": s.plant.crash_reason}
    c.close()
    return out


def sensor_table(profiles, units, kinds) -> None:
    print("one sensor fault after hovering at 20 m, 30 s observed (vehicle time; seed 1)")
    for profile in profiles:
        print(f"\n{profile}:")
        print("  fault               failsafe          true err h / v   yaw    est err h / v    crash    first texts")
        for unit in units:
            for kind in kinds:
                r = run_sensor(profile, unit, kind)
                fs = f"{r['mode']} {r['mode_t']:.1f} s" if r["mode_t"] is not None else "-"
                crash = f"{r['crash_t']:.1f} s" if r["crash_t"] is not None else "-"
                said = "; ".join(f"{t:.1f} s {x}" for t, x in r["texts"][:3])
                print(f"  {unit + ' ' + kind:18s}  {fs:16s} {r['worst_h']:6.1f} / {r['worst_v']:5.1f} m"
                      f" {r['yaw']:4.0f} deg"
                      f"  {r['est_h']:6.1f} / {r['est_v']:5.1f} m  {crash:7s}  {said}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--factors", default="1,0.8,0.7,0.6,0.5,0")
    ap.add_argument("--profile", default="both", choices=["ardupilot", "px4", "both"])
    ap.add_argument("--sensors", action="store_true", help="sensor faults (realistic sensors) instead of motors")
    ap.add_argument("--units", default=",".join(UNITS))
    ap.add_argument("--types", default=",".join(TYPES))
    args = ap.parse_args()
    profiles = ["ardupilot", "px4"] if args.profile == "both" else [args.profile]
    if args.sensors:
        sensor_table(profiles, args.units.split(","), args.types.split(","))
        return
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
