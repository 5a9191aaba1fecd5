"""Clocks: one interface (`now_us()`, `sleep_until_us(t_us)`) in vehicle time.

- LockstepClock: as fast as possible; vehicle time jumps to each deadline at once.
- RealTimeClock(speed): vehicle time paced on the monotonic clock at `speed` x real time
  (1.0 = real time). Deadlines are absolute (start + t / speed), so lateness never
  accumulates into drift; a late tick runs at once and the next ones catch up
  (`reanchor()` gives a long lag up instead).
  It records each tick's lateness (wall time woken minus deadline) and counts overruns
  (ticks later than one period).
The scheduler is the same code with either clock.
"""
from __future__ import annotations

import sys
import time
from collections import deque


def tighten_timer_slack() -> None:
    """Ask Linux to wake this thread within 1 us of a select() timeout instead of the
    default 50 us slack (PR_SET_TIMERSLACK); measured: tick lateness median -50 us."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        ctypes.CDLL(None).prctl(29, 1000, 0, 0, 0)      # PR_SET_TIMERSLACK = 29, ns
    except (OSError, AttributeError):
        pass


def prepare_realtime() -> None:
    """Before a paced loop: tight timer slack, and everything built so far moved out of the
    garbage collector's scans (gc.freeze: the loop's own garbage is short-lived tuples; a
    full collection over the start-up objects was a multi-millisecond tick stall)."""
    import gc
    tighten_timer_slack()
    gc.freeze()


class LockstepClock:
    def __init__(self, start_us: int = 0):
        self._t_us = start_us

    def now_us(self) -> int:
        return self._t_us

    def sleep_until_us(self, t_us: int) -> None:
        if t_us > self._t_us:
            self._t_us = t_us

    @property
    def realtime(self) -> bool:
        return False


class RealTimeClock:
    def __init__(self, speed: float = 1.0, start_us: int = 0, period_us: int = 1000,
                 history: int = 100_000, sleep=time.sleep, monotonic_ns=time.monotonic_ns,
                 spin_us: float = 200.0):
        if not speed > 0:
            raise ValueError("speed must be positive")
        self.speed = float(speed)
        self.period_us = period_us
        # Sleep until spin_us before the deadline, then spin: the kernel's wake-up is late
        # by up to a millisecond on this VM, the spin is not (measured at 1x over 15 s:
        # p99 lateness 711-1154 us sleeping, 414-452 us with a 200 us spin, CPU 9 -> 18 %).
        self.spin_ns = spin_us * 1000.0
        self._sleep, self._mono = sleep, monotonic_ns
        self.monotonic_ns = monotonic_ns        # the wall clock paced on (the run loop's too)
        self._t_us = start_us
        self._start_us = start_us
        self._wall0_ns = monotonic_ns()
        self.lateness_us: deque[float] = deque(maxlen=history)
        self.overruns = 0
        self.ticks = 0

    def now_us(self) -> int:
        return self._t_us

    def deadline_ns(self, t_us: int) -> float:
        """Wall time [monotonic ns] at which vehicle time t_us is due."""
        return self._wall0_ns + (t_us - self._start_us) * 1000.0 / self.speed

    def reanchor(self, t_us: int) -> None:
        """Make vehicle time t_us due now: give up a lag instead of sprinting through it
        (the run loop does this after a stall longer than it is willing to catch up)."""
        self._wall0_ns = self._mono()
        self._start_us = t_us

    def sleep_until_us(self, t_us: int) -> None:
        deadline = self.deadline_ns(t_us)
        mono = self._mono
        left = deadline - mono()
        if left > self.spin_ns:
            self._sleep((left - self.spin_ns) / 1e9)
        now = mono()
        while now < deadline:
            now = mono()
        late_us = (now - deadline) / 1000.0
        self.ticks += 1
        self.lateness_us.append(late_us)
        if late_us > self.period_us / self.speed:
            self.overruns += 1
        if t_us > self._t_us:
            self._t_us = t_us

    @property
    def realtime(self) -> bool:
        return True
