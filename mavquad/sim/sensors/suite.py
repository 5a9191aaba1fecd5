"""The vehicle's sensors as one object the host reads on the control tick.

`SensorSuite(config, seed, origin).read(t_us, plant)` -> RawSensors (a new IMU reading,
the latest GPS fix, baro and mag readings), and `battery(volts, amps)` -> the battery
monitor's noisy readings.  `units` names each sensor model for fault injection
(`suite.units["gps"].fault = "off"`; the IMU's two halves are `gyro_fault` /
`accel_fault` on units["imu"]).  One numpy Generator, seeded from the run's seed, draws
every number, so a seed gives the same readings on every run.  Faults other than "off" and
the SIM_* glitches act on the readings in faults.py (`self.faults`), only while one is set.
"""
from __future__ import annotations

import math

import numpy as np

from firmware_sim.types import RawSensors

from mavquad.sim.sensors.baro import Baro
from mavquad.sim.sensors.faults import UNIT_FIELDS, SensorFaults
from mavquad.sim.sensors.gps import Gps
from mavquad.sim.sensors.imu import Imu
from mavquad.sim.sensors.mag import Mag
from mavquad.sim.sensors.noise import NormalStream
from mavquad.sim.sensors.params import SensorConfig

SENSOR_STREAM = 0x5E45     # the suite's own stream of the run's seed (the plant has the seed itself)


class SensorSuite:
    def __init__(self, config: SensorConfig, seed: int, origin: tuple[float, float, float]):
        """origin: the boot position, where the plant's z = 0 is [deg, deg, m AMSL]."""
        self.origin = (float(origin[0]), float(origin[1]), float(origin[2]))
        self._normal = NormalStream(np.random.default_rng([SENSOR_STREAM, int(seed)]))
        self.imu = Imu(config, self._normal)
        self.gps = Gps(config, self._normal, self.origin)
        self.baro = Baro(config, self._normal, self.origin[2])
        self.mag = Mag(config, self._normal)
        self.units = {"imu": self.imu, "gps": self.gps, "baro": self.baro, "mag": self.mag}
        self.config = config
        self._batt_truth = (None, None)      # the truth last read (NaN != NaN: read again)
        self._batt_read = (math.nan, math.nan)
        self.faults = SensorFaults(seed)
        self.faults.configure(config)
        self._unit_of = {(model, attr): unit for unit, (model, attr) in UNIT_FIELDS.items()}
        for model in self.units.values():
            model._fault_listener = self._fault_changed
        self._pick_read()

    def _fault_changed(self, model, attr: str, kind: str) -> None:
        name = next(k for k, v in self.units.items() if v is model)
        self.faults.set_fault(self._unit_of[(name, attr)], kind)
        self._pick_read()

    def _pick_read(self) -> None:
        """`read` is the plain one while no fault or glitch is set (the healthy vehicle's
        tick pays nothing for faults.py), the faulty one otherwise."""
        if self.faults.active:
            self.read = self._read_faulty
        else:
            self.__dict__.pop("read", None)

    def configure(self, config: SensorConfig) -> None:
        """New noise levels and rates (a SIM_* change); the models keep their state."""
        self.config = config
        for unit in self.units.values():
            unit.config = config
        self.faults.configure(config)
        self._pick_read()

    def read(self, t_us: int, plant) -> RawSensors:
        s = plant.state
        return RawSensors(self.imu.read(t_us, s), self.gps.read(t_us, s), self.baro.read(t_us, s),
                          self.mag.read(t_us, s))

    def _read_faulty(self, t_us: int, plant) -> RawSensors:
        """read() while a fault or a SIM_* glitch is set: the readings through faults.py."""
        return self.faults.apply(t_us, SensorSuite.read(self, t_us, plant))

    def battery(self, volts: float, amps: float) -> tuple[float, float]:
        """The battery monitor's readings of the true voltage and current (NaN stays NaN).
        A new reading when the truth changes (the pack model steps at 100 Hz: a monitor
        reading at that rate), else the last one again."""
        if volts == self._batt_truth[0] and amps == self._batt_truth[1]:
            return self._batt_read
        self._batt_truth = (volts, amps)
        c, n = self.config, self._normal.next
        if math.isfinite(volts) and c.batt_v_rnd > 0.0:
            volts += c.batt_v_rnd * n()
        if math.isfinite(amps) and c.batt_a_rnd > 0.0:
            amps += c.batt_a_rnd * n()
        self._batt_read = (volts, amps)
        return volts, amps
