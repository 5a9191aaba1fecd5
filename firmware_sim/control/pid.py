"""The PID block of eq. 42, as the cascade uses it (eq. 45, 46).

- derivative on the measurement by default (no derivative kick on a setpoint step): the D
  term is kd * (reference rate - measured rate), the measured rate low-pass filtered.
  This departs from eq. 42, which prints K_D de/dt; `d_on_error` selects eq. 42's form as
  Simulink's PID block flies it: kd times the error's derivative through the block's
  first-order filter N s / (s + N), discretised by backward Euler (Simulink's discrete
  "Filter method"), y_k = (y_{k-1} + N (e_k - e_{k-1})) / (1 + N dt); N = 0: no filter,
  y_k = (e_k - e_{k-1}) / dt.  After reset() the previous error is 0, as the block's zero
  initial state has it: a setpoint step at the first update kicks, as at t = 0 in Simulink;
- integrator clamped to +-i_limit and frozen while the output it feeds is saturated in
  the direction the error pushes (anti-windup fed back from the mixer, AC_PID's `limit`);
- integration only while |error| <= i_zone (integrator separation: a large step's
  transient does not charge the integrator, which is there for steady offsets such as a
  mass the firmware does not know);
- output clamped to +-out_limit; reset().
Time is an argument (dt_s), never a clock read.

The step is written once, `pid_update(p, ..., xp=)` against an array namespace
(firmware_sim.xp): PID.update is its scalar form (one vehicle, plain floats), the batch's
PIDArrays.update (batch_cascade.py) calls it with numpy arrays, one element per vehicle.
"""
from __future__ import annotations

import math

from firmware_sim.xp import scalar_form


def derivative_filter(d_cutoff_hz, xp):
    """(on, rc [s]) of the D path's first-order low-pass: on where d_cutoff_hz > 0."""
    on = d_cutoff_hz > 0.0
    return on, 1.0 / (6.283185307179586 * xp.where(on, d_cutoff_hz, 1.0))


def pid_update(p, error, measured_rate, dt_s, reference_rate=0.0, saturation=0, *, xp):
    """One step of p (a PID, or PIDArrays for N vehicles). error = setpoint - measurement;
    measured_rate = d(measurement)/dt.

    saturation: +1 if what this output drives is at its upper limit, -1 lower, 0 free.
    Returns kp e + I + kd (reference_rate - measured_rate), clamped to +-out_limit.
    """
    # First-order low-pass on the measured rate (the derivative path only).
    on = p._filtered
    if xp.any(on) and p._has_rate:
        rf = p._rate_filtered
        rc = p._rc
        if rc.__class__ is float:        # one vehicle: two flops cost less than a look-up
            alpha = dt_s / (rc + dt_s)
        else:                            # a batch: the step gain once per distinct dt
            alpha = p._alphas.get(dt_s)  # (a 400 Hz group on 1 kHz ticks: 2 and 3 ms)
            if alpha is None:
                if len(p._alphas) > 8:   # dt is whole ticks: a few values; never grows
                    p._alphas.clear()
                alpha = p._alphas[dt_s] = dt_s / (rc + dt_s)
        rate = rf + alpha * (measured_rate - rf)
        if on is not True:               # some vehicles of a batch unfiltered
            rate = xp.where(on, rate, measured_rate)
    else:
        rate = measured_rate
        p._has_rate = True
    p._rate_filtered = rate
    d_rate = reference_rate - rate
    if xp.any(p._d_on_error):      # eq. 42's K_D e', filtered as Simulink's block (above)
        n = p.d_filter_n
        de = error - p._prev_error
        d_err = xp.where(n > 0.0, (p._d_error + n * de) / (1.0 + n * dt_s), de / dt_s)
        p._d_error = d_err
        p._prev_error = error
        d_rate = xp.where(p._d_on_error, d_err, d_rate)
    p_d = p.kp * error + p.kd * d_rate
    integral = p.integral
    active = (error <= p.i_zone) & (-p.i_zone <= error)   # |error| <= i_zone, no call
    limited = p._out_limited
    if xp.any(active):
        step = p.ki * error * dt_s       # 0 (or NaN) when ki = 0: neither up nor down
        # Anti-windup: never grow into a saturation (the mixer's or our own output
        # limit), only out of it.
        if limited:
            trial = p_d + integral + step
            room_up, room_down = trial <= p.out_limit, trial >= -p.out_limit
        else:                # +-inf limits (a batch's default): the test is skipped
            room_up = room_down = True
        grown = integral + step
        integral = p.integral = xp.where(active, xp.where(
            step > 0.0,
            xp.where((saturation <= 0) & room_up, xp.minimum(p.i_limit, grown), integral),
            xp.where((step < 0.0) & (saturation >= 0) & room_down,
                     xp.maximum(-p.i_limit, grown), integral)), integral)
    out = p_d + integral
    if not limited:          # +-inf limits: the clamp and the test above are no-ops
        return out
    lim = p.out_limit
    return xp.where(out > lim, lim, xp.where(out < -lim, -lim, out))


class PID:
    __slots__ = ("kp", "ki", "kd", "i_limit", "i_zone", "out_limit", "_d_cutoff_hz",
                 "_filtered", "_rc", "integral", "_rate_filtered", "_has_rate",
                 "_d_on_error", "d_filter_n", "_d_error", "_prev_error", "_alphas")
    # One vehicle always runs the output-limit tests: an infinite limit passes every finite
    # value, and a NaN trial still holds the integrator (as it always has).
    _out_limited = True

    def __init__(self, kp: float, ki: float, kd: float, *, i_limit: float = math.inf,
                 out_limit: float = math.inf, d_cutoff_hz: float = 0.0, i_zone: float = math.inf,
                 d_on_error: bool = False, d_filter_n: float = 0.0):
        self.kp, self.ki, self.kd = kp, ki, kd
        self.i_limit, self.out_limit, self.d_cutoff_hz = i_limit, out_limit, d_cutoff_hz
        self.i_zone = i_zone         # integrate only while |error| <= i_zone
        self.integral = 0.0          # the integral term itself (ki * int e dt), output units
        self._d_on_error = bool(d_on_error)   # eq. 42's K_D e' (see the module docstring)
        self.d_filter_n = d_filter_n          # its filter N [1/s]; 0 = none
        self._rate_filtered = 0.0
        self._has_rate = False
        self._d_error = self._prev_error = 0.0

    @property
    def d_on_error(self) -> bool:
        return self._d_on_error

    @d_on_error.setter
    def d_on_error(self, value) -> None:
        self._d_on_error = bool(value)

    @property
    def d_cutoff_hz(self) -> float:
        """Cutoff of the measured-rate low-pass [Hz]; 0 = no filter."""
        return self._d_cutoff_hz

    @d_cutoff_hz.setter
    def d_cutoff_hz(self, value: float) -> None:
        self._d_cutoff_hz = value
        self._filtered, self._rc = _derivative_filter(value)
        self._alphas = {}            # dt_s -> filter step gain (for this cut-off)

    def reset(self) -> None:
        self.integral = 0.0
        self._rate_filtered = 0.0
        self._has_rate = False
        self._d_error = self._prev_error = 0.0

    def set_gains(self, kp: float, ki: float, kd: float) -> None:
        self.kp, self.ki, self.kd = kp, ki, kd

    update = scalar_form(pid_update, "PID.update")


_derivative_filter = scalar_form(derivative_filter)
