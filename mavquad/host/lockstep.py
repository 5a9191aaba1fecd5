"""The run loop on vehicle time only: `mavquad run`'s loop (runtime.RunLoop) with its
pacing taken out, for a client in the same process that decides when time passes (the
lockstep connection, mavquad/api/lockstep.py).

What happens in one tick is RunLoop's, call for call: the vehicle steps one physics tick,
the endpoint is polled every POLL_PERIOD_US of vehicle time and what it returns is packed
and sent (with the .tlog written); a message that arrives is handed to the endpoint at the
current vehicle time and answered at once (RunLoop's "answer now, not at the next tick"),
SETUP_SIGNING included.  The housekeeping (console, parameter and mission saves, tlog
flush) runs every HOUSEKEEPING_US of vehicle time instead of 100 ms of wall time.  Nothing
here reads a clock or waits.
"""
from __future__ import annotations

from typing import Callable

from mavquad.host.runtime import POLL_PERIOD_US, RunLoop

HOUSEKEEPING_US = 100_000


class LockstepLoop(RunLoop):
    """RunLoop driven by calls: `start()`, then `receive()` and `run_until()` at will."""

    _started = False

    def start(self) -> None:
        """The first poll at the current vehicle time (the heartbeat at t = 0), once."""
        if self._started:
            return
        self._started = True
        self._poll_endpoint()
        self._flush()
        self._next_poll_us = self.vehicle.t_us
        self._next_house_us = self.vehicle.t_us + HOUSEKEEPING_US
        self._t_start_us = self.vehicle.t_us

    def receive(self) -> None:
        """Hand what the links hold to the endpoint now, and send its answer."""
        got = False
        for link in self.links:
            if getattr(link, "pending", False):
                self._receive([link], {link: link})
                got = True
        if got:
            self._poll_endpoint()
            self._flush()

    def run_until(self, end_us: int, until: Callable[[], bool] | None = None) -> bool:
        """Step until vehicle time `end_us`, or until `until()` is true after a poll that
        sent something; True when `until` stopped it."""
        vehicle, step, poll = self.vehicle, self.vehicle.step, self._poll_endpoint
        stats = self.stats
        while vehicle.t_us < end_us:
            step()
            stats.ticks += 1
            t_us = vehicle.t_us
            if t_us >= self._next_house_us:
                self._next_house_us = t_us + HOUSEKEEPING_US
                self._housekeeping()
            if t_us < self._next_poll_us:
                continue
            self._next_poll_us = t_us + POLL_PERIOD_US
            if poll():
                self._flush()
                if until is not None and until():
                    return True
        return False

    def summary(self) -> dict:
        s = self.stats
        s.vehicle_s = (self.vehicle.t_us - self._t_start_us) * 1e-6
        s.msgs_out = sum(link.packets_out for link in self.links)
        self._count_signing()
        return s.summary()
