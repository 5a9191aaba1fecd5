"""The PID block of eq. 42, as the cascade uses it (eq. 45, 46).

- derivative on the measurement (no derivative kick on a setpoint step): the D term is
  kd * (reference rate - measured rate), the measured rate low-pass filtered;
- integrator clamped to +-i_limit and frozen while the output it feeds is saturated in
  the direction the error pushes (anti-windup fed back from the mixer, AC_PID's `limit`);
- integration only while |error| <= i_zone (integrator separation: a large step's
  transient does not charge the integrator, which is there for steady offsets such as a
  mass the firmware does not know);
- output clamped to +-out_limit; reset().
Time is an argument (dt_s), never a clock read.
"""
from __future__ import annotations

import math


class PID:
    __slots__ = ("kp", "ki", "kd", "i_limit", "i_zone", "out_limit", "d_cutoff_hz",
                 "integral", "_rate_filtered", "_has_rate")

    def __init__(self, kp: float, ki: float, kd: float, *, i_limit: float = math.inf,
                 out_limit: float = math.inf, d_cutoff_hz: float = 0.0, i_zone: float = math.inf):
        self.kp, self.ki, self.kd = kp, ki, kd
        self.i_limit, self.out_limit, self.d_cutoff_hz = i_limit, out_limit, d_cutoff_hz
        self.i_zone = i_zone         # integrate only while |error| <= i_zone
        self.integral = 0.0          # the integral term itself (ki * int e dt), output units
        self._rate_filtered = 0.0
        self._has_rate = False

    def reset(self) -> None:
        self.integral = 0.0
        self._rate_filtered = 0.0
        self._has_rate = False

    def set_gains(self, kp: float, ki: float, kd: float) -> None:
        self.kp, self.ki, self.kd = kp, ki, kd

    def update(self, error: float, measured_rate: float, dt_s: float,
               reference_rate: float = 0.0, saturation: int = 0) -> float:
        """One step. error = setpoint - measurement; measured_rate = d(measurement)/dt.

        saturation: +1 if what this output drives is at its upper limit, -1 lower, 0 free.
        Returns kp e + I + kd (reference_rate - measured_rate), clamped to +-out_limit.
        """
        # First-order low-pass on the measured rate (the derivative path only).
        if self.d_cutoff_hz > 0.0 and self._has_rate:
            rc = 1.0 / (6.283185307179586 * self.d_cutoff_hz)
            rate = self._rate_filtered = self._rate_filtered + (dt_s / (rc + dt_s)) * (
                measured_rate - self._rate_filtered)
        else:
            rate = self._rate_filtered = measured_rate
            self._has_rate = True
        p_d = self.kp * error + self.kd * (reference_rate - rate)
        ki = self.ki
        if ki != 0.0 and -self.i_zone <= error <= self.i_zone:
            step = ki * error * dt_s
            # Anti-windup: never grow into a saturation (the mixer's or our own output
            # limit), only out of it.
            if step > 0.0:
                if saturation <= 0 and p_d + self.integral + step <= self.out_limit:
                    self.integral = min(self.i_limit, self.integral + step)
            elif step < 0.0:
                if saturation >= 0 and p_d + self.integral + step >= -self.out_limit:
                    self.integral = max(-self.i_limit, self.integral + step)
        out = p_d + self.integral
        if out > self.out_limit:
            return self.out_limit
        if out < -self.out_limit:
            return -self.out_limit
        return out
