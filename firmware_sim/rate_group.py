"""Fixed-rate groups on vehicle time: a group is due at t0, t0 + T, t0 + 2T, ... and runs on
the first tick at or after each due time (deadlines advance by T, so there is no drift)."""
from __future__ import annotations

US_PER_S = 1_000_000


def period_us(rate_hz: float) -> int:
    """The period of a rate [us]; the rate must divide one second into whole microseconds."""
    if not rate_hz > 0:
        raise ValueError(f"rate must be positive, got {rate_hz}")
    period = US_PER_S / rate_hz
    if period != int(period):
        raise ValueError(f"{rate_hz:g} Hz is not a whole number of microseconds per period")
    return int(period)


def validate_rates(physics_hz: float, attitude_hz: float, position_hz: float) -> None:
    """Raise ValueError unless position <= attitude <= physics, each a whole-us period."""
    for name, rate in (("physics", physics_hz), ("attitude", attitude_hz), ("position", position_hz)):
        try:
            period_us(rate)
        except ValueError as exc:
            raise ValueError(f"{name} rate: {exc}") from None
    if not position_hz <= attitude_hz <= physics_hz:
        raise ValueError(f"rates must satisfy position ({position_hz:g} Hz) <= attitude "
                         f"({attitude_hz:g} Hz) <= physics ({physics_hz:g} Hz)")


# The firmware's loops run on the host's physics tick (mavquad/sim/vehicle.py
# DEFAULT_PHYSICS_HZ, 1 kHz), so no loop is faster: ATT_RATE_HZ's maximum.
MAX_LOOP_HZ = 1000
LOOP_RATES = ("ATT_RATE_HZ", "POS_RATE_HZ")     # attitude first: position <= attitude


def loop_rate_rule(name: str, value: float, values) -> str | None:
    """ParamDef.rule of ATT_RATE_HZ and POS_RATE_HZ: what validate_rates() asks at start,
    asked when the value is set, so that no value the store holds stops the next start.
    A period of whole microseconds (the rate divides 1,000,000: 10, 20, 25, 40, 50, 100,
    125, 200, 250, 400, 500, 1000 Hz ...) and position <= attitude."""
    try:
        period_us(value)
    except ValueError:
        return (f"{name}: {value:g} Hz does not divide a second into whole microseconds "
                f"(e.g. 50, 100, 200, 250, 400, 500 Hz)")
    att, pos = values.get(LOOP_RATES[0]), values.get(LOOP_RATES[1])
    if att is not None and pos is not None and pos > att:
        if name == LOOP_RATES[0]:
            return f"{name}: {value:g} Hz below POS_RATE_HZ {pos:g} (position rate <= attitude rate)"
        return f"{name}: {value:g} Hz above ATT_RATE_HZ {att:g} (position rate <= attitude rate)"
    return None


class RateGroup:
    __slots__ = ("period_us", "next_due_us", "last_run_us")

    def __init__(self, rate_hz: float, start_us: int = 0):
        self.period_us = period_us(rate_hz)
        self.next_due_us = start_us
        self.last_run_us = -1

    def due(self, t_us: int) -> float:
        """0.0 if not due at t_us; else the elapsed time since the last run [s] (the nominal
        period on the first run), and the group is marked as run."""
        if t_us < self.next_due_us:
            return 0.0
        dt_us = self.period_us if self.last_run_us < 0 else t_us - self.last_run_us
        self.last_run_us = t_us
        self.next_due_us += self.period_us
        if self.next_due_us <= t_us:          # fell behind by a whole period: skip, never burst
            self.next_due_us = t_us + self.period_us
        return dt_us / US_PER_S
