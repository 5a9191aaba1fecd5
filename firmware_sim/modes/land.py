"""LAND (PX4: Land): hold x/y, descend at LAND_SPD_HIGH_MS (0: WP_SPD_DN) down to
LAND_ALT_LOW_M above home, then at LAND_SPD_MS, touch down.  `LandDescent` is the descent
itself, which RTL and AUTO's NAV_LAND end with."""
from __future__ import annotations

import math

from firmware_sim.modes.base import LEASH_Z_M, Mode, check_touchdown, ground_idle, pos_setpoint
from firmware_sim.modes.context import ModeContext


class LandDescent:
    """Descend onto `xy` [m; paper frame] and touch down."""

    def __init__(self) -> None:
        self.xy = (0.0, 0.0)

    def step(self, ctx: ModeContext, dt: float):
        est = ctx.est
        if not ctx.flight.flying:
            return ground_idle(ctx, est)
        if check_touchdown(ctx):
            ctx.message(6, "Land complete")
            return ground_idle(ctx, est)
        p = ctx.params
        h, _, dn = ctx.wp_speeds()
        height = est.z_m - ctx.home_pos[2]
        if height > p["LAND_ALT_LOW_M"]:
            rate = p["LAND_SPD_HIGH_MS"] or dn
        else:
            rate = p["LAND_SPD_MS"]
        t = ctx.traj
        t.step_xy(dt, h, p["WP_ACC"], target=self.xy)
        t.step_z(dt, p["WP_SPD_UP"], max(rate, dn), p["WP_ACC_Z"], vel_cmd=-rate)
        t.leash((est.x_m, est.y_m, est.z_m), math.inf, LEASH_Z_M)
        ctx.yaw.step_rate(0.0, math.inf, dt)
        return pos_setpoint(ctx)


class Land(Mode):
    name = "LAND"
    requires_position = False
    armable = False

    def __init__(self) -> None:
        self.descent = LandDescent()

    def enter(self, ctx: ModeContext) -> None:
        self.descent.xy = (ctx.est.x_m, ctx.est.y_m)

    def run(self, ctx: ModeContext, dt: float):
        return self.descent.step(ctx, dt)

    def in_landing(self, ctx: ModeContext) -> bool:
        return True

    def lands(self, ctx: ModeContext) -> bool:
        return True
