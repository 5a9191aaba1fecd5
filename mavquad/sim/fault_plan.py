"""Scheduled faults for the step experiment (`mavquad sim --fault motor2@3s:0.5`, `--fault
gps@5s:off`): what fails, when (vehicle time), and how badly.

Two spec forms; several specs may be given, and a later one on the same motor or sensor
replaces the earlier from its time:
- `motorN@Ts[:F]`: motor N (1..4, SERVO_OUTPUT_RAW's order: 1 front, 2 right, 3 back,
  4 left) at T seconds gets thrust factor F (0 dead, 0.5 half, 1 healthy again; default 0),
  as ArduPilot SITL's SIM_ENGINE_FAIL / SIM_ENGINE_MUL would set it in flight.
- `UNIT@Ts:TYPE`: sensor UNIT (gps, baro, mag, gyro, accel) at T seconds fails the TYPE way
  (noise.FAULTS_KNOWN: MAVLink's FAILURE_TYPE names; ok is healthy again), set on the
  realistic sensor suite's fault fields by failures.set_sensor_fault, the function
  MAV_CMD_INJECT_FAILURE uses in `mavquad run`.  Ideal sensors have nothing to fail.
A motor fault acts on the physics tick at T; a sensor fault on the first reading after T
(the sensors are read at the start of a tick, the plan checked after).
"""
from __future__ import annotations

import math
import re
from typing import NamedTuple, Sequence, Union

from mavquad.sim.sensors.faults import UNITS
from mavquad.sim.sensors.noise import FAULTS_KNOWN

_TIME = r"([0-9]*\.?[0-9]+)s"
_SPEC = re.compile(rf"^motor([1-4])@{_TIME}(?::([0-9]*\.?[0-9]+))?$")
_SENSOR_SPEC = re.compile(rf"^({'|'.join(UNITS)})@{_TIME}:({'|'.join(FAULTS_KNOWN)})$")
FORMS = (f"expected motorN@Ts[:F], e.g. motor2@3s:0.5 (N 1..4, T seconds, F thrust factor "
         f"0..1, default 0), or UNIT@Ts:TYPE, e.g. gps@5s:off (UNIT {', '.join(UNITS)}; "
         f"TYPE {', '.join(FAULTS_KNOWN)})")


class FaultEvent(NamedTuple):
    t_us: int
    motor: int              # 1..4
    factor: float           # thrust factor from then on


class SensorFaultEvent(NamedTuple):
    t_us: int
    unit: str               # gyro, accel, mag, baro, gps (sensors/faults.py UNITS)
    kind: str               # one of noise.FAULTS_KNOWN, from then on


AnyFault = Union[FaultEvent, SensorFaultEvent]


def parse_fault(spec: str) -> AnyFault:
    """One `motorN@Ts[:F]` or `UNIT@Ts:TYPE` spec; ValueError (one line) when it is neither."""
    text = spec.strip()
    m = _SENSOR_SPEC.match(text)
    if m:
        return SensorFaultEvent(int(round(float(m.group(2)) * 1e6)), m.group(1), m.group(3))
    m = _SPEC.match(text)
    if not m:
        raise ValueError(f"fault {spec!r}: {FORMS}")
    t_s, factor = float(m.group(2)), float(m.group(3)) if m.group(3) is not None else 0.0
    if not (math.isfinite(t_s) and 0.0 <= factor <= 1.0):
        raise ValueError(f"fault {spec!r}: the factor must be within 0..1")
    return FaultEvent(int(round(t_s * 1e6)), int(m.group(1)), factor)


def sensor_faults(events: Sequence[AnyFault]) -> list[SensorFaultEvent]:
    return [e for e in events if isinstance(e, SensorFaultEvent)]


class FaultPlan:
    """Applies the events as vehicle time passes (`due(t_us)` from a scheduler): motor
    events to the plant, sensor events to `sensors` (the realistic SensorSuite)."""

    def __init__(self, events: Sequence[AnyFault], plant, sensors=None):
        # by time only, stable: of two events at one time on one unit the one given last wins
        self.events = sorted(events, key=lambda e: e.t_us)
        self.plant = plant
        self.sensors = sensors
        self._next = 0
        self.gains = list(plant.motor_gain)
        self._set_sensor_fault = None
        if sensor_faults(self.events):
            if sensors is None:
                raise ValueError("sensor faults need realistic sensors: ideal ones have nothing to fail")
            # imported here: failures.py brings pymavlink's dialect (60 ms at start), which
            # a step without sensor faults never needs
            from mavquad.sim.failures import set_sensor_fault
            self._set_sensor_fault = set_sensor_fault

    def due(self, t_us: int) -> None:
        changed = False
        while self._next < len(self.events) and self.events[self._next].t_us <= t_us:
            e = self.events[self._next]
            if isinstance(e, SensorFaultEvent):
                self._set_sensor_fault(self.sensors, e.unit, e.kind)
            else:
                self.gains[e.motor - 1] = e.factor
                changed = True
            self._next += 1
        if changed:
            self.plant.set_motor_gain(tuple(self.gains))
