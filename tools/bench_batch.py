#!/usr/bin/env python3
"""Batch simulator throughput: vehicle-steps (physics ticks x vehicles) per wall second,
the whole loop (cascade at 400/50 Hz, plant at 1 kHz, 100 Hz log), beside a bare numpy RK4
of the same model (mavquad.sim.model, no controller) measured the same way, so that a loaded
machine shows as such.  `mavquad.sim.batch.benchmark` is the function tools/bench.py can call.

    python tools/bench_batch.py [--vehicles 1000] [--seconds 2]
"""
import argparse
import time

import numpy as np

from firmware_sim.airframe import TABLE_3_1
from mavquad.sim.batch import _constants, benchmark, rk4_stacked
from mavquad.sim.model import derivatives_full, rk4_step, rotor_inputs


def bare_rk4(n: int, steps: int, stacked: bool) -> float:
    c = _constants([TABLE_3_1] * n)
    w = np.full(n, TABLE_3_1.hover_w_sq ** 0.5)
    u = rotor_inputs(w, w, w, w, c)
    s = np.zeros((12, n))
    s[2] = 10.0
    st = s if stacked else tuple(s)
    step = rk4_stacked if stacked else rk4_step
    t0 = time.perf_counter()
    for _ in range(steps):
        st = step(derivatives_full, st, 1e-3, u, c, (0.0, 0.0, 0.0), np)
    return steps * n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=2.0, help="vehicle seconds per measurement")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    steps = int(a.seconds * 1000)
    full = max(benchmark(a.vehicles, a.seconds) for _ in range(a.repeat))
    simp = max(benchmark(a.vehicles, a.seconds, model="simplified") for _ in range(a.repeat))
    tup = max(bare_rk4(a.vehicles, steps, False) for _ in range(a.repeat))
    stk = max(bare_rk4(a.vehicles, steps, True) for _ in range(a.repeat))
    print(f"batch, {a.vehicles} vehicles, best of {a.repeat} x {a.seconds:g} s of vehicle time:")
    print(f"  whole loop, eq. 36 model : {full / 1e6:6.2f} M vehicle-steps/s")
    print(f"  whole loop, eq. 39 model : {simp / 1e6:6.2f} M vehicle-steps/s")
    print(f"  bare RK4 of eq. 36, tuple of arrays (mavquad.sim.model.rk4_step): {tup / 1e6:6.2f} M")
    print(f"  bare RK4 of eq. 36, stacked (mavquad.sim.batch.rk4_stacked)     : {stk / 1e6:6.2f} M")
    print(f"  whole loop / bare tuple RK4: {full / tup:.2f}")


if __name__ == "__main__":
    main()
