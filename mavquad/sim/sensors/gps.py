"""The GNSS receiver: a solution every 1/SIM_GPS_HZ s, valid when it is computed and
delivered SIM_GPS_LAG_MS later (ArduPilot SITL's SIM_GPS_LAG_MS; PX4's sensor_gps_sim
publishes at 10 Hz without delay), with white position and velocity noise.

- Epochs fall on multiples of the period from boot; the solution is taken at the first
  reading at or after its epoch (the host reads the sensors at the attitude rate, 400 Hz,
  so within 2.5 ms of it) and stamped with that time (`t_meas_us`).
- Fix: NO_FIX (1) before SIM_GPS_LOCKTIME or with fewer than 4 satellites, else 3D (3).
- HDOP = 12 / satellites (1.2 with SITL's 10), VDOP = 1.5 HDOP; the claimed accuracies are
  the true noise levels (h_acc = SIM_GPS_NOISE, v_acc = 1.5 x, s_acc = SIM_GPS_VEL_RND).
- fault "off" (SIM_GPS_DISABLE): nothing is delivered and what was in flight is lost.
"""
from __future__ import annotations

import math
from collections import deque

from firmware_sim import frames
from firmware_sim.types import GpsFix

from mavquad.sim.sensors.noise import FaultField, NormalStream
from mavquad.sim.sensors.params import SensorConfig

NAN = math.nan
FIX_NONE, FIX_3D = 1, 3
MIN_SATS_FOR_FIX = 4
VERTICAL_FACTOR = 1.5


def hdop_of(satellites: int) -> float:
    """A rule of thumb for an open sky: HDOP 1.2 with 10 satellites, 2.0 with 6."""
    return 12.0 / satellites if satellites > 0 else 99.99


class Gps:
    fault = FaultField()

    def __init__(self, config: SensorConfig, normal: NormalStream,
                 origin: tuple[float, float, float]):
        self.config = config
        self._n = normal
        self.fault = "ok"
        self.origin = origin
        self._next_epoch_us = 0
        self._pending: deque[tuple[int, GpsFix]] = deque()
        self._seq = 0
        self.last: GpsFix | None = None

    def _solution(self, t_us: int, state) -> GpsFix:
        c = self.config
        sats = c.gps_numsats
        self._seq += 1
        hdop = hdop_of(sats)
        if t_us < c.gps_lock_time_s * 1e6 or sats < MIN_SATS_FOR_FIX:
            return GpsFix(self._seq, t_us, FIX_NONE, sats, hdop, VERTICAL_FACTOR * hdop,
                          NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
        n = self._n.next
        sh, sv, sw = c.gps_noise_m, VERTICAL_FACTOR * c.gps_noise_m, c.gps_vel_noise_m_s
        north, east, down = frames.ned_from_paper(state[0], state[1], state[2])
        lat, lon, alt = frames.global_from_ned(north + sh * n(), east + sh * n(), down + sv * n(),
                                               *self.origin)
        vn, ve, vd = frames.ned_from_paper(state[3], state[4], state[5])
        return GpsFix(self._seq, t_us, FIX_3D, sats, hdop, VERTICAL_FACTOR * hdop, lat, lon, alt,
                      vn + sw * n(), ve + sw * n(), vd + sw * n(), sh, sv, sw)

    def read(self, t_us: int, state) -> GpsFix | None:
        """The latest fix delivered by t_us (None: none yet, or the receiver is off)."""
        c = self.config
        off = self.fault == "off" or c.gps_disable
        period_us = int(round(1e6 / c.gps_hz))
        if t_us >= self._next_epoch_us:
            if not off:
                self._pending.append((t_us + int(round(c.gps_lag_s * 1e6)), self._solution(t_us, state)))
            # the next epoch on the period grid (a late reading skips the missed ones)
            self._next_epoch_us = (t_us // period_us + 1) * period_us
        if off:
            self._pending.clear()
            self.last = None
            return None
        pending = self._pending
        while pending and pending[0][0] <= t_us:
            self.last = pending.popleft()[1]
        return self.last
