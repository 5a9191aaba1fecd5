"""The simulator's failures, the two ways users of the real autopilots inject them:

- ArduPilot SITL's SIM_* parameters (libraries/SITL/SITL.cpp): SIM_ENGINE_FAIL, a bitmask of
  motors (bit 0 = servo 1 = rotor 1: SERVO_OUTPUT_RAW's order, firmware_sim/frames.py) whose
  thrust is multiplied by SIM_ENGINE_MUL (0..1, ArduPilot's default 0: dead); and
  SIM_BATT_VOLTAGE, which re-initialises the pack's state of charge to that voltage.
- PX4's MAV_CMD_INJECT_FAILURE (the MAVLink layer checks SYS_FAILURE_EN first, as PX4's
  mavlink_receiver.cpp does, and calls `inject`), with what PX4 SITL's handlers accept:
  motors (FailureInjector.cpp: OK and OFF, instance 0 = all, 1..4 one motor), the battery
  (BatterySimulator.cpp: OFF forces the empty voltage, OK restores; instance 0 only).
  Each handled unit is ACCEPTED or UNSUPPORTED as there.  The sensors: gyro, accel, mag,
  baro and gps take every FAILURE_TYPE (ok, off, stuck, garbage, wrong, slow, delayed,
  intermittent: mavquad/sim/sensors/faults.py says what each does), instance 0 (all) or 1
  (mavquad has one of each), on the realistic sensor suite's fault fields
  (`sensor_suite()`); with ideal sensors there is no sensor to fail: UNSUPPORTED, saying so.
  PX4 SITL models fewer (src/modules/simulation/failure_injection/failureInjection.cpp,
  SimulatorMavlink.cpp check_failure_injections: gyro, accel, mag and baro ok / off /
  stuck, gps ok / off / stuck / wrong / drift) and answers UNSUPPORTED for the rest; mavquad
  models more (docs/SAFETY.md says which).  One fault per unit at a time: a new type
  replaces the last (PX4's GPS flags add up: stuck and wrong at once), ok clears it, as
  PX4's OK clears every flag of the unit.  Injections are accepted disarmed too, as PX4's
  handlers are (no arming check in them).
  FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL stays UNSUPPORTED: no PX4 module handles it (the
  mavlink module and the simulators checked; PX4 answers nothing), and a link that stops
  would swallow the OK that undoes it.

A failure shows where it would on the real vehicle: in the plant (a dead motor's thrust is
gone, the mixer saturates and the vehicle yaws and falls as it would) and the battery
voltage the flight controller measures.  Both sources combine: a motor is as weak as the
weaker of them.
"""
from __future__ import annotations

from typing import Callable

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef, ParamStore

from mavquad.sim.sensors.faults import UNIT_FIELDS

N_MOTORS = 4
ACCEPTED, UNSUPPORTED, DENIED = (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_UNSUPPORTED,
                                 mavlink.MAV_RESULT_DENIED)

FAILURE_PARAMS: list[ParamDef] = [
    ParamDef("SIM_ENGINE_FAIL", I, 0, "", 0, 15,
             "bitmask of motors whose thrust SIM_ENGINE_MUL scales (bit 0 = motor 1, the front "
             "rotor; ArduPilot SITL's)"),
    ParamDef("SIM_ENGINE_MUL", F, 0.0, "", 0.0, 1.0,
             "thrust factor of the SIM_ENGINE_FAIL motors (0 dead, 0.5 half thrust; ArduPilot SITL's)"),
]

UNIT_NAMES = {v: k[len("FAILURE_UNIT_"):].lower().split("_", 1)[1] for k, v in vars(mavlink).items()
              if k.startswith("FAILURE_UNIT_") and isinstance(v, int) and k != "FAILURE_UNIT_ENUM_END"}
TYPE_NAMES = {v: k[len("FAILURE_TYPE_"):].lower() for k, v in vars(mavlink).items()
              if k.startswith("FAILURE_TYPE_") and isinstance(v, int) and k != "FAILURE_TYPE_ENUM_END"}

# MAVLink's sensor unit -> (its name, how many instances); the suite's model and fault
# field of each name are the suite's own (sensors/faults.py UNIT_FIELDS)
SENSOR_UNITS = {getattr(mavlink, f"FAILURE_UNIT_SENSOR_{name.upper()}"): (name, 1) for name in UNIT_FIELDS}


def set_sensor_fault(suite, unit: str, kind: str) -> None:
    """Fail one sensor of a realistic SensorSuite (unit gyro, accel, mag, baro or gps; kind
    one of noise.FAULTS_KNOWN, "ok" healthy): its model's fault field, which checks the kind
    and tells faults.py.  MAV_CMD_INJECT_FAILURE and `mavquad sim --fault` both come here."""
    model, attr = UNIT_FIELDS[unit]
    setattr(suite.units[model], attr, kind)


class Failures:
    """The failure state of one simulated vehicle: its plant's motors and its battery."""

    def __init__(self, plant, battery, params: ParamStore,
                 sensor_suite: Callable[[], object] | None = None):
        """sensor_suite(): the realistic SensorSuite flown now, or None (ideal sensors)."""
        self.plant = plant
        self.battery = battery
        self.params = params
        self.sensor_suite = sensor_suite
        self.injected_off = [False] * N_MOTORS          # PX4 FAILURE_TYPE_OFF per motor
        if "SIM_ENGINE_FAIL" not in params:
            params.add(FAILURE_PARAMS)
        params.subscribe(self._on_param)
        self.apply_motors()

    def _on_param(self, name: str, value: float) -> None:
        if name in ("SIM_ENGINE_FAIL", "SIM_ENGINE_MUL"):
            self.apply_motors()
        elif name == "SIM_BATT_VOLTAGE":
            self.battery.set_open_circuit_voltage(value)

    def motor_gains(self) -> tuple[float, ...]:
        mask, mul = int(self.params["SIM_ENGINE_FAIL"]), float(self.params["SIM_ENGINE_MUL"])
        return tuple(0.0 if self.injected_off[i] else (mul if mask >> i & 1 else 1.0)
                     for i in range(N_MOTORS))

    def apply_motors(self) -> None:
        self.plant.set_motor_gain(self.motor_gains())

    # --- MAV_CMD_INJECT_FAILURE -------------------------------------------------------
    def inject(self, unit: int, ftype: int, instance: int) -> tuple[int, str | None]:
        """One injection (SYS_FAILURE_EN already checked): (MAV_RESULT, reason or None)."""
        if unit not in UNIT_NAMES:
            return UNSUPPORTED, f"failure injection: unit {unit} does not exist"
        if ftype not in TYPE_NAMES:
            return UNSUPPORTED, f"failure injection: type {ftype} does not exist"
        name, kind = UNIT_NAMES[unit], TYPE_NAMES[ftype]
        if unit == mavlink.FAILURE_UNIT_SYSTEM_MOTOR:
            return self._motor(kind, instance)
        if unit == mavlink.FAILURE_UNIT_SYSTEM_BATTERY:
            return self._battery(kind, instance)
        if unit in SENSOR_UNITS:
            return self._sensor(unit, name, kind, instance)
        if unit == mavlink.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL:
            return UNSUPPORTED, "failure injection: mavlink_signal: not handled (PX4 has no handler either)"
        return UNSUPPORTED, f"failure injection: {name} is not simulated"

    def _sensor(self, unit: int, name: str, kind: str, instance: int) -> tuple[int, str | None]:
        suite = self.sensor_suite() if self.sensor_suite is not None else None
        if suite is None:
            return UNSUPPORTED, f"failure injection: {name}: ideal sensors (--sensors realistic)"
        unit_name, count = SENSOR_UNITS[unit]
        if not 0 <= instance <= count:
            return UNSUPPORTED, f"failure injection: {name} {instance} does not exist (1..{count}, 0 all)"
        set_sensor_fault(suite, unit_name, kind)
        return ACCEPTED, None

    def _motor(self, kind: str, instance: int) -> tuple[int, str | None]:
        if not 0 <= instance <= N_MOTORS:
            return UNSUPPORTED, f"failure injection: motor {instance} does not exist (1..{N_MOTORS}, 0 all)"
        if kind not in ("ok", "off"):
            # PX4 accepts "wrong" and falsifies its ESC_STATUS only; mavquad streams no ESC status
            return UNSUPPORTED, f"failure injection: motor {kind} not simulated (ok, off)"
        which = range(N_MOTORS) if instance == 0 else (instance - 1,)
        for i in which:
            self.injected_off[i] = kind == "off"
        self.apply_motors()
        return ACCEPTED, None

    def _battery(self, kind: str, instance: int) -> tuple[int, str | None]:
        if kind not in ("ok", "off") or instance != 0:
            return UNSUPPORTED, "failure injection: battery: ok or off, instance 0"
        self.battery.forced_empty = kind == "off"
        return ACCEPTED, None

    def reset(self) -> None:
        """Every injected failure cleared (the SIM_* parameters stay as they are)."""
        self.injected_off = [False] * N_MOTORS
        self.battery.forced_empty = False
        self.apply_motors()
        suite = self.sensor_suite() if self.sensor_suite is not None else None
        if suite is not None:
            for unit_name in UNIT_FIELDS:
                set_sensor_fault(suite, unit_name, "ok")
