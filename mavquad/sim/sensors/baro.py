"""The barometer: static pressure of the true altitude AMSL plus noise and a drift,
through the ISA (firmware_sim.atmosphere), a new reading at 50 Hz (an MS5611's usual
rate; ArduPilot SITL's SIM_BARO_RND and SIM_BARO_DRIFT are metres of altitude, as here).

    alt_read = home_alt + z + SIM_BARO_RND N(0, 1) + SIM_BARO_DRIFT t

fault "off" (SIM_BARO_DISABLE): no readings.
"""
from __future__ import annotations

from firmware_sim import atmosphere
from firmware_sim.types import BaroReading

from mavquad.sim.sensors.noise import FaultField, NormalStream
from mavquad.sim.sensors.params import SensorConfig

BARO_PERIOD_US = 20_000


class Baro:
    fault = FaultField()

    def __init__(self, config: SensorConfig, normal: NormalStream, home_alt_m: float):
        self.config = config
        self._n = normal
        self.fault = "ok"
        self.home_alt_m = home_alt_m
        self._next_us = 0
        self._seq = 0
        self.last: BaroReading | None = None

    def read(self, t_us: int, state) -> BaroReading | None:
        c = self.config
        if self.fault == "off" or c.baro_disable:
            self.last = None
            return None
        if t_us >= self._next_us:
            self._next_us = (t_us // BARO_PERIOD_US + 1) * BARO_PERIOD_US
            alt = (self.home_alt_m + state[2] + c.baro_rnd_m * self._n.next()
                   + c.baro_drift_m_s * t_us * 1e-6)
            self._seq += 1
            self.last = BaroReading(self._seq, atmosphere.pressure_pa(alt),
                                    atmosphere.temperature_c(self.home_alt_m + state[2]))
        return self.last
