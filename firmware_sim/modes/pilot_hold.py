"""What ALT_HOLD, LOITER and POSHOLD share: the throttle stick is a climb rate, the vehicle
idles on the ground until the stick climbs, and the yaw stick turns the heading."""
from __future__ import annotations

from firmware_sim.modes.base import Mode, check_touchdown, ground_idle, liftoff
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.pilot import pilot_climb, pilot_yaw


class PilotHoldMode(Mode):
    pilot_climb = True

    def run(self, ctx: ModeContext, dt: float):
        x, y, z, r = ctx.sticks_now()
        climb, idle = self.lift_or_idle(ctx, z, r, dt)
        if idle is not None:
            return idle
        return self.fly(ctx, dt, x, y, climb)

    def fly(self, ctx: ModeContext, dt: float, x: float, y: float, climb_m_s: float):
        """Airborne: the roll/pitch sticks x, y and the climb rate from the throttle."""
        raise NotImplementedError

    def lift_or_idle(self, ctx: ModeContext, z: float, r: float, dt: float):
        """(climb rate from the throttle stick, None), or (climb, ground-idle setpoint)
        while landed and not climbing or just touched down; taking off when the stick
        climbs; the yaw stick turns the heading."""
        est = ctx.est
        climb = pilot_climb(ctx, z)
        if not ctx.flight.flying:
            if climb <= 0.0:
                return climb, ground_idle(ctx, est)
            liftoff(ctx, est)
        elif check_touchdown(ctx):
            return climb, ground_idle(ctx, est)
        pilot_yaw(ctx, r, dt)
        return climb, None
