"""GUIDED_NOGPS (ArduCopter mode 20): GUIDED flown on attitude targets alone, for vehicles
without a position (ArduCopter/mode_guided_nogps.cpp: init starts angle control; only
SET_ATTITUDE_TARGET steers it).  Position, velocity and reposition targets and the take-off
command are refused; it arms (allows_arming true) and needs no position estimate.  The
attitude targets and their timeout are GUIDED's (modes/guided.py), the thrust read as
ArduCopter reads it (mavlink/setpoints.py thrust_as_climb)."""
from __future__ import annotations

from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.guided import Guided

REFUSAL = "GUIDED_NOGPS: attitude targets only"


class GuidedNoGps(Guided):
    name = "GUIDED_NOGPS"
    requires_position = False
    keeps_takeoff = False

    def __init__(self) -> None:
        super().__init__(offboard=False)

    def takeoff(self, ctx: ModeContext, alt_m):
        return REFUSAL

    def reposition(self, ctx: ModeContext, pos_ned_m, yaw_rad):
        return REFUSAL

    def set_position_target(self, ctx: ModeContext, *args, **kw):
        return REFUSAL
