"""RTL (PX4: Return): climb to RTL_ALT_M, fly home or to the nearest rally point (rally.py:
ArduPilot Copter's RALLY_LIMIT_KM / RALLY_INCL_HOME rule, at max(RTL altitude, rally
altitude)), then land there.  `ReturnPath` is the return itself, which AUTO's
NAV_RETURN_TO_LAUNCH flies too.  Phases: "climb" (set on entry; the first step chooses the
destination) -> "ascend" (climb in place) -> "return" -> "land".

With the altitude fence on, the return altitude is capped below it (ctx.rtl_z_cap, the
fence monitor's rule: ArduPilot's mode_rtl caps RTL_ALT_M below the fence the same way).
"""
from __future__ import annotations

import math

from firmware_sim.modes.base import Mode, pos_setpoint
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.land import LandDescent
from firmware_sim.nav.mission import RALLY
from firmware_sim.nav.rally import Destination, choose_destination, points_from_items


class ReturnPath:
    """Climb, return to home or a rally point, land: the state of one return."""

    def __init__(self) -> None:
        self.phase = "land"
        self.xy = (0.0, 0.0)          # where the return started (the climb is in place)
        self.z = 0.0                  # the return altitude [m, up]
        self.dest: Destination | None = None
        self.descent = LandDescent()

    def start(self, ctx: ModeContext, flying: bool) -> None:
        est = ctx.est
        self.phase = "climb" if flying else "land"
        self.xy = (est.x_m, est.y_m)
        alt = ctx.params["RTL_ALT_M"]
        self.z = est.z_m if alt <= 0.0 else max(est.z_m, ctx.home_pos[2] + alt)
        self.descent.xy = (ctx.home_pos[0], ctx.home_pos[1])

    def choose(self, ctx: ModeContext) -> Destination:
        """The first step of a return: home or the nearest rally point (rally.py), from
        here; the return altitude becomes max(the entry's, the rally point's)."""
        est, p = ctx.est, ctx.params
        fence = ctx.enabled_fence()
        allowed = None
        if fence is not None:              # AP_Rally::is_valid: inside an enabled fence
            allowed = lambda pos: fence.breach(pos)[0] == 0
        points = points_from_items(ctx.mission.items[RALLY], ctx.origin, ctx.home[2], allowed)
        dest = choose_destination((est.x_m, est.y_m), ctx.home_pos[:2], points,
                                  p["RALLY_LIMIT_KM"], p["RALLY_INCL_HOME"] >= 1)
        self.dest = dest
        self.descent.xy = (dest.x, dest.y)
        if dest.point is not None:
            self.z = max(self.z, dest.point.z)
        self.phase = "ascend"
        return dest

    def estimator_reset(self, ctx: ModeContext, dxy) -> None:
        """The climb, the return and their altitude are absolute goals in both autopilots
        (ArduCopter's ModeRTL flies them with AC_WPNav, PX4's RTL with the navigator's
        triplets): they stay and the vehicle flies the difference; the final descent holds
        its point as LAND does (LandDescent.estimator_reset)."""
        if self.phase == "land":
            self.descent.estimator_reset(ctx, dxy)

    def step(self, ctx: ModeContext, dt: float):
        self.z = min(self.z, ctx.rtl_z_cap())
        if self.phase == "land" or not ctx.flight.flying:
            self.phase = "land"
            return self.descent.step(ctx, dt)
        est, p, t = ctx.est, ctx.params, ctx.traj
        h, up, dn = ctx.wp_speeds()
        if p["RTL_SPEED_MS"] > 0.0 and ctx.speed_h is None:
            h = p["RTL_SPEED_MS"]
        radius = p["WP_RADIUS_M"]
        if self.phase == "climb":
            self.choose(ctx)
        dest = self.dest
        if self.phase == "ascend":
            t.step_xy(dt, h, p["WP_ACC"], target=self.xy)
            t.step_z(dt, up, dn, p["WP_ACC_Z"], target=self.z)
            if abs(est.z_m - self.z) < radius and abs(t.pos[2] - self.z) < 0.05:
                self.phase = "return"
        if self.phase == "return":
            t.step_xy(dt, h, p["WP_ACC"], target=(dest.x, dest.y))
            t.step_z(dt, up, dn, p["WP_ACC_Z"], target=self.z)
            d_vehicle = math.hypot(est.x_m - dest.x, est.y_m - dest.y)
            d_sp = math.hypot(t.pos[0] - dest.x, t.pos[1] - dest.y)
            if d_vehicle < radius and d_sp < 0.05:
                self.phase = "land"
                self.descent.xy = (dest.x, dest.y)
                ctx.message(6, f"RTL: {dest.name} reached, landing")
        ctx.yaw.step_rate(0.0, math.inf, dt)
        return pos_setpoint(ctx)


class Rtl(Mode):
    name = "RTL"
    armable = False

    def __init__(self) -> None:
        self.path = ReturnPath()

    def enter(self, ctx: ModeContext) -> None:
        self.path.start(ctx, ctx.flight.flying)

    def run(self, ctx: ModeContext, dt: float):
        return self.path.step(ctx, dt)

    def estimator_reset(self, ctx: ModeContext, dxy, dz) -> None:
        super().estimator_reset(ctx, dxy, dz)
        self.path.estimator_reset(ctx, dxy)

    def in_landing(self, ctx: ModeContext) -> bool:
        return self.path.phase == "land"

    def lands(self, ctx: ModeContext) -> bool:
        return True
