"""The land detector: is the vehicle on the ground?

Landed when the contact flag is set (the hardware's ground-contact switch) with the vehicle
within LANDED_MAX_TILT of level or its thrust demand low, or when the
thrust demand has been low (below a fraction of hover thrust) and the vertical speed near
zero for a while (a vehicle resting on something the contact switch does not see, or a
vehicle whose motors cannot push it into the ground any further).  In the air otherwise:
leaving the ground (contact flag off while the thrust demand is not low, or a vertical speed
above the threshold) clears it at once.

ArduCopter's land_detector uses the same two signs (throttle at its lower limit and no
climb or descent, for LAND_DETECTOR_TRIGGER_SEC); PX4 adds "maybe landed" stages which an
emulator with an ideal contact flag does not need.  Vehicle time in microseconds.
"""
from __future__ import annotations

import math

# a vehicle on the ground tilted more than this (on its side after a crash) is landed only
# once its motors are low: ArduCopter's land_complete needs the throttle at its lower limit,
# so a crashed vehicle fighting to right itself is not "landed" (crash_check.py sees it)
LANDED_MAX_TILT_COS = math.cos(math.radians(30.0))


class LandDetector:
    def __init__(self, thrust_low_fraction: float = 0.6, still_vz_m_s: float = 0.3,
                 trigger_s: float = 1.0, landed: bool = True):
        self.thrust_low_fraction = thrust_low_fraction
        self.still_vz_m_s = still_vz_m_s
        self.trigger_s = trigger_s
        self.landed = landed
        self._low_since_us: int | None = None

    def configure(self, thrust_low_fraction: float, still_vz_m_s: float, trigger_s: float) -> None:
        self.thrust_low_fraction = thrust_low_fraction
        self.still_vz_m_s = still_vz_m_s
        self.trigger_s = trigger_s

    def reset(self, landed: bool = True) -> None:
        self.landed = landed
        self._low_since_us = None

    def update(self, t_us: int, on_ground: bool, vz_m_s: float, thrust_demand_n: float,
               hover_thrust_n: float, cos_tilt: float = 1.0) -> bool:
        """One step; returns (and keeps in .landed) the landed state.

        thrust_demand_n: the collective thrust the controller asks for (0 when disarmed).
        cos_tilt: cos(roll) cos(pitch) of the estimate."""
        if not math.isfinite(vz_m_s):
            vz_m_s = 0.0
        low = not (thrust_demand_n >= self.thrust_low_fraction * hover_thrust_n)  # NaN -> low
        still = abs(vz_m_s) < self.still_vz_m_s
        if low and still:
            if self._low_since_us is None:
                self._low_since_us = t_us
            quiet = (t_us - self._low_since_us) >= self.trigger_s * 1e6
        else:
            self._low_since_us = None
            quiet = False
        upright = not cos_tilt < LANDED_MAX_TILT_COS          # NaN counts as upright
        self.landed = bool((on_ground and (upright or low)) or quiet)
        return self.landed
