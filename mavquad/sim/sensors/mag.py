"""The magnetometer: the Earth's field at home (SIM_MAG_DEC / INC / INT: mavquad has no
world magnetic model) in the body frame, plus fixed offsets (SIM_MAG1_OFS_*, as
ArduPilot SITL's; the firmware does not compensate them) and white noise, a new reading at
100 Hz.  fault "off": no readings."""
from __future__ import annotations

import math

from firmware_sim import frames
from firmware_sim.types import MagReading

from mavquad.sim.sensors.noise import FaultField, NormalStream, body_from_ground
from mavquad.sim.sensors.params import SensorConfig

MAG_PERIOD_US = 10_000


def earth_field_ned(dec_rad: float, inc_rad: float, intensity_gauss: float) -> tuple[float, float, float]:
    """The field vector from declination (east +), inclination (down +) and intensity [gauss; NED]."""
    h = intensity_gauss * math.cos(inc_rad)
    return (h * math.cos(dec_rad), h * math.sin(dec_rad), intensity_gauss * math.sin(inc_rad))


class Mag:
    fault = FaultField()

    def __init__(self, config: SensorConfig, normal: NormalStream):
        self.config = config
        self._n = normal
        self.fault = "ok"
        self._next_us = 0
        self._seq = 0
        self._field_key = self._field = None
        self.last: MagReading | None = None

    def read(self, t_us: int, state) -> MagReading | None:
        c = self.config
        if self.fault == "off":
            self.last = None
            return None
        if t_us >= self._next_us:
            self._next_us = (t_us // MAG_PERIOD_US + 1) * MAG_PERIOD_US
            key = (c.mag_dec_rad, c.mag_inc_rad, c.mag_int_gauss)
            if key != self._field_key:        # the field changes only with SIM_MAG_*
                self._field_key = key
                self._field = frames.paper_from_ned(*earth_field_ned(*key))
            field = self._field
            bx, by, bz = body_from_ground(state[6], state[7], state[8], field)
            ox, oy, oz = frames.paper_body_from_frd(*c.mag_ofs_frd_gauss)
            n, s = self._n.next, c.mag_rnd_gauss
            self._seq += 1
            self.last = MagReading(self._seq, bx + ox + s * n(), by + oy + s * n(), bz + oz + s * n())
        return self.last
