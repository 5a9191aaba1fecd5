#!/usr/bin/env python3
"""Figures of the sensors and the estimator (issue 11), printed, nothing asserted:

1. hover at 10 m for --hover-s (after `sim`'s 3 s boot and settling): true position error
   (RMS, max) and true tilt from level, ideal sensors against realistic (default noise),
   and the estimator's errors;
2. the estimator against the truth (position, velocity, attitude RMS and max) in the
   standard step (1, 1, -1 m, 30 deg yaw) and in a 4-waypoint mission (a square of --side m
   at 10 m in AUTO, `mavquad run`'s Session in memory, armed when the estimator allows);
3. the tuned gains' standard step with noise: settling and overshoot per degree of
   freedom (the standard 2 cm / 0.5 deg band, and the band the noise allows: the largest
   true position error of section 1's hovers, 2 deg in yaw);
4. the cost: sim flat out (vehicle seconds per wall second) hovering, ideal and realistic,
   and the sensors + estimator per control tick.  MAVLink run's factor: tools/bench_mavlink.py.

Usage: .venv/bin/python tools/bench_sensors.py [--seeds 3] [--hover-s 30] [--side 20]
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from firmware_sim import frames  # noqa: E402
from firmware_sim.firmware import FixedSetpoint  # noqa: E402
from firmware_sim.types import PositionSetpoint  # noqa: E402
from mavquad.experiments.step import DOFS, run_step, settle  # noqa: E402
from mavquad.experiments.tune import STANDARD_STEP  # noqa: E402
from mavquad.host.session import Session  # noqa: E402
from mavquad.sim.plant import hover_state  # noqa: E402
from mavquad.sim.vehicle import build_vehicle  # noqa: E402

HOME = (47.397742, 8.545594, 488.0)
DEG = math.degrees(1.0)


def rms(xs) -> float:
    xs = np.asarray(xs, dtype=float)
    return float(np.sqrt(np.mean(xs * xs)))


class ErrorLog:
    """Estimator minus truth, sampled: position [m], velocity [m/s], attitude [rad]."""

    def __init__(self):
        self.pos, self.vel, self.tilt, self.yaw = [], [], [], []

    def add(self, s, e):
        self.pos.append(math.dist(s[:3], e[:3]))
        self.vel.append(math.dist(s[3:6], e[3:6]))
        self.tilt.append(max(abs(e[6] - s[6]), abs(e[7] - s[7])))
        self.yaw.append(abs(frames.wrap_pi(e[8] - s[8])))

    def line(self, label: str) -> str:
        return (f"{label:<28} pos {rms(self.pos):.3f} / {max(self.pos):.3f} m   vel {rms(self.vel):.3f} / "
                f"{max(self.vel):.3f} m/s   tilt {rms(self.tilt) * DEG:.2f} / {max(self.tilt) * DEG:.2f} deg   "
                f"yaw {rms(self.yaw) * DEG:.2f} / {max(self.yaw) * DEG:.2f} deg  (RMS / max)")


def hover(sensors: str, seed: int, duration_s: float):
    sp = PositionSetpoint(x_m=0.0, y_m=0.0, z_m=10.0, psi_rad=0.0)
    v = build_vehicle(FixedSetpoint(sp), sensors=sensors, seed=seed)
    v.plant.reset(hover_state(0, 0, 10))
    settle(v, hover_state(0, 0, 10))                 # boots at rest, as `sim` does
    err, tilt, est = [], [], ErrorLog()
    while v.t_us < (duration_s + 3.0) * 1e6:
        v.step()
        if v.t_us % 10_000 == 0 and v.t_us >= 3_000_000:       # after 3 s of settling
            s = v.plant.state
            err.append(math.dist(s[:3], (0.0, 0.0, 10.0)))
            tilt.append(math.acos(min(1.0, math.cos(s[6]) * math.cos(s[7]))))
            est.add(s, v.firmware.last_sample.estimate)
    return err, tilt, est


def square_mission(side_m: float, seed: int):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "square.waypoints")
        pts = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
        lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]:.8f}\t{HOME[1]:.8f}\t{HOME[2]:f}\t1",
                 "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10.000000\t1"]
        for seq, (n, e) in enumerate(pts, start=2):
            lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
            lines.append(f"{seq}\t0\t3\t16\t0\t1\t0\t0\t{lat:.8f}\t{lon:.8f}\t10.000000\t1")
        lines.append("6\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1")
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")
        s = Session([], home=HOME, mission_path=path, sensors="realistic", seed=seed)
    c, v = s.commander, s.vehicle
    v.params.update({"AUTO_OPTIONS": 1})            # arm in AUTO (ArduCopter's bit 0)
    armed_at = None
    est = ErrorLog()
    while v.t_us < 300_000_000:
        v.step()
        if v.t_us % 100_000 == 0:
            s.endpoint.poll(v.t_us)
            if armed_at is None and c.prearm_reason() is None:
                reason = c.set_mode("AUTO") or c.arm()
                if reason is None:
                    armed_at = v.t_us
        if armed_at is not None and v.t_us % 10_000 == 0 and not c.land_detector.landed:
            est.add(v.plant.state, s.autopilot.firmware.last_sample.estimate)
        if armed_at is not None and not c.armed and v.t_us > armed_at + 5_000_000:
            break
    return est, armed_at, v.t_us


def settle_s(t, err, band):
    out = np.nonzero(np.abs(err) > band)[0]
    if len(out) == 0:
        return 0.0
    if out[-1] == len(err) - 1:
        return math.nan
    return float(t[out[-1] + 1])


def step_table(seed: int, band_m: float, band_rad: float):
    to, yaw = STANDARD_STEP
    rows = {}
    for sensors in ("ideal", "realistic"):
        r = run_step(to, yaw, duration_s=8.0, sensors=sensors, seed=seed)
        t = r.log.column("t_s")
        targets = {"north_m": to[0], "east_m": to[1], "down_m": to[2], "roll_rad": 0.0,
                   "pitch_rad": 0.0, "yaw_rad": yaw}
        for name, col, angle in DOFS:
            m = r.metrics[name]
            e = r.log.column(col) - targets[col]
            if angle:
                e = (e + math.pi) % (2 * math.pi) - math.pi
            rows[(sensors, name)] = (m, settle_s(t, e, band_rad if angle else band_m))
        if sensors == "realistic":
            est = ErrorLog()
            cols = [r.log.column(c) for c in ("north_m", "east_m", "down_m", "vn_m_s", "ve_m_s", "vd_m_s",
                                              "roll_rad", "pitch_rad", "yaw_rad")]
            ecols = [r.log.column("est_" + c) for c in ("north_m", "east_m", "down_m", "vn_m_s", "ve_m_s",
                                                        "vd_m_s", "roll_rad", "pitch_rad", "yaw_rad")]
            for k in range(len(t)):
                est.add([c[k] for c in cols], [c[k] for c in ecols])
    return rows, est


def sim_factor(sensors: str, seconds: float = 20.0) -> float:
    sp = PositionSetpoint(x_m=0.0, y_m=0.0, z_m=10.0, psi_rad=0.0)
    v = build_vehicle(FixedSetpoint(sp), sensors=sensors, seed=1)
    v.plant.reset(hover_state(0, 0, 10))
    t0 = time.perf_counter()
    while v.t_us < seconds * 1e6:
        v.step()
    return seconds / (time.perf_counter() - t0)


def tick_cost(n: int = 4000) -> tuple[float, float]:
    """Median cost [us] of one sensor read and one estimator update, hovering."""
    sp = PositionSetpoint(x_m=0.0, y_m=0.0, z_m=10.0, psi_rad=0.0)
    v = build_vehicle(FixedSetpoint(sp), sensors="realistic", seed=1)
    v.plant.reset(hover_state(0, 0, 10))
    settle(v, hover_state(0, 0, 10))
    est, suite = v.firmware.estimator, v.sensors
    reads, updates = [], []
    for _ in range(5):
        t = v.t_us
        t0 = time.perf_counter()
        raws = []
        for k in range(n):
            raws.append(suite.read(t + 2500 * (k + 1), v.plant))
        t1 = time.perf_counter()
        for k, raw in enumerate(raws):
            est.update(raw, t + 2500 * (k + 1))
        t2 = time.perf_counter()
        reads.append((t1 - t0) / n * 1e6)
        updates.append((t2 - t1) / n * 1e6)
        v.t_us = t + 2500 * n
    return statistics.median(reads), statistics.median(updates)


def ekf_prediction_us(n: int = 5000) -> float:
    """Median cost [us] of one 24 x 24 covariance prediction in numpy (the alternative's
    floor: the full EKF also needs its fusions, the state prediction and the output
    predictor on top)."""
    rng = np.random.default_rng(0)
    F = np.eye(24) + 1e-3 * rng.random((24, 24))
    Q = 1e-6 * np.eye(24)
    out = []
    for _ in range(5):
        P = np.eye(24)
        t0 = time.perf_counter()
        for _ in range(n):
            P = F @ P @ F.T + Q
        out.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--hover-s", type=float, default=30.0)
    ap.add_argument("--side", type=float, default=20.0)
    args = ap.parse_args()
    seeds = list(range(1, args.seeds + 1))

    print(f"1. hover at 10 m, {args.hover_s:g} s after 3 s, seeds {seeds}: true position error, true tilt")
    noise = []          # each realistic hover's max true position error
    for sensors in ("ideal", "realistic"):
        for seed in seeds if sensors == "realistic" else seeds[:1]:
            err, tilt, est = hover(sensors, seed, args.hover_s)
            print(f"   {sensors:<9} seed {seed}: position {rms(err):.3f} RMS / {max(err):.3f} max m, "
                  f"tilt {rms(tilt) * DEG:.2f} RMS / {max(tilt) * DEG:.2f} max deg")
            if sensors == "realistic":
                print("     " + est.line("estimator - truth"))
                noise.append(max(err))
    band_m = max(noise)           # where the noise alone keeps the hovering vehicle

    print("2. estimator - truth")
    band_rad = math.radians(2.0)  # the hover's yaw estimate error is up to 1.6 deg
    tables = {}
    for seed in seeds:
        rows, est = step_table(seed, band_m, band_rad)
        tables[seed] = rows
        print("   " + est.line(f"standard step, seed {seed}"))
    for seed in seeds:
        est, armed_at, end = square_mission(args.side, seed)
        print("   " + est.line(f"{args.side:g} m square, seed {seed}") +
              f"  armed at {armed_at / 1e6:.1f} s, mission over at {end / 1e6:.1f} s")

    print(f"3. the tuned gains' standard step (1, 1, -1 m, 30 deg), 8 s: settling in the standard band "
          f"(2 cm / 0.5 deg) | in +-{band_m:.2f} m / +-2 deg (the largest hover error with noise), overshoot")
    for seed in seeds:
        for sensors in ("ideal", "realistic"):
            if sensors == "ideal" and seed != seeds[0]:
                continue
            parts = []
            for name, _, angle in DOFS:
                if name in ("roll", "pitch"):
                    continue
                m, wide = tables[seed][(sensors, name)]
                st = "never" if math.isnan(m.settling_time_s) else f"{m.settling_time_s:.2f}"
                wd = "never" if math.isnan(wide) else f"{wide:.2f}"
                parts.append(f"{name} {st} | {wd} s, {m.overshoot_pct:.1f} %")
            print(f"   {sensors:<9} seed {seed}: " + "; ".join(parts))

    print("4. cost: `sim` flat out hovering (vehicle s per wall s), median of 3")
    for sensors in ("ideal", "realistic"):
        f = statistics.median(sim_factor(sensors) for _ in range(3))
        print(f"   {sensors:<9} {f:.1f}x")
    read_us, est_us = tick_cost()
    print(f"   per control tick (400 Hz): sensors read {read_us:.1f} us, estimator update {est_us:.1f} us "
          f"= {(read_us + est_us) * 400 / 1000:.1f} ms per vehicle second")
    print(f"   for scale: one covariance prediction F P F^T + Q of a 24-state EKF (EKF2's size) in "
          f"numpy: {ekf_prediction_us():.1f} us")


if __name__ == "__main__":
    main()
