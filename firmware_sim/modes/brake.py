"""BRAKE (PX4: Hold): decelerate to a stop at BRAKE_ACCEL_M_S2 and hold there.  AUTO ends
a mission this way, and failsafes hold with it."""
from __future__ import annotations

import math

from firmware_sim.modes.base import LEASH_XY_M, LEASH_Z_M, Mode, check_touchdown, ground_idle, pos_setpoint
from firmware_sim.modes.context import ModeContext

BRAKE_ACCEL_M_S2 = 5.0        # BRAKE's deceleration (ArduCopter: 7.5 m/s^2), within 35 deg tilt


def brake_step(ctx: ModeContext, dt: float):
    """One step of stopping and holding (BRAKE, and AUTO's holds)."""
    est = ctx.est
    if not ctx.flight.flying:
        return ground_idle(ctx, est)
    if check_touchdown(ctx):
        return ground_idle(ctx, est)
    h, up, dn = ctx.wp_speeds()
    t = ctx.traj
    t.step_xy(dt, max(h, math.hypot(*t.vel[:2])), BRAKE_ACCEL_M_S2, vel_cmd=(0.0, 0.0))
    t.step_z(dt, max(up, t.vel[2]), max(dn, -t.vel[2]), ctx.params["WP_ACC_Z"], vel_cmd=0.0)
    t.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
    ctx.yaw.step_rate(0.0, math.inf, dt)
    return pos_setpoint(ctx)


class Brake(Mode):
    name = "BRAKE"

    def run(self, ctx: ModeContext, dt: float):
        return brake_step(ctx, dt)
