#!/usr/bin/env python3
"""Benchmark of the flight-stack core (prints figures; asserts nothing).

  python tools/bench.py                 # everything, with a 30 s real-time run
  python tools/bench.py --realtime-s 5  # shorter real-time run
  python tools/bench.py --skip-realtime

Figures: the cost of one physics step (eq. 36 RK4 + rotors), of one position and one
attitude controller step, the real-time factor of the whole loop at the default rates
(physics 1000 Hz, attitude 400 Hz, position 50 Hz) as fast as possible (vehicle seconds per
wall second), the batch simulator's vehicle-steps per second at 1,000 vehicles, and at 1x
real time: tick lateness p50/p99/max, drift and CPU use.  MAVLink figures:
tools/bench_mavlink.py; the batch alone: tools/bench_batch.py.
Medians of repeated runs in one process; the machine is shared, so compare ratios.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from firmware_sim.firmware import FixedSetpoint  # noqa: E402
from firmware_sim.types import AttitudeSetpoint, PositionSetpoint  # noqa: E402
from mavquad.host.clock import LockstepClock, RealTimeClock, prepare_realtime  # noqa: E402
from mavquad.sim.plant import hover_state  # noqa: E402
from mavquad.host.scheduler import Scheduler  # noqa: E402
from mavquad.sim.vehicle import build_vehicle  # noqa: E402

STEP_SP = PositionSetpoint(x_m=1.0, y_m=-1.0, z_m=11.0, psi_rad=-math.radians(30))


def per_call_us(fn, n: int, repeats: int = 5) -> float:
    """Median over `repeats` of the mean cost of fn() over n calls [us]."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        times.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(times)


def new_vehicle(model: str = "full"):
    v = build_vehicle(FixedSetpoint(STEP_SP), model=model)
    v.plant.reset(hover_state(0, 0, 10))
    return v


def bench_components() -> dict[str, float]:
    v = new_vehicle()
    plant, cascade = v.plant, v.firmware.cascade
    cmd = v.motor_command = v.firmware.update(v.sample(), 0)
    est = plant.estimate()
    att_sp = AttitudeSetpoint(0.05, -0.05, 0.1, 0.0, 14.6)
    out = {}
    for model in ("full", "simplified"):
        p = new_vehicle(model).plant
        out[f"physics step, {model} model [us]"] = per_call_us(lambda: p.step(cmd, 0.001), 20000)
    out["position controller step, eq. 44-45 [us]"] = per_call_us(
        lambda: cascade.position_step(est, STEP_SP, 0.02), 20000)
    out["attitude controller + mixer step, eq. 46-47, 41 [us]"] = per_call_us(
        lambda: cascade.attitude_step(est, att_sp, 0.0025), 20000)
    out["sensor sample [us]"] = per_call_us(v.sample, 20000)
    return out


def bench_rtf(vehicle_s: float = 10.0, repeats: int = 3) -> float:
    """Real-time factor of the whole loop, lockstep (as fast as possible)."""
    factors = []
    for _ in range(repeats):
        v = new_vehicle()
        sched = Scheduler(v, LockstepClock())
        t0 = time.perf_counter()
        sched.run_until(int(vehicle_s * 1e6))
        factors.append(vehicle_s / (time.perf_counter() - t0))
    return statistics.median(factors)


def bench_realtime(seconds: float, speed: float = 1.0) -> dict[str, float]:
    v = new_vehicle()
    clock = RealTimeClock(speed, period_us=v.period_us, history=int(seconds * 1000 * speed) + 10)
    sched = Scheduler(v, clock)
    prepare_realtime()
    wall0, cpu0 = time.monotonic(), time.process_time()
    sched.run_until(int(seconds * 1e6))
    wall, cpu = time.monotonic() - wall0, time.process_time() - cpu0
    late = sorted(clock.lateness_us)
    n = len(late)
    # drift: how far the last tick ran from its deadline, against the first ticks'
    first = statistics.median(list(clock.lateness_us)[:1000])
    last = statistics.median(list(clock.lateness_us)[-1000:])
    return {"ticks": n,
            "lateness p50 [us]": late[n // 2],
            "lateness p99 [us]": late[int(n * 0.99)],
            "lateness max [us]": late[-1],
            "overruns (> 1 period late)": clock.overruns,
            "drift, last 1000 vs first 1000 ticks [us]": last - first,
            "wall time - vehicle time [ms]": (wall - seconds / speed) * 1e3,
            "CPU use [% of one core]": 100.0 * cpu / wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--realtime-s", type=float, default=30.0, help="length of the 1x run [s]")
    ap.add_argument("--skip-realtime", action="store_true")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores")
    print("== component costs (median of 5 x 20,000 calls)")
    for k, val in bench_components().items():
        print(f"  {k:<52} {val:8.2f}")
    rtf = bench_rtf()
    print("== whole loop, default rates (physics 1000 Hz, attitude 400 Hz, position 50 Hz)")
    print(f"  real-time factor as fast as possible (median of 3 x 10 s)   {rtf:8.1f} x")
    print(f"  cost per physics tick incl. firmware                        {1e3 / rtf:8.2f} us")
    from mavquad.sim.batch import benchmark
    rate = benchmark(1000, 2.0)
    print("== batch simulator (numpy, eq. 36, the cascade in array form)")
    print(f"  1,000 vehicles                                              {rate / 1e6:8.2f} M vehicle-steps/s")
    if not args.skip_realtime:
        print(f"== real time at 1x for {args.realtime_s:g} s")
        for k, val in bench_realtime(args.realtime_s).items():
            print(f"  {k:<52} {val:10.1f}")


if __name__ == "__main__":
    main()
