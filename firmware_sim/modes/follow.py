"""FOLLOW in the px4 profile (PX4: Follow Me, AUTO / FOLLOW_TARGET): keep station on a moving
target that a ground station streams as FOLLOW_TARGET messages (MAVSDK's follow_me plugin,
QGC).  Paper frame, SI, vehicle time.  (The ardupilot profile's FOLLOW is ArduCopter's, a
different mode: follow_lead.py.)

As PX4's FlightTaskAutoFollowTarget (src/modules/flight_mode_manager/tasks/AutoFollowTarget,
parameters FLW_TGT_*): the vehicle flies to FLW_TGT_DST metres from the target in the
direction FLW_TGT_FA [deg] from the target's heading (180: behind it, 0: in front, 90: to
its right), FLW_TGT_HT metres above home (FLW_TGT_ALT_M 0, PX4's default "2D tracking") or
above the target (2, "3D tracking"), moving with the target's velocity, at most
FLW_TGT_MAX_VEL faster, and faces it.  The target's heading is its course while it moves
faster than HEADING_SPEED_M_S, the last one otherwise (north at first).  Without a target
message for TARGET_TIMEOUT_S the vehicle holds where it is, as PX4 does ("follow target
lost": it hovers), and follows again when messages return.  Only in flight; not armable.
More than ALT_ACCEPTANCE_M from the height it wants, it gets there before it moves
sideways; below MINIMUM_SAFETY_ALTITUDE_M above home (PX4 reads a distance sensor or home)
it stops moving sideways and climbs at EMERGENCY_ASCENT_M_S (a 3D follow of a target on
lower ground would otherwise fly it into the ground: MAVSDK's follow_me_example.py sends a
target 8 m below PX4 SITL's home with an 8 m follow height).

FOLLOW_PX4_PARAMS is the one table of the FLW_TGT_* parameters (PX4's
follow_target_params.c): the commander adds it to the px4 profile's store, the mode reads
ctx.params.
"""
from __future__ import annotations

import math

from firmware_sim.modes.base import Mode, check_touchdown, ground_idle, pos_setpoint
from firmware_sim.modes.brake import brake_step
from firmware_sim.modes.context import ModeContext
from firmware_sim import frames
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

TARGET_TIMEOUT_S = 2.5
HEADING_SPEED_M_S = 0.5
# FlightTaskAutoFollowTarget.hpp: MINIMUM_SAFETY_ALTITUDE, EMERGENCY_ASCENT_SPEED,
# ALT_ACCEPTANCE_THRESHOLD
MINIMUM_SAFETY_ALTITUDE_M = 1.0
EMERGENCY_ASCENT_M_S = 0.5
ALT_ACCEPTANCE_M = 3.0

FOLLOW_PX4_PARAMS: list[ParamDef] = [
    ParamDef("FLW_TGT_HT", F, 8.0, "m", 1.0, 100.0, "Follow Me: height above home (or the target)"),
    ParamDef("FLW_TGT_DST", F, 8.0, "m", 1.0, 100.0, "Follow Me: distance from the target"),
    ParamDef("FLW_TGT_FA", F, 180.0, "deg", -180.0, 180.0,
             "Follow Me: angle from the target's heading, clockwise (180: behind)"),
    ParamDef("FLW_TGT_ALT_M", I, 0, "", 0, 2, "Follow Me altitude: 0 above home, 2 above the target"),
    ParamDef("FLW_TGT_MAX_VEL", F, 5.0, "m/s", 0.0, 20.0, "Follow Me: speed above the target's to catch up"),
    ParamDef("FLW_TGT_RS", F, 0.1, "", 0.0, 1.0, "Follow Me: responsiveness (accepted, no effect in mavquad)"),
]


class Follow(Mode):
    name = "FOLLOW"
    armable = False

    def __init__(self) -> None:
        self.target = None               # (x, y, z, vx, vy, vz) [paper frame] and its time
        self.target_us = -(2 ** 62)
        self.heading = 0.0               # the target's heading [rad, paper psi]

    def set_target(self, ctx: ModeContext, report) -> None:
        """A FOLLOW_TARGET (commander/api.py LeadReport; PX4 follows no GLOBAL_POSITION_INT)."""
        if report.kind != "FOLLOW_TARGET":
            return
        pos = frames.paper_from_ned(*report.pos_ned_m)
        vel = frames.paper_from_ned(*report.vel_ned_m_s)
        vx, vy = (vel[0], vel[1]) if all(math.isfinite(v) for v in vel[:2]) else (0.0, 0.0)
        if math.hypot(vx, vy) > HEADING_SPEED_M_S:
            self.heading = math.atan2(vy, vx)
        vz = vel[2] if math.isfinite(vel[2]) else 0.0
        self.target = (pos[0], pos[1], pos[2], vx, vy, vz)
        self.target_us = ctx.t_us

    def entry_reason(self, ctx: ModeContext) -> str | None:
        if not (ctx.armed and ctx.flight.flying):
            return "Follow needs the vehicle flying"
        return None

    def run(self, ctx: ModeContext, dt: float):
        est = ctx.est
        if not ctx.flight.flying or check_touchdown(ctx):
            return ground_idle(ctx, est)
        if self.target is None or ctx.t_us - self.target_us > TARGET_TIMEOUT_S * 1e6:
            return brake_step(ctx, dt)                     # target lost: hold
        x, y, z, vx, vy, vz = self.target
        p = ctx.params
        dist = p["FLW_TGT_DST"]
        side = self.heading + math.radians(-p["FLW_TGT_FA"])   # FA: clockwise (NED)
        want = (x + dist * math.cos(side), y + dist * math.sin(side))
        want_z = (z if int(p["FLW_TGT_ALT_M"]) == 2 else ctx.home_pos[2]) + p["FLW_TGT_HT"]
        h, up, dn = ctx.wp_speeds()
        speed = math.hypot(vx, vy) + p["FLW_TGT_MAX_VEL"]
        t = ctx.traj
        height = est.z_m - ctx.home_pos[2]
        if height < MINIMUM_SAFETY_ALTITUDE_M:               # emergency ascent
            t.step_xy(dt, speed, p["WP_ACC"], vel_cmd=(0.0, 0.0))
            t.step_z(dt, EMERGENCY_ASCENT_M_S, dn, p["WP_ACC_Z"], vel_cmd=EMERGENCY_ASCENT_M_S)
        else:
            if abs(est.z_m - want_z) > ALT_ACCEPTANCE_M:     # the height first
                t.step_xy(dt, speed, p["WP_ACC"], vel_cmd=(0.0, 0.0))
            else:
                t.step_xy(dt, speed, p["WP_ACC"], target=want, target_vel=(vx, vy))
            t.step_z(dt, up, dn, p["WP_ACC_Z"], target=want_z)
        face = math.atan2(y - t.pos[1], x - t.pos[0])
        ctx.yaw.step_to(face, math.radians(p["NAV_YAW_RATE"]), dt)
        return pos_setpoint(ctx)
