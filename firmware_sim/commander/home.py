"""Home: RTL's target and the HOME_POSITION message.  It starts at the boot position (the
local frame's origin), moves to where the vehicle is at arming unless a client set it
(DO_SET_HOME: `locked`), and is kept in the ModeContext ([deg, deg, m AMSL] and the local
paper frame) for the modes to read."""
from __future__ import annotations

import math

from firmware_sim import frames
from firmware_sim.modes.context import ModeContext

MAX_HOME_HEIGHT_M = 10000.0


class Home:
    def __init__(self, ctx: ModeContext):
        self.ctx = ctx
        self.reset()

    def reset(self) -> None:
        """At boot: the origin, not locked."""
        self.ctx.home = self.ctx.origin
        self.ctx.home_pos = (0.0, 0.0, 0.0)
        self.locked = False

    def set_here(self) -> None:
        """Where the vehicle is now (needs a sample)."""
        ctx = self.ctx
        e = ctx.est
        n, east, d = frames.ned_from_paper(e.x_m, e.y_m, e.z_m)
        ctx.home = frames.global_from_ned(n, east, d, *ctx.origin)
        ctx.home_pos = (e.x_m, e.y_m, e.z_m)

    def set(self, lat_deg: float, lon_deg: float, alt_m: float) -> str | None:
        """DO_SET_HOME at a point: refused (with the reason) when not finite, out of range or
        farther than HOME_MAX_DIST from the origin."""
        ctx = self.ctx
        if not all(math.isfinite(v) for v in (lat_deg, lon_deg, alt_m)):
            return "home not finite"
        if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
            return "home latitude/longitude out of range"
        ned = frames.ned_from_global(lat_deg, lon_deg, alt_m, *ctx.origin)
        pos = frames.paper_from_ned(*ned)
        if math.hypot(pos[0], pos[1]) > ctx.params["HOME_MAX_DIST"] or abs(pos[2]) > MAX_HOME_HEIGHT_M:
            return "home too far from the local origin"
        ctx.home = (float(lat_deg), float(lon_deg), float(alt_m))
        ctx.home_pos = pos
        self.locked = True
        return None

    def set_current(self) -> str | None:
        """DO_SET_HOME with param1 = 1: here."""
        if self.ctx.sample is None:
            return "no position yet"
        self.set_here()
        self.locked = True
        return None
