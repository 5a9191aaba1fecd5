"""The arming checks: why arming would be refused now (also SYS_STATUS's PREARM_CHECK bit),
in the order a pilot should fix them; each refusal is one short sentence.

A refusal is a `Reason`: the sentence, plus a key naming the check, so that a profile's
MAVLink layer can say it in its autopilot's words (mavlink/personality.py: ArduCopter's
"Arm: Leaning", PX4's "Arming denied: throttle above center").  It is a str, so every
caller that only wants the sentence keeps working."""
from __future__ import annotations

import math
from typing import Callable, Iterable

from firmware_sim.commander.fence_monitor import FenceMonitor
from firmware_sim.control.gains import gain_inconsistency
from firmware_sim.modes.base import Mode
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.pilot import pilot_climb
from firmware_sim.types import Reason


def estimator_reason(est, mode: Mode) -> Reason | None:
    """The estimator's part of the checks (realistic sensors; `est` an EstimatorStatus):
    no arming before the attitude has settled (ArduCopter AP_Arming_Copter
    mandatory_gps_checks -> "AHRS: EKF3 still initialising"; PX4 estimatorCheck.cpp
    "ekf2 missing data"), nor, in a mode that flies the position controller (ArduCopter's
    Mode::requires_GPS), before the GPS is used ("Need Position Estimate"; PX4 "Estimator
    not using GPS")."""
    if not est.attitude_ok:
        return Reason("estimator still initialising", "ekf_init")
    if mode.requires_position and not est.pos_horiz_ok:
        return Reason("need a position estimate (estimator not using GPS)", "ekf_no_gps")
    return None


def prearm_reason(ctx: ModeContext, mode: Mode, fence: FenceMonitor,
                  extra: Iterable[Callable[[], str | None]] = (), estimator=None) -> str | None:
    """Why arming in `mode` would be refused now, or None.  estimator: the estimator's
    EstimatorStatus with realistic sensors, None with ideal ones."""
    p, s = ctx.params, ctx.sample
    if s is None:
        return Reason("no sensor data yet", "no_data")
    if estimator is not None:
        reason = estimator_reason(estimator, mode)
        if reason:
            return reason
    e = s.estimate
    if not all(math.isfinite(v) for v in e):
        return Reason("navigation solution not valid", "no_position")
    if not mode.armable:
        return Reason(f"mode {mode.name} is not armable", "mode_not_armable", mode.name)
    if not ctx.land_detector.landed:
        return "not landed"
    reason = mode.arming_reason(ctx)
    if reason:
        return reason
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(e.phi_rad) * math.cos(e.theta_rad)))))
    if tilt > p["ARM_TILT_DEG"]:
        return Reason(f"tilted {tilt:.0f} deg (max {p['ARM_TILT_DEG']:.0f})", "leaning")
    if math.isfinite(s.battery_v) and p["BATT_ARM_VOLT"] > 0.0 and s.battery_v < p["BATT_ARM_VOLT"]:
        return Reason(f"battery low: {s.battery_v:.1f} V < {p['BATT_ARM_VOLT']:.1f} V", "battery")
    if p["BATT_CRT_VOLT"] > 0.0 and p["BATT_LOW_VOLT"] > 0.0 and p["BATT_LOW_VOLT"] <= p["BATT_CRT_VOLT"]:
        return "parameters inconsistent: BATT_LOW_VOLT must exceed BATT_CRT_VOLT"
    if p["LAND_SPD_MS"] > p["WP_SPD_DN"] and p["LAND_SPD_HIGH_MS"] == 0.0:
        return "parameters inconsistent: LAND_SPD_MS exceeds WP_SPD_DN"
    if ctx.max_n() < 1.1 * ctx.hover_n():
        return "parameters inconsistent: thrust-to-weight ratio below 1.1"
    gains = gain_inconsistency(p)
    if gains:
        return f"parameters inconsistent: {gains}"
    reason = fence.arming_reason()
    if reason:
        return reason
    if mode.manual_throttle and ctx.sticks_fresh() and ctx.sticks.last[2] > 0.1:
        return Reason("throttle too high", "throttle")
    if mode.pilot_climb and pilot_climb(ctx, ctx.sticks_now()[2]) > 0.0:
        return Reason("throttle too high", "throttle", climb_rate=True)
    for check in extra:
        reason = check()
        if reason:
            return reason
    return None
