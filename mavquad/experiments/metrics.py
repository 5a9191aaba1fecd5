"""Step-response figures per degree of freedom: rise time (10-90 %), settling time
(last entry into the band), overshoot and steady-state error.

Settled means settled: the response enters the band for the last time and stays in it to
the end of the run, *and* the run goes on long enough after that entry to tell a settled
response from one passing through the band -- HOLD_S (1 s), or HOLD_FRACTION (20 %) of
the run where that is shorter.  A crossing (in the band only in its last samples), a slow
creep that reaches the band just before the end, and a limit cycle wider than the band
are all "not settled" (NaN), however close the last sample is.

Band: 2 % of the step, or an absolute floor where that is tighter: 2 cm for positions,
0.5 deg for angles (so a 1 m step settles into +-2 cm, a 30 deg yaw step into +-0.5 deg,
and roll/pitch, whose setpoint ends where it started, into +-0.5 deg).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

POSITION_BAND_M = 0.02
ANGLE_BAND_RAD = math.radians(0.5)
BAND_FRACTION = 0.02
HOLD_S = 1.0                 # time in the band after the last entry, at least ...
HOLD_FRACTION = 0.2          # ... or this share of the run, where that is shorter


def required_hold_s(run_s: float) -> float:
    """How long a response must stay in the band after its last entry to count as settled."""
    return min(HOLD_S, HOLD_FRACTION * run_s)


class StepMetrics(NamedTuple):
    step: float               # final setpoint - initial value
    band: float               # half-width of the settling band
    rise_time_s: float        # NaN when there is no step or it never rises to 90 %
    settling_time_s: float    # NaN: not settled (outside at the end, or in too briefly)
    overshoot_pct: float      # beyond the final setpoint, % of the step (NaN: no step)
    steady_state_error: float # |mean over the last 10 % of the run - setpoint|
    peak_error: float         # max |value - setpoint| after t = 0

    @property
    def settled(self) -> bool:
        return not math.isnan(self.settling_time_s)


def step_metrics(t_s: np.ndarray, value: np.ndarray, setpoint: float, *, angle: bool = False,
                 start: float | None = None) -> StepMetrics:
    """start: where the step was commanded from (the setpoint before it); None: the first
    value, which is the same for a vehicle at rest there on ideal sensors.  On realistic
    ones the first value is the noise's (a roll "step" of 2 deg, a 1 m step of 0.95 m), so
    `mavquad sim` passes the commanded start."""
    t_s = np.asarray(t_s, dtype=float)
    value = np.asarray(value, dtype=float)
    err = value - setpoint
    if angle:
        err = (err + math.pi) % (2 * math.pi) - math.pi
    if start is None:
        err0 = float(err[0])
    else:
        err0 = start - setpoint
        if angle:
            err0 = (err0 + math.pi) % (2 * math.pi) - math.pi
    step = -err0
    floor = ANGLE_BAND_RAD if angle else POSITION_BAND_M
    band = min(BAND_FRACTION * abs(step), floor) if abs(step) > 1e-9 else floor
    outside = np.nonzero(np.abs(err) > band)[0]
    run_s = float(t_s[-1] - t_s[0])
    if len(outside) == 0:
        settling = 0.0
    elif outside[-1] == len(err) - 1:
        settling = math.nan
    else:
        settling = float(t_s[outside[-1] + 1] - t_s[0])
        if run_s - settling < required_hold_s(run_s) - 1e-9:   # passing through, not settled
            settling = math.nan
    rise = overshoot = math.nan
    if abs(step) > 1e-9:
        progress = (err - err0) / step              # 0 at start, 1 at the setpoint
        above10 = np.nonzero(progress >= 0.1)[0]
        above90 = np.nonzero(progress >= 0.9)[0]
        if len(above10) and len(above90):
            rise = float(t_s[above90[0]] - t_s[above10[0]])
        overshoot = max(0.0, float(np.max(progress)) - 1.0) * 100.0
    tail = max(1, len(err) // 10)
    sse = abs(float(np.mean(err[-tail:])))
    return StepMetrics(step, band, rise, settling, overshoot, sse, float(np.max(np.abs(err))))
