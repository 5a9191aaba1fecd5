"""CIRCLE (PX4: Orbit): fly round a centre at a radius, speed and altitude, facing the centre
by default.  Paper frame (x north, y west, z up), SI, vehicle time.

As PX4's FlightTaskOrbit (docs "Orbit (Multicopter)"): the vehicle first flies to the
closest point of the circle at the navigation speed, then orbits at the commanded
tangential speed, limited to ORBIT_V_MAX_M_S and to the speed that keeps the centripetal
acceleration at ORBIT_A_MAX_M_S2; positive radius (MAVLink's MAV_CMD_DO_ORBIT param1) is
clockwise seen from above.  Entered as ArduCopter's CIRCLE (mode 7) without a command, the
centre is CIRCLE_RADIUS_M ahead of the vehicle and the rate CIRCLE_RATE [deg/s, positive
clockwise] (libraries/AC_WPNav/AC_Circle.cpp init: the centre ahead of the stopping point).

Yaw (ORBIT_YAW_BEHAVIOUR): 0 front to the centre, 1 the heading at entry, 2 uncontrolled
(held), 3 front along the tangent; 4 (RC controlled) is held as 2, and 5 (UNCHANGED) keeps
the behaviour of the orbit being flown, or is MC_ORBIT_YAW_MOD for a first orbit (PX4's
FlightTaskOrbit::applyCommandParameters; the commander resolves it).  Not armable (both
autopilots), and entered only in flight.  CIRCLE_PX4_PARAMS is the px4 profile's table
(MC_ORBIT_YAW_MOD, PX4's flight_mode_manager orbit parameters).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from firmware_sim.frames import wrap_pi
from firmware_sim.modes.base import Mode, check_touchdown, ground_idle, pos_setpoint
from firmware_sim.modes.context import ModeContext
from firmware_sim.params import PARAM_TYPE_INT, ParamDef

ORBIT_V_MAX_M_S = 10.0        # PX4's orbit speed limit
ORBIT_A_MAX_M_S2 = 2.0        # and its centripetal acceleration limit
RADIUS_MIN_M, RADIUS_MAX_M = 1.0, 2000.0
ON_CIRCLE_M = 0.5             # the approach ends this close to the circle's point
YAW_CENTRE, YAW_INITIAL, YAW_UNCONTROLLED, YAW_TANGENT = 0, 1, 2, 3

CIRCLE_PX4_PARAMS: list[ParamDef] = [
    ParamDef("MC_ORBIT_YAW_MOD", PARAM_TYPE_INT, YAW_CENTRE, "", 0, 4,
             "Orbit: yaw behaviour of a first DO_ORBIT asking for 5 (unchanged): 0 front to the centre, "
             "1 initial heading, 2 uncontrolled, 3 tangent, 4 RC (held)"),
]


class Orbit(NamedTuple):
    """What an orbit flies [paper frame; m, m/s]."""
    centre_xy: tuple[float, float]
    radius_m: float           # > 0
    clockwise: bool           # seen from above (MAVLink's positive radius)
    speed_m_s: float          # tangential, > 0
    z_m: float                # altitude of the circle (up)
    yaw_behaviour: int


def orbit_speed(speed_m_s: float, radius_m: float) -> float:
    """The tangential speed flown: the command within PX4's limits."""
    return min(speed_m_s, ORBIT_V_MAX_M_S, math.sqrt(ORBIT_A_MAX_M_S2 * radius_m))


class Circle(Mode):
    name = "CIRCLE"
    armable = False

    def __init__(self) -> None:
        self.orbit: Orbit | None = None      # set by a command (DO_ORBIT) before entry
        self.phase = "approach"
        self.angle = 0.0                     # the setpoint's angle about the centre [rad, about z up]
        self.v = 0.0                         # the tangential speed now
        self.psi0 = 0.0

    def set_orbit(self, orbit: Orbit) -> None:
        """A DO_ORBIT: fly to this circle first (before entry, or anew while orbiting)."""
        self.orbit = orbit
        self._approach()

    def _approach(self) -> None:
        self.phase = "approach"
        self.v = 0.0

    def entry_reason(self, ctx: ModeContext) -> str | None:
        if not (ctx.armed and ctx.flight.flying):
            return "CIRCLE needs the vehicle flying"
        return None

    def enter(self, ctx: ModeContext) -> None:
        est = ctx.est
        if self.orbit is None:               # ArduCopter's CIRCLE from a mode switch
            p = ctx.params
            r = p["CIRCLE_RADIUS_M"]
            rate = p["CIRCLE_RATE"]
            psi = est.psi_rad
            centre = (est.x_m + r * math.cos(psi), est.y_m + r * math.sin(psi))
            speed = abs(math.radians(rate)) * max(r, RADIUS_MIN_M)
            self.orbit = Orbit(centre, max(r, RADIUS_MIN_M), rate >= 0.0, max(speed, 0.1),
                               est.z_m, YAW_CENTRE)
        self._approach()
        self.psi0 = est.psi_rad

    def exit(self, ctx: ModeContext) -> None:
        self.orbit = None

    def _point(self, o: Orbit, angle: float) -> tuple[float, float]:
        return o.centre_xy[0] + o.radius_m * math.cos(angle), o.centre_xy[1] + o.radius_m * math.sin(angle)

    def run(self, ctx: ModeContext, dt: float):
        est = ctx.est
        if not ctx.flight.flying or check_touchdown(ctx):
            return ground_idle(ctx, est)
        o = self.orbit
        t = ctx.traj
        h, up, dn = ctx.wp_speeds()
        p = ctx.params
        t.step_z(dt, up, dn, p["WP_ACC_Z"], target=o.z_m)
        turn = -1.0 if o.clockwise else 1.0     # about z up: clockwise from above is negative
        if self.phase == "approach":
            rx, ry = est.x_m - o.centre_xy[0], est.y_m - o.centre_xy[1]
            angle = math.atan2(ry, rx) if math.hypot(rx, ry) > 1e-6 else 0.0
            target = self._point(o, angle)
            t.step_xy(dt, h, p["WP_ACC"], target=target)
            if math.hypot(t.pos[0] - target[0], t.pos[1] - target[1]) < ON_CIRCLE_M:
                self.phase, self.angle = "orbit", angle
                self.v = 0.0
        else:
            v_goal = orbit_speed(o.speed_m_s, o.radius_m)
            dv = p["WP_ACC"] * dt
            self.v = min(v_goal, self.v + dv) if self.v < v_goal else max(v_goal, self.v - dv)
            self.angle = wrap_pi(self.angle + turn * self.v / o.radius_m * dt)
            c, s = math.cos(self.angle), math.sin(self.angle)
            r, v = o.radius_m, self.v
            t.pos[0], t.pos[1] = o.centre_xy[0] + r * c, o.centre_xy[1] + r * s
            t.vel[0], t.vel[1] = -turn * v * s, turn * v * c
            t.acc[0], t.acc[1] = -v * v / r * c, -v * v / r * s
            t.arrived_xy = False
        self._yaw(ctx, o, turn, dt)
        return pos_setpoint(ctx)

    def _yaw(self, ctx: ModeContext, o: Orbit, turn: float, dt: float) -> None:
        rate = math.radians(ctx.params["NAV_YAW_RATE"])
        t = ctx.traj
        if o.yaw_behaviour == YAW_CENTRE:
            want = math.atan2(o.centre_xy[1] - t.pos[1], o.centre_xy[0] - t.pos[0])
        elif o.yaw_behaviour == YAW_TANGENT and self.phase == "orbit":
            want = wrap_pi(self.angle + turn * math.pi / 2)
        elif o.yaw_behaviour == YAW_INITIAL:
            want = self.psi0
        else:
            ctx.yaw.step_rate(0.0, rate, dt)
            return
        ctx.yaw.step_to(want, rate, dt)
