"""STABILIZE (PX4: Stabilized/Manual): sticks -> roll/pitch angles, yaw stick -> yaw rate,
throttle -> U1: an AttitudeSetpoint, the attitude loop (eq. 46-47) alone."""
from __future__ import annotations

from firmware_sim.modes.base import Mode
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.pilot import pilot_yaw, stick_angles, stick_thrust
from firmware_sim.types import AttitudeSetpoint


class Stabilize(Mode):
    name = "STABILIZE"
    requires_position = False
    manual_throttle = True

    def entry_reason(self, ctx: ModeContext) -> str | None:
        if ctx.armed and not ctx.land_detector.landed and not ctx.sticks_fresh():
            return "STABILIZE needs manual control input"
        return None

    def run(self, ctx: ModeContext, dt: float) -> AttitudeSetpoint:
        est = ctx.est
        x, y, z, r = ctx.sticks_now() if ctx.sticks_fresh() else (0.0, 0.0, 0.0, 0.0)
        phi, theta = stick_angles(ctx, x, y)
        if ctx.land_detector.landed:
            ctx.yaw.reset(est.psi_rad)        # no heading wind-up on the ground
        else:
            pilot_yaw(ctx, r, dt)
        ctx.flight.flying = not ctx.land_detector.landed
        thrust = max(ctx.params["MOT_SPIN_ARM"] * ctx.hover_n(),
                     stick_thrust(z, ctx.hover_n(), ctx.max_n()))
        return AttitudeSetpoint(phi, theta, ctx.yaw.psi, ctx.yaw.rate, thrust)
