"""Clocks, rate groups and determinism across speeds."""
import io
import math

import pytest

from firmware_sim.rate_group import RateGroup, period_us, validate_rates
from mavquad.host.clock import LockstepClock, RealTimeClock
from mavquad.experiments.step import run_step


def test_rate_validation():
    validate_rates(1000, 400, 50)
    for bad in ((1000, 300, 50), (1000, 2000, 50), (1000, 400, 500), (0, 400, 50), (1000, 400, -1)):
        with pytest.raises(ValueError):
            validate_rates(*bad)
    assert period_us(400) == 2500


def test_rate_group_runs_on_average_at_its_rate_without_drift():
    g = RateGroup(400)
    runs = [t for t in range(0, 1_000_000, 1000) if g.due(t)]
    assert len(runs) == 400                     # 400 runs in one second of 1 kHz ticks
    assert set(b - a for a, b in zip(runs, runs[1:])) == {2000, 3000}


class FakeTime:
    def __init__(self):
        self.ns = 0

    def monotonic_ns(self):
        return self.ns

    def sleep(self, s):
        self.ns += int(s * 1e9) + 50_000      # every sleep oversleeps by 50 us


def test_real_time_clock_paces_on_absolute_deadlines():
    ft = FakeTime()
    c = RealTimeClock(1.0, sleep=ft.sleep, monotonic_ns=ft.monotonic_ns, spin_us=0)
    for t in range(0, 1_000_000, 1000):
        c.sleep_until_us(t)
    # lateness never accumulates: 1 s of ticks ends 50 us late, not 1000 x 50 us
    assert ft.ns < 1_000_000_000
    assert max(c.lateness_us) <= 50.0 + 1e-6 and c.overruns == 0


def test_real_time_clock_counts_overruns_and_catches_up():
    ft = FakeTime()
    c = RealTimeClock(2.0, sleep=ft.sleep, monotonic_ns=ft.monotonic_ns, period_us=1000, spin_us=0)
    c.sleep_until_us(0)
    ft.ns += 10_000_000                           # a 10 ms stall
    for t in range(1000, 30_000, 1000):
        c.sleep_until_us(t)
    assert c.overruns >= 10
    assert c.lateness_us[-1] < 100.0              # caught up at the end, schedule intact
    assert c.now_us() == 29_000


def test_lockstep_clock():
    c = LockstepClock()
    c.sleep_until_us(5000)
    c.sleep_until_us(3000)
    assert c.now_us() == 5000


def _csv(result):
    buf = io.StringIO()
    result.log.write_csv(buf)
    return buf.getvalue()


def test_same_seed_same_log_at_any_speed():
    step = dict(to_ned=(1.0, -1.0, -11.0), to_yaw_rad=math.radians(20), duration_s=0.6, seed=7)
    fast = run_step(**step)
    paced = run_step(**step, speed=30.0)
    assert _csv(fast) == _csv(paced)
    assert len(fast.log.rows) == 60


def test_real_time_clock_spins_the_last_stretch():
    ft = FakeTime()
    calls = []

    def mono():                      # each read advances 10 us: a spinning loop ends
        ft.ns += 10_000
        return ft.ns

    def sleep(s):
        calls.append(s)
        ft.ns += int(s * 1e9)

    c = RealTimeClock(1.0, sleep=sleep, monotonic_ns=mono, spin_us=200)
    c.sleep_until_us(1000)
    assert len(calls) == 1 and calls[0] < 0.001 - 0.0002 + 1e-9   # slept short of the spin
    assert 0 <= c.lateness_us[-1] <= 10.0                          # then spun to the deadline
