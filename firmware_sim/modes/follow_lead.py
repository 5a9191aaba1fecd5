"""FOLLOW in the ardupilot profile (ArduCopter's FOLLOW, mode 23): follow another MAVLink
system -- a lead vehicle or a ground station -- by the GLOBAL_POSITION_INT (or FOLLOW_TARGET)
messages it sends, at an offset.  Paper frame, SI, vehicle time.

As ArduCopter 4.5 (ArduCopter/mode_follow.cpp, libraries/AP_Follow/AP_Follow.cpp, read, not
copied), in two parts:

- `LeadTrack`, AP_Follow: the lead's last report and its age.  Reports count only with
  FOLL_ENABLE 1, from system FOLL_SYSID, or with FOLL_SYSID 0 from the first system heard
  (forgotten after SYSID_TIMEOUT_S of silence, AP_FOLLOW_SYSID_TIMEOUT_MS).  The MAVLink
  layer already dropped our own system's and those at lat = lon = 0.  GLOBAL_POSITION_INT's
  altitude is relative_alt above our home with FOLL_ALT_TYPE 1 (the default), alt AMSL
  with 0; its hdg is the lead's heading.  The position is projected by the reported
  velocity over the report's age; a report older than TIMEOUT_S (AP_FOLLOW_TIMEOUT_MS)
  is no lead.  A lead farther than FOLL_DIST_MAX [m, 3-D] is not followed.
- `FollowLead`, ModeFollow: the vehicle's place is the lead plus the offset FOLL_OFS_X/Y/Z
  [m; FOLL_OFS_TYPE 0: north/east/down, 1: forward/right/down of the lead's heading, which
  must then be known].  With all three offsets zero, the first time the lead is followed
  the offset is captured from where the vehicle is ("N-E-D follow offset loaded", or
  "Relative follow offset loaded" with type 1 and a heading), so the vehicle keeps its
  station instead of flying onto the lead; leaving FOLLOW forgets it.  The velocity asked
  for is the lead's plus FOLL_POS_P times the distance to that place, the relative part
  slowed to what can stop there at half the acceleration limit (AC_Avoid's limit_velocity
  with the position P gain, POS_P_1_S), the sum held to the navigation speeds (WP_SPD,
  WP_SPD_UP, WP_SPD_DN).  Without a lead the velocity asked for is zero: the vehicle stops
  and hovers, still in FOLLOW, and follows again when reports return.
  Yaw (FOLL_YAW_BEHAVE): 0 held, 1 face the lead (when more than 1 m away horizontally),
  2 the lead's heading (when known), 3 along the velocity asked for (when above 1 m/s).

Where mavquad departs: ArduCopter writes a captured offset into FOLL_OFS_* (and
FOLL_OFS_TYPE 0) in memory and zeroes the offsets on leaving FOLLOW; mavquad keeps it in the
mode, so the parameters stay as set and no parameter file ever holds it.  An automatic
FOLL_SYSID is kept in the mode too (ArduCopter sets the parameter).  A report's age counts
from its arrival (ArduCopter corrects the sender's timestamp for link jitter).

Entering needs FOLL_ENABLE 1: otherwise "Set FOLL_ENABLE = 1" (WARNING) and the switch fails
("init failed", ModeFollow::init).  Like GUIDED it may be entered on the ground, but it does
not arm (ModeFollow::allows_arming is false) and flies only once airborne.
"""
from __future__ import annotations

import math

from firmware_sim import frames
from firmware_sim.modes.base import LEASH_XY_M, LEASH_Z_M, Mode, check_touchdown, ground_idle, pos_setpoint
from firmware_sim.modes.context import ModeContext
from firmware_sim.nav.trajectory import closing_speed
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

TIMEOUT_S = 3.0               # AP_FOLLOW_TIMEOUT_MS: an older report is no lead
SYSID_TIMEOUT_S = 10.0        # AP_FOLLOW_SYSID_TIMEOUT_MS: an automatic FOLL_SYSID is forgotten
POS_P_1_S = 1.0               # the position controller's P (PSC_POSXY_P, PSC_POSZ_P defaults)
FACE_MIN_M = 1.0              # yaw behaviour 1 needs the lead this far away horizontally
COURSE_MIN_M_S = 1.0          # yaw behaviour 3 needs this speed
YAW_NONE, YAW_FACE_LEAD, YAW_SAME_AS_LEAD, YAW_DIR_OF_FLIGHT = 0, 1, 2, 3
NEVER_US = -(1 << 62)

# AP_Follow's var_info (names, defaults, ranges); FOLL_OPTIONS (a gimbal) is not here.
FOLLOW_ARDUPILOT_PARAMS: list[ParamDef] = [
    ParamDef("FOLL_ENABLE", I, 0, "", 0, 1, "FOLLOW: 1 enables following; with 0 FOLLOW is refused"),
    ParamDef("FOLL_SYSID", I, 0, "", 0, 255,
             "FOLLOW: the lead's MAVLink system id (0: the first system heard)"),
    ParamDef("FOLL_DIST_MAX", F, 100.0, "m", 1.0, 1000.0, "FOLLOW: a lead farther than this is not followed"),
    ParamDef("FOLL_OFS_TYPE", I, 0, "", 0, 1,
             "FOLLOW offsets: 0 north-east-down, 1 relative to the lead's heading"),
    ParamDef("FOLL_OFS_X", F, 0.0, "m", -100.0, 100.0,
             "FOLLOW offset north / forward of the lead (all three 0: the offset at the start is kept)"),
    ParamDef("FOLL_OFS_Y", F, 0.0, "m", -100.0, 100.0, "FOLLOW offset east / right of the lead"),
    ParamDef("FOLL_OFS_Z", F, 0.0, "m", -100.0, 100.0, "FOLLOW offset down (positive: below the lead)"),
    ParamDef("FOLL_YAW_BEHAVE", I, 1, "", 0, 3,
             "FOLLOW yaw: 0 none, 1 face the lead, 2 the lead's heading, 3 direction of flight"),
    ParamDef("FOLL_POS_P", F, 0.1, "1/s", 0.01, 1.0,
             "FOLLOW: velocity towards the offset point per metre of distance"),
    ParamDef("FOLL_ALT_TYPE", I, 1, "", 0, 1,
             "FOLLOW: the lead's GLOBAL_POSITION_INT altitude, 0 AMSL (alt), 1 above home (relative_alt)"),
]


def _rotate_ned(v: tuple[float, float, float], heading_rad: float) -> tuple[float, float, float]:
    """v turned clockwise (seen from above) by heading_rad [NED]: forward/right -> north/east."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return (v[0] * c - v[1] * s, v[1] * c + v[0] * s, v[2])


class LeadTrack:
    """AP_Follow: the lead's last report [paper frame] and which system it is."""

    def __init__(self) -> None:
        self.pos = (0.0, 0.0, 0.0)
        self.vel = (0.0, 0.0, 0.0)
        self.t_us = NEVER_US
        self.psi: float | None = None      # the lead's heading [rad, paper psi]
        self.psi_us = NEVER_US
        self.auto_sysid = 0                # the system locked onto while FOLL_SYSID is 0

    def report(self, ctx: ModeContext, r) -> None:
        """A commander/api.py LeadReport."""
        p, now = ctx.params, ctx.t_us
        if not p["FOLL_ENABLE"]:
            return
        if self.auto_sysid and now - self.t_us > SYSID_TIMEOUT_S * 1e6:
            self.auto_sysid = 0
        want = int(p["FOLL_SYSID"]) or self.auto_sysid
        if want and r.sysid != want:
            return
        x, y, z = frames.paper_from_ned(*r.pos_ned_m)
        if r.above_home_m is not None and int(p["FOLL_ALT_TYPE"]) == 1:
            z = ctx.home_pos[2] + r.above_home_m
        vel = frames.paper_from_ned(*r.vel_ned_m_s)
        self.pos = (x, y, z)
        self.vel = vel if all(math.isfinite(v) for v in vel) else (0.0, 0.0, 0.0)
        self.t_us = now
        if r.heading_rad is not None:
            self.psi, self.psi_us = frames.paper_yaw_from_ned(r.heading_rad), now
        if not int(p["FOLL_SYSID"]):
            self.auto_sysid = r.sysid

    def estimate(self, ctx: ModeContext):
        """(position, velocity) now, projected from the last report, or None (no lead)."""
        age_s = (ctx.t_us - self.t_us) / 1e6
        if not ctx.params["FOLL_ENABLE"] or age_s > TIMEOUT_S:
            return None
        return tuple(q + v * age_s for q, v in zip(self.pos, self.vel)), self.vel

    def heading(self, ctx: ModeContext) -> float | None:
        """The lead's heading [rad, paper psi], or None (unknown or older than TIMEOUT_S)."""
        if self.psi is None or ctx.t_us - self.psi_us > TIMEOUT_S * 1e6 or not ctx.params["FOLL_ENABLE"]:
            return None
        return self.psi


class FollowLead(Mode):
    name = "FOLLOW"
    armable = False                          # ModeFollow::allows_arming

    def __init__(self) -> None:
        self.lead = LeadTrack()
        self.captured: tuple[tuple[float, float, float], bool] | None = None   # (offset, relative)

    def set_target(self, ctx: ModeContext, report) -> None:
        self.lead.report(ctx, report)

    def entry_reason(self, ctx: ModeContext) -> str | None:
        if not ctx.params["FOLL_ENABLE"]:
            ctx.message(4, "Set FOLL_ENABLE = 1")
            return "init failed"
        return None

    def exit(self, ctx: ModeContext) -> None:
        self.captured = None                 # AP_Follow::clear_offsets_if_required

    # --- the offset (AP_Follow init_offsets_if_required, get_offsets_ned) -------------------
    def _offset_ned(self, ctx: ModeContext, dist_ned) -> tuple[float, float, float] | None:
        """The offset from the lead [m; NED], or None (relative offsets, heading unknown)."""
        p = ctx.params
        psi = self.lead.heading(ctx)
        heading = None if psi is None else frames.ned_yaw_from_paper(psi)
        off = (p["FOLL_OFS_X"], p["FOLL_OFS_Y"], p["FOLL_OFS_Z"])
        relative = int(p["FOLL_OFS_TYPE"]) == 1
        if not any(off):
            if self.captured is None:
                back = tuple(-d for d in dist_ned)
                if relative and heading is not None:
                    self.captured = (_rotate_ned(back, -heading), True)
                    ctx.message(6, "Relative follow offset loaded")
                else:
                    self.captured = (back, False)
                    ctx.message(6, "N-E-D follow offset loaded")
            off, relative = self.captured
        if not relative or not any(off):
            return off
        return None if heading is None else _rotate_ned(off, heading)

    def run(self, ctx: ModeContext, dt: float):
        est = ctx.est
        if not ctx.flight.flying or check_touchdown(ctx):
            return ground_idle(ctx, est)
        p = ctx.params
        h, up, dn = ctx.wp_speeds()
        vel, yaw = (0.0, 0.0, 0.0), None                 # no lead: stop and hover
        lead = self.lead.estimate(ctx)
        if lead is not None:
            (lx, ly, lz), lead_vel = lead
            dist = (lx - est.x_m, ly - est.y_m, lz - est.z_m)       # to the lead [paper]
            if math.hypot(*dist) <= p["FOLL_DIST_MAX"]:
                off = self._offset_ned(ctx, frames.ned_from_paper(*dist))
                if off is not None:
                    ox, oy, oz = frames.paper_from_ned(*off)
                    vel = self._velocity(ctx, (dist[0] + ox, dist[1] + oy, dist[2] + oz), lead_vel, h, up, dn)
                    yaw = self._yaw(ctx, dist, vel)
        t = ctx.traj
        t.step_xy(dt, h, p["WP_ACC"], vel_cmd=vel[:2])
        t.step_z(dt, up, dn, p["WP_ACC_Z"], vel_cmd=vel[2])
        t.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
        rate = math.radians(p["NAV_YAW_RATE"])
        if yaw is None:
            ctx.yaw.step_rate(0.0, rate, dt)
        else:
            ctx.yaw.step_to(yaw, rate, dt)
        return pos_setpoint(ctx)

    def _velocity(self, ctx: ModeContext, err, lead_vel, h: float, up: float, dn: float):
        """The velocity asked for [m/s; paper]: the lead's plus FOLL_POS_P x err [m] to the
        offset point, the relative part slowed near it, the sum within the speed limits."""
        p = ctx.params
        kp = p["FOLL_POS_P"]
        rx, ry, rz = kp * err[0], kp * err[1], kp * err[2]
        d_xy = math.hypot(err[0], err[1])
        cap = closing_speed(d_xy, 0.5 * p["WP_ACC"], POS_P_1_S)
        if math.hypot(rx, ry) > cap:
            k = cap / math.hypot(rx, ry)
            rx, ry = rx * k, ry * k
        cap_z = closing_speed(abs(err[2]), 0.5 * p["WP_ACC_Z"], POS_P_1_S)
        rz = max(-cap_z, min(cap_z, rz))
        vx, vy = rx + lead_vel[0], ry + lead_vel[1]
        s = math.hypot(vx, vy)
        if s > h:
            vx, vy = vx * h / s, vy * h / s
        return vx, vy, max(-dn, min(up, rz + lead_vel[2]))

    def _yaw(self, ctx: ModeContext, dist, vel) -> float | None:
        """The heading FOLL_YAW_BEHAVE asks for [rad, paper psi], or None (hold)."""
        behave = int(ctx.params["FOLL_YAW_BEHAVE"])
        if behave == YAW_FACE_LEAD and math.hypot(dist[0], dist[1]) > FACE_MIN_M:
            return math.atan2(dist[1], dist[0])
        if behave == YAW_SAME_AS_LEAD:
            return self.lead.heading(ctx)
        if behave == YAW_DIR_OF_FLIGHT and math.hypot(vel[0], vel[1]) > COURSE_MIN_M_S:
            return math.atan2(vel[1], vel[0])
        return None
