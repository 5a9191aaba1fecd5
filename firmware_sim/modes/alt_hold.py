"""ALT_HOLD (PX4: Altitude): sticks -> roll/pitch, fed forward through eq. 44 as the
horizontal accelerations eq. 43 gives for those angles, on velocity-only x/y axes whose
error is zero; the throttle stick is a climb rate and eq. 45's z loop holds the altitude."""
from __future__ import annotations

import math

from firmware_sim.modes.base import LEASH_Z_M
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.pilot import accel_for_tilt, stick_angles
from firmware_sim.modes.pilot_hold import PilotHoldMode
from firmware_sim.types import NAN, PositionSetpoint


class AltHold(PilotHoldMode):
    name = "ALT_HOLD"
    requires_position = False

    def enter(self, ctx: ModeContext) -> None:
        # the held x/y integrators would tilt the sticks' zero
        ctx.cascade.reset_horizontal_integrators()

    def fly(self, ctx: ModeContext, dt: float, x: float, y: float, climb: float):
        est, p, t = ctx.est, ctx.params, ctx.traj
        t.step_z(dt, p["PILOT_SPD_UP"], p["PILOT_SPD_DN"], p["PILOT_ACC_Z"], vel_cmd=climb)
        t.leash((est.x_m, est.y_m, est.z_m), math.inf, LEASH_Z_M)
        phi, theta = stick_angles(ctx, x, y)
        ax, ay = accel_for_tilt(phi, theta, est.psi_rad, ctx.g())
        # x/y: velocity-only axes with zero velocity error, so the D and (held, reset on
        # entry) I terms vanish and the stick's acceleration is what eq. 44 tilts for.
        return PositionSetpoint(NAN, NAN, t.pos[2], est.vx_m_s, est.vy_m_s, t.vel[2],
                                ax, ay, t.acc[2], ctx.yaw.psi, ctx.yaw.rate)
