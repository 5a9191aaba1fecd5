"""AUTO: the mission (firmware_sim/mission.py) flown through the trajectory generator and
the paper's cascade.  Paper frame inside; item positions are converted through frames.py.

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
- Pass-through: a NAV_WAYPOINT with no hold whose next NAV item (DO_CHANGE_SPEED,
  CONDITION_YAW and DO_JUMP looked through) is another NAV_WAYPOINT is not stopped at: the
  setpoint slows to the corner speed and turns onto the next leg on a circular arc
  (trajectory.plan_corner) that stays within PASS_BOUND_FRAC of the acceptance radius of
  the waypoint, centripetal acceleration WP_ACC.  Reached when the vehicle is inside the
  radius (or, missed wide, once past the corner's bisector after the arc: PX4's "passed"
  rule); the next item starts at once and the arc carries on.  A hold, the last waypoint,
  or a waypoint before a loiter, LAND, RTL, delay or DO_SET_HOME stops: reached (MISSION_ITEM_
  REACHED) on entering the radius, but the hold counts, and the next item starts, only once
  the setpoint is at rest on the point (STOP_DIST_M, STOP_SPEED_M_S).
  NAV_DELAY and CONDITION_DELAY: hold where the vehicle is for param1 s (CONDITION_DELAY
  blocks here; ArduPilot would only delay the DO items after it).
- NAV_LAND: to the point (lat/lon 0: here) at the current altitude, then LAND's descent;
  NAV_RETURN_TO_LAUNCH: RTL's climb, return and landing.  Either ends the mission at
  touchdown, and the vehicle disarms LAND_DISARM_S later.
- DO_CHANGE_SPEED (param1 0/1 horizontal, 2/3 vertical; param2 m/s, <= 0 or NaN: no change),
  DO_JUMP (param1 seq, param2 repeats, -1: for ever), DO_SET_HOME (param1 1: here),
  CONDITION_YAW (param1 deg, param4 1: relative): done at once, then the next item.
- A mission whose last item is not LAND/RTL ends holding position in AUTO (BRAKE's hold);
  MISSION_CURRENT says COMPLETE.  MISSION_ITEM_REACHED goes out for each NAV item reached.

The mixin reads and writes the Commander's state (commander.py).
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.modes.flight_modes import LEASH_XY_M, LEASH_Z_M
from firmware_sim.nav.mission import REL_FRAMES, MissionStore, item_position_paper
from firmware_sim.nav.trajectory import plan_corner
from firmware_sim.types import Estimate

M = mavlink
MAX_ITEMS_PER_TICK = 16       # DO items executed in one tick (a DO_JUMP loop cannot hang it)
GOTO = (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LOITER_UNLIM)
WAIT = (M.MAV_CMD_NAV_DELAY, M.MAV_CMD_CONDITION_DELAY)
NAV_KINDS = GOTO + WAIT + (M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)
PASS_BOUND_FRAC = 0.5         # a corner's arc within this share of the acceptance radius of
                              # its waypoint: the rest is the vehicle's tracking margin
STOP_DIST_M = 0.1             # a stop at a waypoint: the setpoint this close to it
STOP_SPEED_M_S = 0.2          # and this slow
SEE_THROUGH = (M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_CONDITION_YAW)   # do not end a leg


class AutoMode:
    """AUTO of the Commander (mixin: uses its attributes)."""

    mission: MissionStore

    def _auto_reset(self) -> None:
        """At boot: the mission is kept, its progress starts over."""
        st = self.mission
        st.current = st.first_seq()
        st.state = M.MISSION_STATE_NOT_STARTED if st.flyable() else M.MISSION_STATE_NO_MISSION
        st.reached.clear()
        self._auto_jumps: dict[int, int] = {}
        self._auto_kind = None           # what the current item does, None: not started
        self._auto_psi = None            # a commanded heading (waypoint param4, CONDITION_YAW)
        self._auto_version = st.version
        self._auto_replan()

    def _auto_replan(self) -> None:
        """Forget the setpoint's path (the next item is planned from where the setpoint is)."""
        self._auto_path: list = []       # setpoint segments: ("line", xy, exit m/s) / ("arc", Corner, v)
        self._auto_corner = None         # the current waypoint's corner, None: stop there
        self._auto_carry = None          # (segments, leg start) handed from a passed waypoint

    # --- the API (through the mission protocol) ------------------------------------
    def _auto_check(self) -> str | None:
        """Why the stored mission cannot be flown in AUTO (also an arming check in AUTO), or
        None: there must be one, and every point it flies to must be within HOME_MAX_DIST of
        the origin and, with the fence enabled, inside the fence (PX4's mission feasibility
        check; the upload cannot know the origin or the fence at flight time)."""
        st = self.mission
        if not st.flyable():
            return "AUTO: no mission"
        if self._sample is None:
            return None
        est = self._sample.estimate
        fence = self.fence() if self._fence_enabled() else None
        for seq in range(st.first_seq(), len(st.mission)):
            it = st.mission[seq]
            if it.command not in GOTO + (M.MAV_CMD_NAV_LAND,):
                continue
            pos = self._item_pos(it, est)
            reason = self._too_far(pos)
            if reason:
                return f"AUTO: mission item {seq}: {reason}"
            if fence is not None:
                bits, text = fence.breach(pos)
                if bits:
                    return f"AUTO: mission item {seq} outside the fence ({text})"
        return None

    def mission_start(self, first: int | None = None) -> str | None:
        """MAV_CMD_MISSION_START: start or resume; does not restart a running mission."""
        reason = self._auto_check()
        if reason:
            return reason
        st = self.mission
        running = self.mode == "AUTO" and st.state == M.MISSION_STATE_ACTIVE
        if first is not None and not running:
            reason = st.set_current(first)
            if reason:
                return reason
            self._auto_kind = None
            self._auto_replan()
        if self.mode != "AUTO":
            return self.set_mode("AUTO")
        if st.state == M.MISSION_STATE_COMPLETE and not running:
            self._auto_enter()
        return None

    def mission_set_current(self, seq: int) -> str | None:
        reason = self.mission.set_current(seq)
        if reason is None:
            self._auto_kind = None           # re-plan from here
            self._auto_jumps = {}
            self._auto_replan()
        return reason

    def mission_reset_jumps(self) -> None:
        self._auto_jumps = {}

    def _auto_enter(self) -> None:
        """Called by _enter_mode("AUTO"): start, resume (re-planned), or restart if finished."""
        st = self.mission
        if st.state == M.MISSION_STATE_COMPLETE or st.version != self._auto_version:
            st.current = st.first_seq()
            self._auto_jumps = {}
            self._auto_version = st.version
        self._auto_kind = None
        self._auto_psi = None
        self._auto_replan()
        if self.armed:
            st.state = M.MISSION_STATE_ACTIVE

    def _auto_leave(self) -> None:
        if self.mission.state == M.MISSION_STATE_ACTIVE:
            self.mission.state = M.MISSION_STATE_PAUSED

    def _auto_landed_done(self) -> bool:
        """A mission that ended on the ground: disarm as LAND does."""
        return self.mode == "AUTO" and self.mission.state == M.MISSION_STATE_COMPLETE

    def _auto_in_landing(self) -> bool:
        """Descending for a NAV_LAND or the end of a NAV_RETURN_TO_LAUNCH (EXTENDED_SYS_STATE)."""
        if self.mode != "AUTO":
            return False
        if self._auto_kind == "land":
            return self._auto_phase == "descend"
        return self._auto_kind == "rtl" and self.rtl_phase == "land"

    # --- positions -----------------------------------------------------------------
    def _item_pos(self, it, est: Estimate) -> tuple[float, float, float]:
        """An item's point in the paper frame; lat/lon 0 or NaN: here; altitude NaN: this one."""
        here = not (math.isfinite(it.x) and math.isfinite(it.y)) or (it.x == 0.0 and it.y == 0.0)
        if here:                             # its altitude still counts
            at = (0.0, 0.0) if it.frame == M.MAV_FRAME_LOCAL_NED else self.origin[:2]
            it = it._replace(x=at[0], y=at[1])
        pos = item_position_paper(it, self.origin, self.home[2])
        x, y, z = pos if pos is not None else (est.x_m, est.y_m, math.nan)
        if here:
            x, y = est.x_m, est.y_m
        if not math.isfinite(z):
            z = est.z_m
        return (x, y, z)

    # --- the runner ------------------------------------------------------------------
    def _run_auto(self, est: Estimate, dt: float):
        st = self.mission
        if st.state == M.MISSION_STATE_COMPLETE:
            if not self.flying:
                return self._ground_idle(est)
            return self._run_brake(est, dt)
        if st.state != M.MISSION_STATE_ACTIVE:
            st.state = M.MISSION_STATE_ACTIVE
        if self._auto_kind in ("land", "rtl"):
            return self._auto_landing(est, dt)
        if not self.flying:
            if self._auto_kind != "takeoff":
                it = st.mission[st.current] if st.current < len(st.mission) else None
                is_tko = it is not None and it.command == M.MAV_CMD_NAV_TAKEOFF
                self._auto_begin_takeoff(est, it if is_tko else None)
            self._liftoff(est)
        for _ in range(MAX_ITEMS_PER_TICK):
            if self._auto_kind is not None or self.mode != "AUTO":
                break
            if not self._auto_begin(est):
                return self._auto_finish(est, dt)
        if self._auto_kind is None:          # only DO items this tick (a DO_JUMP loop): hold
            return self._run_brake(est, dt)
        if self._auto_kind in ("land", "rtl"):
            return self._auto_landing(est, dt)
        return self._auto_fly(est, dt)

    def _auto_begin_takeoff(self, est: Estimate, it) -> None:
        alt = self.params["PILOT_TKO_ALT_M"]
        if it is not None and math.isfinite(it.z) and it.z > 0.0:
            z = self._item_pos(it, est)[2]
        else:
            z = self.home_pos[2] + alt
        self._auto_kind = "takeoff"
        self._auto_implicit = it is None
        self._auto_item = it
        self._auto_reached = False
        self._auto_target = (est.x_m, est.y_m, max(z, est.z_m))
        self.takeoff_z = self._auto_target[2]
        self.message(6, f"AUTO: take-off to {self._auto_target[2] - self.home_pos[2]:.1f} m")

    def _auto_begin(self, est: Estimate) -> bool:
        """Start the current item; False when the mission has no more items."""
        st = self.mission
        if st.current >= len(st.mission):
            return False
        it = st.mission[st.current]
        c = it.command
        self._auto_item = it
        self._auto_reached = False
        self._auto_hold_until = None
        if c in NAV_KINDS:                   # a DO item keeps a passed waypoint's path
            carry, self._auto_carry = self._auto_carry, None
        if c == M.MAV_CMD_NAV_TAKEOFF:
            self._auto_begin_takeoff(est, it)
            self._auto_target = (est.x_m, est.y_m, max(self._auto_target[2], est.z_m))
        elif c in GOTO:
            self._auto_kind = "goto"
            self._auto_target = self._item_pos(it, est)
            reason = self._too_far(self._auto_target)
            if reason:                       # the upload cannot know the origin: stop here
                self.message(4, f"AUTO: item {st.current}: {reason}: BRAKE")
                self._enter_mode("BRAKE")
                self._auto_kind = None
                return True
            self._auto_plan_path(it, est, carry)
            if c == M.MAV_CMD_NAV_WAYPOINT and math.isfinite(it.p4) and it.p4 != 0.0:
                self._auto_psi = frames.paper_yaw_from_ned(math.radians(it.p4))
        elif c in WAIT:
            self._auto_kind = "wait"
            self._auto_target = tuple(self.traj.pos)
            self._auto_hold_until = self._t_us + int(max(0.0, it.p1) * 1e6)
        elif c == M.MAV_CMD_NAV_LAND:
            self._auto_kind = "land"
            x, y, _ = self._item_pos(it, est)
            self._auto_target = (x, y, est.z_m)
            self._auto_phase = "approach"
        elif c == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self._auto_kind = "rtl"
            self.rtl_phase = "climb"
            self.rtl_xy = (est.x_m, est.y_m)
            alt = self.params["RTL_ALT_M"]
            self.rtl_z = est.z_m if alt <= 0.0 else max(est.z_m, self.home_pos[2] + alt)
            self.land_xy = (self.home_pos[0], self.home_pos[1])
        else:
            self._auto_do(it, est)
            self._auto_next()
        return True

    # --- pass-through waypoints ------------------------------------------------------
    def _auto_radius(self, it) -> float:
        if it.command == M.MAV_CMD_NAV_WAYPOINT and math.isfinite(it.p2) and it.p2 > 0.0:
            return it.p2
        return self.params["WP_RADIUS_M"]

    def _auto_peek(self):
        """The NAV item the mission flies after the current one, DO_JUMPs followed as they
        will be (None: the end, or a DO item that ends the leg)."""
        st = self.mission
        seq, jumps = st.current + 1, dict(self._auto_jumps)
        for _ in range(MAX_ITEMS_PER_TICK):
            if seq >= len(st.mission):
                return None
            it = st.mission[seq]
            if it.command == M.MAV_CMD_DO_JUMP:
                done = jumps.get(seq, 0)
                if it.p2 < 0 or done < it.p2:
                    jumps[seq] = done + 1
                    seq = int(it.p1)
                else:
                    seq += 1
            elif it.command in SEE_THROUGH:
                seq += 1
            else:
                return it if it.command in NAV_KINDS else None
        return None

    def _auto_plan_path(self, it, est: Estimate, carry) -> None:
        """The setpoint's way to the current waypoint: what a passed waypoint left (the rest
        of its arc), then a line to the target -- at rest, or into its corner's arc and on
        towards the next waypoint when this one is passed through."""
        segs, start = carry if carry is not None else ([], (self.traj.pos[0], self.traj.pos[1]))
        tx, ty, _ = self._auto_target
        corner = None
        nxt = self._auto_peek()
        hold = it.p1 if math.isfinite(it.p1) else 0.0
        if (it.command == M.MAV_CMD_NAV_WAYPOINT and hold <= 0.0 and nxt is not None
                and nxt.command == M.MAV_CMD_NAV_WAYPOINT and math.isfinite(nxt.x)
                and math.isfinite(nxt.y) and not (nxt.x == 0.0 and nxt.y == 0.0)):
            nx, ny, nz = self._item_pos(nxt, est)
            if not self._too_far((nx, ny, nz)):
                corner = plan_corner(start, (tx, ty), (nx, ny), PASS_BOUND_FRAC * self._auto_radius(it),
                                     self._wp_speeds()[0], self.params["WP_ACC"])
        self._auto_corner = corner
        if corner is None:
            self._auto_path = list(segs) + [("line", (tx, ty), 0.0)]
        else:
            self._auto_path = list(segs) + [("line", corner.entry, corner.speed_m_s),
                                            ("arc", corner, corner.speed_m_s),
                                            ("line", (nx, ny), 0.0)]

    def _auto_step_path(self, dt: float, speed: float, accel: float) -> None:
        """Advance the horizontal setpoint along its path (one segment's step a tick)."""
        path, t = self._auto_path, self.traj
        while len(path) > 1:
            kind, where, v = path[0]
            if kind == "arc":
                if t.step_arc(dt, where, speed):
                    path.pop(0)
                return
            reach = max(math.hypot(t.vel[0], t.vel[1]), v) * dt
            if math.hypot(where[0] - t.pos[0], where[1] - t.pos[1]) > reach:
                t.step_xy(dt, speed, accel, target=where, exit_speed_m_s=min(v, speed))
                return
            t.pos[0], t.pos[1] = where       # at the corner's entry: the arc takes over
            path.pop(0)
        if path:
            t.step_xy(dt, speed, accel, target=path[0][1])
        else:
            t.step_xy(dt, speed, accel, target=self._auto_target[:2])

    def _auto_stopped(self) -> bool:
        """A waypoint that is not passed through: the setpoint has come to rest on it (the
        hold counts from then, and the next item starts no earlier)."""
        t = self.traj
        tx, ty, _ = self._auto_target
        return (math.hypot(tx - t.pos[0], ty - t.pos[1]) < STOP_DIST_M
                and math.hypot(t.vel[0], t.vel[1]) < STOP_SPEED_M_S)

    def _auto_corner_missed(self, est: Estimate) -> bool:
        """The current waypoint's arc is flown and the vehicle is past its bisector."""
        c = self._auto_corner
        if c is None or any(kind == "arc" and where is c for kind, where, _ in self._auto_path):
            return False
        return c.passed((est.x_m, est.y_m))

    def _auto_do(self, it, est: Estimate) -> None:
        """The DO and CONDITION_YAW items: act at once."""
        c = it.command
        if c == M.MAV_CMD_DO_CHANGE_SPEED:
            if math.isfinite(it.p2) and it.p2 > 0.0:
                if int(it.p1) in (2, 3):
                    self._speed_v = min(10.0, it.p2)
                else:
                    self._speed_h = min(30.0, it.p2)
        elif c == M.MAV_CMD_DO_JUMP:
            seq = self.mission.current
            done = self._auto_jumps.get(seq, 0)
            if it.p2 < 0 or done < it.p2:
                self._auto_jumps[seq] = done + 1
                self.mission.current = int(it.p1) - 1      # _auto_next() adds one
        elif c == M.MAV_CMD_DO_SET_HOME:
            if it.p1 == 1.0:
                self.set_home_current()
            else:
                alt = it.z + (self.home[2] if it.frame in REL_FRAMES else 0.0)
                reason = self.set_home(it.x, it.y, alt)
                if reason:
                    self.message(4, f"AUTO: DO_SET_HOME: {reason}")
        elif c == M.MAV_CMD_CONDITION_YAW and math.isfinite(it.p1):
            ned = math.radians(it.p1)
            if it.p4 == 1.0:
                d = -1.0 if it.p3 == -1.0 else 1.0
                ned = frames.ned_yaw_from_paper(self.yaw.psi) + d * ned
            self._auto_psi = frames.paper_yaw_from_ned(ned)

    def _auto_next(self) -> None:
        self.mission.current += 1
        self._auto_kind = None

    def _auto_finish(self, est: Estimate, dt: float):
        st = self.mission
        st.current = max(st.first_seq(), len(st.mission) - 1)
        st.state = M.MISSION_STATE_COMPLETE
        self.message(6, "Mission complete")
        return self._run_brake(est, dt) if self.flying else self._ground_idle(est)

    def _auto_reached_now(self) -> None:
        if not self._auto_reached:
            self._auto_reached = True
            self.mission.mark_reached(self.mission.current)
            self.message(6, f"Reached item #{self.mission.current}")

    def _auto_fly(self, est: Estimate, dt: float):
        p = self.params
        h, up, dn = self._wp_speeds()
        tx, ty, tz = self._auto_target
        kind = self._auto_kind
        if kind == "goto":
            self._auto_step_path(dt, h, p["WP_ACC"])
        else:
            self.traj.step_xy(dt, h, p["WP_ACC"], target=(tx, ty))
        self.traj.step_z(dt, up, dn, p["WP_ACC_Z"], target=tz)
        self.traj.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
        psi = getattr(self, "_auto_psi", None)
        if psi is not None:
            self.yaw.step_to(psi, math.radians(p["NAV_YAW_RATE"]), dt)
        else:
            self.yaw.step_rate(0.0, math.inf, dt)
        sp = self._pos_setpoint()
        t = self._t_us
        if kind == "land":                                   # NAV_LAND's approach
            return sp
        if kind == "takeoff":
            if abs(est.z_m - tz) < p["WP_RADIUS_M"] and self._left_ground:
                self.takeoff_z = None
                if self._auto_implicit:
                    self._auto_kind = None                   # now fly the current item
                else:
                    self._auto_reached_now()
                    self._auto_next()
            return sp
        if kind == "wait":
            if t >= self._auto_hold_until:
                self._auto_next()
            return sp
        it = self._auto_item
        radius = self._auto_radius(it)
        if not self._auto_reached:
            if (math.dist((est.x_m, est.y_m, est.z_m), (tx, ty, tz)) < radius
                    or self._auto_corner_missed(est)):
                self._auto_reached_now()
        if self._auto_reached and self._auto_hold_until is None and (
                self._auto_corner is not None or self._auto_stopped()):
            hold = it.p1 if math.isfinite(it.p1) and it.p1 > 0.0 else 0.0
            self._auto_hold_until = t + int(hold * 1e6)
        if (self._auto_reached and self._auto_hold_until is not None
                and it.command != M.MAV_CMD_NAV_LOITER_UNLIM and t >= self._auto_hold_until):
            if self._auto_corner is not None:     # passed through: the path goes on
                self._auto_carry = (self._auto_path[:-1], self._auto_corner.exit)
            self._auto_next()
        return sp

    def _auto_landing(self, est: Estimate, dt: float):
        """NAV_LAND and NAV_RETURN_TO_LAUNCH: LAND's and RTL's own logic; touchdown ends it."""
        if self._auto_kind == "land" and self._auto_phase == "approach":
            p = self.params
            tx, ty, tz = self._auto_target
            if math.hypot(est.x_m - tx, est.y_m - ty) > p["WP_RADIUS_M"]:
                return self._auto_fly(est, dt)
            self._auto_phase = "descend"
            self.land_xy = (tx, ty)
        out = self._run_land(est, dt) if self._auto_kind == "land" else self._run_rtl(est, dt)
        if not self.flying:
            self._auto_reached = False
            self._auto_reached_now()
            st = self.mission
            st.state = M.MISSION_STATE_COMPLETE
            self._auto_kind = None
            self.message(6, "Mission complete")
        return out
