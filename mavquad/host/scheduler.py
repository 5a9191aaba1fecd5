"""The fixed-rate loop: the same code for every clock (lockstep, real time, paced).

Each physics tick waits for its deadline on the clock, runs the firmware, then the host's
periodic callbacks that are due (they see the state at t and the command just computed
from it), then the physics; all on vehicle time.
"""
from __future__ import annotations

from typing import Callable

from firmware_sim.rate_group import RateGroup


class Scheduler:
    def __init__(self, vehicle, clock):
        self.vehicle = vehicle
        self.clock = clock
        self._tasks: list[tuple[RateGroup, Callable[[int], None]]] = []

    def every(self, rate_hz: float, callback: Callable[[int], None]) -> None:
        """Call callback(t_us) at rate_hz on vehicle time (between control and physics)."""
        self._tasks.append((RateGroup(rate_hz, self.vehicle.t_us), callback))

    def run_until(self, end_us: int, should_stop: Callable[[], bool] | None = None) -> None:
        v, clock, tasks = self.vehicle, self.clock, self._tasks
        while v.t_us < end_us:
            if should_stop is not None and should_stop():
                return
            t = v.t_us
            clock.sleep_until_us(t)
            v.control()
            for group, callback in tasks:
                if group.due(t):
                    callback(t)
            v.advance()
