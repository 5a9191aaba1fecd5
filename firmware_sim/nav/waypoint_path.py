"""The setpoint's way to a mission waypoint: straight to it and stop, or, for a pass-through
waypoint, into a rounded corner (trajectory.plan_corner) and on towards the next one.
Paper frame x/y [m], SI.

A path is a list of segments ("line", xy, exit speed m/s) / ("arc", Corner, speed m/s); the
setpoint runs one segment's step per tick.  A passed waypoint hands the rest of its path
(the arc it is on and beyond) to the next leg (`hand_on`), so the arc carries on while the
next item starts.
"""
from __future__ import annotations

import math

from firmware_sim.nav.trajectory import Corner, Trajectory, plan_corner

STOP_DIST_M = 0.1             # a stop at a waypoint: the setpoint this close to it
STOP_SPEED_M_S = 0.2          # and this slow


class WaypointPath:
    def __init__(self) -> None:
        self.forget()

    def forget(self) -> None:
        """No path: the next leg is planned from where the setpoint is."""
        self.segments: list = []
        self.corner: Corner | None = None      # the current waypoint's corner, None: stop there
        self.carry = None                      # (segments, leg start) handed from a passed waypoint

    def take_carry(self):
        carry, self.carry = self.carry, None
        return carry

    def plan(self, carry, here_xy: tuple[float, float], target_xy: tuple[float, float],
             next_xy: tuple[float, float] | None, bound_m: float, speed_m_s: float,
             accel_m_s2: float) -> None:
        """What a passed waypoint left (the rest of its arc), then a line to the target --
        at rest, or (next_xy given) into its corner's arc and on towards next_xy."""
        segs, start = carry if carry is not None else ([], here_xy)
        corner = None
        if next_xy is not None:
            corner = plan_corner(start, target_xy, next_xy, bound_m, speed_m_s, accel_m_s2)
        self.corner = corner
        if corner is None:
            self.segments = list(segs) + [("line", target_xy, 0.0)]
        else:
            self.segments = list(segs) + [("line", corner.entry, corner.speed_m_s),
                                          ("arc", corner, corner.speed_m_s),
                                          ("line", next_xy, 0.0)]

    def step(self, t: Trajectory, dt: float, speed: float, accel: float,
             target_xy: tuple[float, float]) -> None:
        """Advance the horizontal setpoint along the path (one segment's step a tick)."""
        path = self.segments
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
            t.step_xy(dt, speed, accel, target=target_xy)

    @staticmethod
    def stopped(t: Trajectory, target_xy: tuple[float, float]) -> bool:
        """The setpoint has come to rest on a waypoint that is not passed through."""
        return (math.hypot(target_xy[0] - t.pos[0], target_xy[1] - t.pos[1]) < STOP_DIST_M
                and math.hypot(t.vel[0], t.vel[1]) < STOP_SPEED_M_S)

    def corner_missed(self, xy: tuple[float, float]) -> bool:
        """The current waypoint's arc is flown and xy is past its bisector."""
        c = self.corner
        if c is None or any(kind == "arc" and where is c for kind, where, _ in self.segments):
            return False
        return c.passed(xy)

    def hand_on(self) -> None:
        """The waypoint is passed through: its path goes on into the next leg."""
        self.carry = (self.segments[:-1], self.corner.exit)
