"""Scheduled faults for the step experiment (`mavquad sim --fault motor2@3s:0.5`): what fails,
when (vehicle time), and how badly.

A spec is `motorN@Ts[:F]`: motor N (1..4, SERVO_OUTPUT_RAW's order: 1 front, 2 right,
3 back, 4 left) at T seconds gets thrust factor F (0 dead, 0.5 half, 1 healthy again;
default 0), as ArduPilot SITL's SIM_ENGINE_FAIL / SIM_ENGINE_MUL would set it in flight.
Several specs may be given; a later one on the same motor replaces the earlier from its time.
"""
from __future__ import annotations

import math
import re
from typing import NamedTuple, Sequence

_SPEC = re.compile(r"^motor([1-4])@([0-9]*\.?[0-9]+)s(?::([0-9]*\.?[0-9]+))?$")


class FaultEvent(NamedTuple):
    t_us: int
    motor: int              # 1..4
    factor: float           # thrust factor from then on


def parse_fault(spec: str) -> FaultEvent:
    """One `motorN@Ts[:F]` spec; ValueError (one line) when it is not one."""
    m = _SPEC.match(spec.strip())
    if not m:
        raise ValueError(f"fault {spec!r}: expected motorN@Ts[:F], e.g. motor2@3s:0.5 "
                         "(N 1..4, T seconds, F thrust factor 0..1, default 0)")
    t_s, factor = float(m.group(2)), float(m.group(3)) if m.group(3) is not None else 0.0
    if not (math.isfinite(t_s) and 0.0 <= factor <= 1.0):
        raise ValueError(f"fault {spec!r}: the factor must be within 0..1")
    return FaultEvent(int(round(t_s * 1e6)), int(m.group(1)), factor)


class FaultPlan:
    """Applies the events to a plant as vehicle time passes (`due(t_us)` from a scheduler)."""

    def __init__(self, events: Sequence[FaultEvent], plant):
        self.events = sorted(events)
        self.plant = plant
        self._next = 0
        self.gains = list(plant.motor_gain)

    def due(self, t_us: int) -> None:
        changed = False
        while self._next < len(self.events) and self.events[self._next].t_us <= t_us:
            e = self.events[self._next]
            self.gains[e.motor - 1] = e.factor
            self._next += 1
            changed = True
        if changed:
            self.plant.set_motor_gain(tuple(self.gains))
