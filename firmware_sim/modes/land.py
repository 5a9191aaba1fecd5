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

    def estimator_reset(self, ctx: ModeContext, dxy) -> None:
        """ArduCopter holds a landing's x/y in its loiter controller (ArduCopter/mode.cpp
        land_run_horizontal_control -> AC_Loiter::update -> input_vel_accel_xy, a target
        handle_ekf_xy_reset moves): the point moves with the estimate.  PX4 lands on
        FlightTaskAuto's _land_position, taken from the navigator's triplet (a latitude and
        longitude, which the reset does not move): the point stays and the vehicle flies
        the difference."""
        if dxy is not None and ctx.profile == "ardupilot":
            self.xy = (self.xy[0] + dxy[0], self.xy[1] + dxy[1])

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

    def estimator_reset(self, ctx: ModeContext, dxy, dz) -> None:
        super().estimator_reset(ctx, dxy, dz)
        self.descent.estimator_reset(ctx, dxy)

    def in_landing(self, ctx: ModeContext) -> bool:
        return True

    def lands(self, ctx: ModeContext) -> bool:
        return True
