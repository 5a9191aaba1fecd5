"""The arming checks: why arming would be refused now (also SYS_STATUS's PREARM_CHECK bit),
in the order a pilot should fix them; each refusal is one short sentence."""
from __future__ import annotations

import math
from typing import Callable, Iterable

from firmware_sim.commander.fence_monitor import FenceMonitor
from firmware_sim.control.gains import gain_inconsistency
from firmware_sim.modes.base import Mode
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.pilot import pilot_climb


def prearm_reason(ctx: ModeContext, mode: Mode, fence: FenceMonitor,
                  extra: Iterable[Callable[[], str | None]] = ()) -> str | None:
    """Why arming in `mode` would be refused now, or None."""
    p, s = ctx.params, ctx.sample
    if s is None:
        return "no sensor data yet"
    e = s.estimate
    if not all(math.isfinite(v) for v in e):
        return "navigation solution not valid"
    if not mode.armable:
        return f"mode {mode.name} is not armable"
    if not ctx.land_detector.landed:
        return "not landed"
    reason = mode.arming_reason(ctx)
    if reason:
        return reason
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(e.phi_rad) * math.cos(e.theta_rad)))))
    if tilt > p["ARM_TILT_DEG"]:
        return f"tilted {tilt:.0f} deg (max {p['ARM_TILT_DEG']:.0f})"
    if math.isfinite(s.battery_v) and p["BATT_ARM_VOLT"] > 0.0 and s.battery_v < p["BATT_ARM_VOLT"]:
        return f"battery low: {s.battery_v:.1f} V < {p['BATT_ARM_VOLT']:.1f} V"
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
        return "throttle too high"
    if mode.pilot_climb and pilot_climb(ctx, ctx.sticks_now()[2]) > 0.0:
        return "throttle too high"
    for check in extra:
        reason = check()
        if reason:
            return reason
    return None
