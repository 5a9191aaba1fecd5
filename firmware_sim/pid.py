"""The PID block of eq. 42, as the cascade uses it (eq. 45, 46).

- derivative on the measurement (no derivative kick on a setpoint step): the D term is
  kd * (reference rate - measured rate), the measured rate low-pass filtered;
- integrator clamped to +-i_limit and frozen while the output it feeds is saturated in
  the direction the error pushes (anti-windup fed back from the mixer, AC_PID's `limit`);
- output clamped to +-out_limit; reset().
Time is an argument (dt_s), never a clock read.
"""
from __future__ import annotations

import math


class PID:
    __slots__ = ("kp", "ki", "kd", "i_limit", "out_limit", "d_cutoff_hz",
                 "integral", "_rate_filtered", "_has_rate")

    def __init__(self, kp: float, ki: float, kd: float, *, i_limit: float = math.inf,
                 out_limit: float = math.inf, d_cutoff_hz: float = 0.0):
        self.kp, self.ki, self.kd = kp, ki, kd
        self.i_limit, self.out_limit, self.d_cutoff_hz = i_limit, out_limit, d_cutoff_hz
        self.integral = 0.0          # the integral term itself (ki * int e dt), output units
        self._rate_filtered = 0.0
        self._has_rate = False

    def reset(self) -> None:
        self.integral = 0.0
        self._rate_filtered = 0.0
        self._has_rate = False

    def set_gains(self, kp: float, ki: float, kd: float) -> None:
        self.kp, self.ki, self.kd = kp, ki, kd

    def _filter(self, rate: float, dt_s: float) -> float:
        # First-order low-pass on the measured rate (derivative path only).
        if self.d_cutoff_hz <= 0.0 or not self._has_rate:
            self._rate_filtered = rate
            self._has_rate = True
        else:
            rc = 1.0 / (2.0 * math.pi * self.d_cutoff_hz)
            self._rate_filtered += (dt_s / (rc + dt_s)) * (rate - self._rate_filtered)
        return self._rate_filtered

    def update(self, error: float, measured_rate: float, dt_s: float, *,
               reference_rate: float = 0.0, saturation: int = 0, integrate: bool = True) -> float:
        """One step. error = setpoint - measurement; measured_rate = d(measurement)/dt.

        saturation: +1 if what this output drives is at its upper limit, -1 lower, 0 free.
        Returns kp e + I + kd (reference_rate - measured_rate), clamped to +-out_limit.
        """
        rate = self._filter(measured_rate, dt_s)
        p_term = self.kp * error
        d_term = self.kd * (reference_rate - rate)
        if integrate and self.ki != 0.0:
            step = self.ki * error * dt_s
            # Anti-windup: do not grow into a saturation, only out of it.
            if not ((saturation > 0 and step > 0.0) or (saturation < 0 and step < 0.0)):
                unclamped = p_term + self.integral + step + d_term
                if not ((unclamped > self.out_limit and step > 0.0) or
                        (unclamped < -self.out_limit and step < 0.0)):
                    self.integral = min(self.i_limit, max(-self.i_limit, self.integral + step))
        out = p_term + self.integral + d_term
        if out > self.out_limit:
            return self.out_limit
        if out < -self.out_limit:
            return -self.out_limit
        return out
