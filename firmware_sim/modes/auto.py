"""AUTO (PX4: Mission): the mission (firmware_sim/nav/mission.py) flown through the
trajectory generator and the paper's cascade.  Paper frame inside; item positions are
converted through frames.py.  This class is the one mission interpreter: `mavquad mission
check` flies it too (mavquad/io/mission_report.py), on a vehicle that follows its setpoint.

- Started (switch to AUTO, MISSION_START) or resumed at the current item, re-planned from
  where the vehicle is; a MISSION_START while the mission runs changes nothing.  A finished
  mission started again begins at its first item.
- On the ground (armed), AUTO takes off first: the mission's NAV_TAKEOFF when the current
  item is one, else to PILOT_TKO_ALT_M above home, then flies the current item (PX4's
  behaviour, which MAVSDK's arm-then-start_mission flow relies on).
- NAV_WAYPOINT: straight to the point at WP_SPD (DO_CHANGE_SPEED overrides) with limited
  acceleration -- the setpoint moves, the cascade tracks it; reached within param2 metres
  (0: WP_RADIUS_M), then param1 s of hold; param4 a heading [deg] (NaN or 0: keep).
  NAV_LOITER_TIME: the same, param1 s there; NAV_LOITER_UNLIM: there, for ever.
- Pass-through (nav/waypoint_path.py): a NAV_WAYPOINT with no hold whose next NAV item
  (DO_CHANGE_SPEED, CONDITION_YAW and DO_JUMP looked through) is another NAV_WAYPOINT is not
  stopped at: the setpoint slows to the corner speed and turns onto the next leg on a
  circular arc that stays within PASS_BOUND_FRAC of the acceptance radius of the waypoint,
  centripetal acceleration WP_ACC.  Reached when the vehicle is inside the radius (or,
  missed wide, once past the corner's bisector after the arc: PX4's "passed" rule); the
  next item starts at once and the arc carries on.  A hold, the last waypoint, or a
  waypoint before a loiter, LAND, RTL, delay or DO_SET_HOME stops: reached
  (MISSION_ITEM_REACHED) on entering the radius, but the hold counts, and the next item
  starts, only once the setpoint is at rest on the point.
  NAV_DELAY and CONDITION_DELAY: hold where the vehicle is for param1 s (CONDITION_DELAY
  blocks here; ArduPilot would only delay the DO items after it).
- NAV_LAND: to the point (lat/lon 0: here) at the current altitude, then LAND's descent;
  NAV_RETURN_TO_LAUNCH: RTL's climb, return and landing.  Either ends the mission at
  touchdown, and the vehicle disarms LAND_DISARM_S later.
- DO_CHANGE_SPEED (param1 0/1 horizontal, 2/3 vertical; param2 m/s, <= 0 or NaN: no change),
  DO_JUMP (param1 seq, param2 repeats, -1: for ever), DO_SET_HOME (param1 1: here),
  CONDITION_YAW (param1 deg, param4 1: relative): done at once, then the next item.
- Camera and gimbal items (nav/mission.py PAYLOAD_COMMANDS): passed over, as if done.
- A mission whose last item is not LAND/RTL ends holding position in AUTO (BRAKE's hold);
  MISSION_CURRENT says COMPLETE.  MISSION_ITEM_REACHED goes out for each NAV item reached.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.modes.base import LEASH_XY_M, LEASH_Z_M, Mode, ground_idle, liftoff, pos_setpoint
from firmware_sim.modes.brake import brake_step, hold_goal_after_reset
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.land import LandDescent
from firmware_sim.modes.rtl import ReturnPath
from firmware_sim.nav import mission_walk
from firmware_sim.nav.mission import REL_FRAMES
from firmware_sim.nav.mission_walk import GOTO, MAX_ITEMS_PER_TICK, NAV_KINDS, WAIT
from firmware_sim.nav.waypoint_path import WaypointPath
from firmware_sim.types import Estimate, Reason

M = mavlink
PASS_BOUND_FRAC = 0.5         # a corner's arc within this share of the acceptance radius of
                              # its waypoint: the rest is the vehicle's tracking margin


def item_position(ctx: ModeContext, it, est: Estimate) -> tuple[float, float, float]:
    """An item's point in the paper frame; lat/lon 0 or NaN: here; altitude NaN: this one."""
    return mission_walk.item_position(it, ctx.origin, ctx.home[2], (est.x_m, est.y_m, est.z_m))


AUTO_OPTION_ALLOW_ARMING = 1      # ArduCopter AUTO_OPTIONS bit 0


class Auto(Mode):
    name = "AUTO"

    def __init__(self, arming_needs_option: bool = False) -> None:
        # ArduCopter: arming in AUTO only with AUTO_OPTIONS bit 0 (ModeAuto::allows_arming);
        # PX4 arms in Mission mode and flies the mission
        self.arming_needs_option = arming_needs_option
        self.path = WaypointPath()
        self.descent = LandDescent()       # NAV_LAND
        self.ret = ReturnPath()            # NAV_RETURN_TO_LAUNCH
        self.jumps: dict[int, int] = {}
        self.kind: str | None = None       # what the current item does, None: not started
        self.psi: float | None = None      # a commanded heading (waypoint param4, CONDITION_YAW)
        self.version = -1
        self.item = None
        self.reached = False
        self.hold_until: int | None = None
        self.target = (0.0, 0.0, 0.0)
        self.implicit = False              # a take-off the mission did not ask for
        self.phase = "approach"            # NAV_LAND: approach -> descend
        self.started = 0                   # NAV items started so far (a count for reports)
        self.hold_goal = None              # the px4 end-of-mission hold after a reset (brake.py)

    # --- the mission's progress -----------------------------------------------------------
    def reset(self, ctx: ModeContext) -> None:
        """At boot or after a mission was loaded: the mission is kept, its progress starts over."""
        st = ctx.mission
        st.current = st.first_seq()
        st.state = M.MISSION_STATE_NOT_STARTED if st.flyable() else M.MISSION_STATE_NO_MISSION
        st.reached.clear()
        self.jumps = {}
        self.kind = None
        self.psi = None
        self.hold_goal = None
        self.version = st.version
        self.path.forget()

    def check(self, ctx: ModeContext) -> str | None:
        """Why the stored mission cannot be flown (a switch to AUTO, arming in AUTO,
        MISSION_START), or None: there must be one, and every point it flies to must be
        within HOME_MAX_DIST of the origin and, with the fence enabled, inside the fence
        (PX4's mission feasibility check; the upload cannot know the origin or the fence at
        flight time)."""
        st = ctx.mission
        if not st.flyable():
            return "AUTO: no mission"
        if ctx.sample is None:
            return None
        est = ctx.est
        fence = ctx.enabled_fence()
        for seq in range(st.first_seq(), len(st.mission)):
            it = st.mission[seq]
            if it.command not in GOTO + (M.MAV_CMD_NAV_LAND,):
                continue
            pos = item_position(ctx, it, est)
            reason = ctx.too_far(pos)
            if reason:
                return f"AUTO: mission item {seq}: {reason}"
            if fence is not None:
                bits, text = fence.breach(pos)
                if bits:
                    return f"AUTO: mission item {seq} outside the fence ({text})"
        return None

    entry_reason = check

    def arming_reason(self, ctx: ModeContext) -> str | None:
        if self.arming_needs_option and not int(ctx.params["AUTO_OPTIONS"]) & AUTO_OPTION_ALLOW_ARMING:
            return Reason("mode AUTO is not armable (AUTO_OPTIONS bit 0 is clear)", "mode_not_armable", "AUTO")
        return self.check(ctx)

    def restart_here(self) -> None:
        """The current item changed (MISSION_SET_CURRENT, MISSION_START's first item):
        re-plan from it."""
        self.kind = None
        self.path.forget()

    def set_current(self, ctx: ModeContext, seq: int) -> str | None:
        reason = ctx.mission.set_current(seq)
        if reason is None:
            self.restart_here()
            self.jumps = {}
        return reason

    def reset_jumps(self) -> None:
        self.jumps = {}

    # --- the mode ---------------------------------------------------------------------------
    def enter(self, ctx: ModeContext) -> None:
        """Start, resume (re-planned), or restart if finished."""
        st = ctx.mission
        if st.state == M.MISSION_STATE_COMPLETE or st.version != self.version:
            st.current = st.first_seq()
            self.jumps = {}
            self.version = st.version
        self.kind = None
        self.psi = None
        self.hold_goal = None
        self.path.forget()
        if ctx.armed:
            st.state = M.MISSION_STATE_ACTIVE

    def exit(self, ctx: ModeContext) -> None:
        if ctx.mission.state == M.MISSION_STATE_ACTIVE:
            ctx.mission.state = M.MISSION_STATE_PAUSED

    def estimator_reset(self, ctx: ModeContext, dxy, dz) -> None:
        """The items' points stay in both autopilots (ArduCopter's AC_WPNav sets the target
        on its track from the origin and destination every step, set_pos_vel_accel; PX4's
        FlightTaskAuto projects the navigator's latitude / longitude triplets with the
        unchanged origin): the vehicle flies the difference.  What each holds relatively
        moves: ArduCopter's take-off x/y (AC_AutoTakeoff::run, input_vel_accel_NE_m(0)) and
        landing point (LandDescent); PX4's end-of-mission hold flies back to its point
        (brake.py)."""
        if ctx.mission.state == M.MISSION_STATE_COMPLETE:
            self.hold_goal = hold_goal_after_reset(ctx, self.hold_goal)
        super().estimator_reset(ctx, dxy, dz)
        if dxy is None:
            return
        if self.kind == "takeoff" and ctx.profile == "ardupilot":
            tx, ty, tz = self.target
            self.target = (tx + dxy[0], ty + dxy[1], tz)
        elif self.kind == "land" and self.phase == "descend":
            self.descent.estimator_reset(ctx, dxy)
        elif self.kind == "rtl":
            self.ret.estimator_reset(ctx, dxy)

    def lands(self, ctx: ModeContext) -> bool:
        """A mission that ended on the ground: disarm as LAND does."""
        return ctx.mission.state == M.MISSION_STATE_COMPLETE

    def in_landing(self, ctx: ModeContext) -> bool:
        """Descending for a NAV_LAND or the end of a NAV_RETURN_TO_LAUNCH."""
        if self.kind == "land":
            return self.phase == "descend"
        return self.kind == "rtl" and self.ret.phase == "land"

    def run(self, ctx: ModeContext, dt: float):
        st, est = ctx.mission, ctx.est
        if st.state == M.MISSION_STATE_COMPLETE:
            if not ctx.flight.flying:
                return ground_idle(ctx, est)
            return brake_step(ctx, dt, self.hold_goal)
        if st.state != M.MISSION_STATE_ACTIVE:
            st.state = M.MISSION_STATE_ACTIVE
        if self.kind in ("land", "rtl"):
            return self._landing(ctx, dt)
        if not ctx.flight.flying:
            if self.kind != "takeoff":
                it = st.mission[st.current] if st.current < len(st.mission) else None
                is_tko = it is not None and it.command == M.MAV_CMD_NAV_TAKEOFF
                self._begin_takeoff(ctx, est, it if is_tko else None)
            liftoff(ctx, est)
        for _ in range(MAX_ITEMS_PER_TICK):
            if self.kind is not None or ctx.mode != self.name:
                break
            if not self._begin(ctx, est):
                return self._finish(ctx, dt)
        if self.kind is None:          # only DO items this tick (a DO_JUMP loop): hold
            return brake_step(ctx, dt)
        if self.kind in ("land", "rtl"):
            return self._landing(ctx, dt)
        return self._fly(ctx, dt)

    # --- starting an item -------------------------------------------------------------------
    def _begin_takeoff(self, ctx: ModeContext, est: Estimate, it) -> None:
        alt = ctx.params["PILOT_TKO_ALT_M"]
        if it is not None and math.isfinite(it.z) and it.z > 0.0:
            z = item_position(ctx, it, est)[2]
        else:
            z = ctx.home_pos[2] + alt
        self.kind = "takeoff"
        self.implicit = it is None
        self.started += not self.implicit
        self.item = it
        self.reached = False
        self.target = (est.x_m, est.y_m, max(z, est.z_m))
        ctx.flight.takeoff_z = self.target[2]
        ctx.message(6, f"AUTO: take-off to {self.target[2] - ctx.home_pos[2]:.1f} m")

    def _begin(self, ctx: ModeContext, est: Estimate) -> bool:
        """Start the current item; False when the mission has no more items."""
        st = ctx.mission
        if st.current >= len(st.mission):
            return False
        it = st.mission[st.current]
        c = it.command
        self.item = it
        self.reached = False
        self.hold_until = None
        if c in NAV_KINDS:                   # a DO item keeps a passed waypoint's path
            carry = self.path.take_carry()
            self.started += c != M.MAV_CMD_NAV_TAKEOFF      # _begin_takeoff counts those
        if c == M.MAV_CMD_NAV_TAKEOFF:
            self._begin_takeoff(ctx, est, it)
            self.target = (est.x_m, est.y_m, max(self.target[2], est.z_m))
        elif c in GOTO:
            self.kind = "goto"
            self.target = item_position(ctx, it, est)
            reason = ctx.too_far(self.target)
            if reason:                       # the upload cannot know the origin: stop here
                ctx.message(4, f"AUTO: item {st.current}: {reason}: BRAKE")
                ctx.request_mode("BRAKE")
                self.kind = None
                return True
            self._plan_path(ctx, it, est, carry)
            if c == M.MAV_CMD_NAV_WAYPOINT and math.isfinite(it.p4) and it.p4 != 0.0:
                self.psi = frames.paper_yaw_from_ned(math.radians(it.p4))
        elif c in WAIT:
            self.kind = "wait"
            self.target = tuple(ctx.traj.pos)
            self.hold_until = ctx.t_us + int(max(0.0, it.p1) * 1e6)
        elif c == M.MAV_CMD_NAV_LAND:
            self.kind = "land"
            x, y, _ = item_position(ctx, it, est)
            self.target = (x, y, est.z_m)
            self.phase = "approach"
        elif c == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self.kind = "rtl"
            self.ret.start(ctx, flying=True)
        else:
            self._do(ctx, it)
            self._next(ctx)
        return True

    def _radius(self, ctx: ModeContext, it) -> float:
        if it.command == M.MAV_CMD_NAV_WAYPOINT and math.isfinite(it.p2) and it.p2 > 0.0:
            return it.p2
        return ctx.params["WP_RADIUS_M"]

    def _plan_path(self, ctx: ModeContext, it, est: Estimate, carry) -> None:
        """The setpoint's way to the current waypoint; a pass-through corner when it has no
        hold and the next NAV item is a waypoint with a position within reach."""
        nxt = mission_walk.next_nav_item(ctx.mission.mission, ctx.mission.current, self.jumps)
        next_xy = None
        hold = it.p1 if math.isfinite(it.p1) else 0.0
        if (it.command == M.MAV_CMD_NAV_WAYPOINT and hold <= 0.0 and nxt is not None
                and nxt.command == M.MAV_CMD_NAV_WAYPOINT and math.isfinite(nxt.x)
                and math.isfinite(nxt.y) and not (nxt.x == 0.0 and nxt.y == 0.0)):
            nx, ny, nz = item_position(ctx, nxt, est)
            if not ctx.too_far((nx, ny, nz)):
                next_xy = (nx, ny)
        t = ctx.traj
        self.path.plan(carry, (t.pos[0], t.pos[1]), self.target[:2], next_xy,
                       PASS_BOUND_FRAC * self._radius(ctx, it), ctx.wp_speeds()[0], ctx.params["WP_ACC"])

    def _do(self, ctx: ModeContext, it) -> None:
        """The DO and CONDITION_YAW items: act at once."""
        c = it.command
        if c == M.MAV_CMD_DO_CHANGE_SPEED:
            if math.isfinite(it.p2) and it.p2 > 0.0:
                if int(it.p1) in (2, 3):
                    ctx.speed_v = min(10.0, it.p2)
                else:
                    ctx.speed_h = min(30.0, it.p2)
        elif c == M.MAV_CMD_DO_JUMP:
            seq = ctx.mission.current
            done = self.jumps.get(seq, 0)
            if it.p2 < 0 or done < it.p2:
                self.jumps[seq] = done + 1
                ctx.mission.current = int(it.p1) - 1      # _next() adds one
        elif c == M.MAV_CMD_DO_SET_HOME:
            if it.p1 == 1.0:
                ctx.set_home_current()
            else:
                alt = it.z + (ctx.home[2] if it.frame in REL_FRAMES else 0.0)
                reason = ctx.set_home(it.x, it.y, alt)
                if reason:
                    ctx.message(4, f"AUTO: DO_SET_HOME: {reason}")
        elif c == M.MAV_CMD_CONDITION_YAW and math.isfinite(it.p1):
            ned = math.radians(it.p1)
            if it.p4 == 1.0:
                d = -1.0 if it.p3 == -1.0 else 1.0
                ned = frames.ned_yaw_from_paper(ctx.yaw.psi) + d * ned
            self.psi = frames.paper_yaw_from_ned(ned)

    def _next(self, ctx: ModeContext) -> None:
        ctx.mission.current += 1
        self.kind = None

    def _finish(self, ctx: ModeContext, dt: float):
        st = ctx.mission
        st.current = max(st.first_seq(), len(st.mission) - 1)
        st.state = M.MISSION_STATE_COMPLETE
        ctx.message(6, "Mission complete")
        self.hold_goal = None
        return brake_step(ctx, dt) if ctx.flight.flying else ground_idle(ctx, ctx.est)

    def _reached_now(self, ctx: ModeContext) -> None:
        if not self.reached:
            self.reached = True
            ctx.mission.mark_reached(ctx.mission.current)
            ctx.message(6, f"Reached item #{ctx.mission.current}")

    # --- flying an item ---------------------------------------------------------------------
    def _fly(self, ctx: ModeContext, dt: float):
        p, est, traj = ctx.params, ctx.est, ctx.traj
        h, up, dn = ctx.wp_speeds()
        tx, ty, tz = self.target
        kind = self.kind
        if kind == "goto":
            self.path.step(traj, dt, h, p["WP_ACC"], (tx, ty))
        else:
            traj.step_xy(dt, h, p["WP_ACC"], target=(tx, ty))
        traj.step_z(dt, up, dn, p["WP_ACC_Z"], target=tz)
        traj.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
        if self.psi is not None:
            ctx.yaw.step_to(self.psi, math.radians(p["NAV_YAW_RATE"]), dt)
        else:
            ctx.yaw.step_rate(0.0, math.inf, dt)
        sp = pos_setpoint(ctx)
        t = ctx.t_us
        if kind == "land":                                   # NAV_LAND's approach
            return sp
        if kind == "takeoff":
            if abs(est.z_m - tz) < p["WP_RADIUS_M"] and ctx.flight.left_ground:
                ctx.flight.takeoff_z = None
                if self.implicit:
                    self.kind = None                         # now fly the current item
                else:
                    self._reached_now(ctx)
                    self._next(ctx)
            return sp
        if kind == "wait":
            if t >= self.hold_until:
                self._next(ctx)
            return sp
        it = self.item
        radius = self._radius(ctx, it)
        if not self.reached:
            if (math.dist((est.x_m, est.y_m, est.z_m), (tx, ty, tz)) < radius
                    or self.path.corner_missed((est.x_m, est.y_m))):
                self._reached_now(ctx)
        if self.reached and self.hold_until is None and (
                self.path.corner is not None or self.path.stopped(traj, (tx, ty))):
            hold = it.p1 if math.isfinite(it.p1) and it.p1 > 0.0 else 0.0
            self.hold_until = t + int(hold * 1e6)
        if (self.reached and self.hold_until is not None
                and it.command != M.MAV_CMD_NAV_LOITER_UNLIM and t >= self.hold_until):
            if self.path.corner is not None:     # passed through: the path goes on
                self.path.hand_on()
            self._next(ctx)
        return sp

    def _landing(self, ctx: ModeContext, dt: float):
        """NAV_LAND and NAV_RETURN_TO_LAUNCH: LAND's and RTL's own logic; touchdown ends it."""
        est = ctx.est
        if self.kind == "land" and self.phase == "approach":
            tx, ty, _ = self.target
            if math.hypot(est.x_m - tx, est.y_m - ty) > ctx.params["WP_RADIUS_M"]:
                return self._fly(ctx, dt)
            self.phase = "descend"
            self.descent.xy = (tx, ty)
        out = self.descent.step(ctx, dt) if self.kind == "land" else self.ret.step(ctx, dt)
        if not ctx.flight.flying:
            self.reached = False
            self._reached_now(ctx)
            ctx.mission.state = M.MISSION_STATE_COMPLETE
            self.kind = None
            ctx.message(6, "Mission complete")
        return out
