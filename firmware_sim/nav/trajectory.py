"""A simple trajectory generator: it moves the position setpoint towards a target at a set
speed with limited acceleration, so that the cascade (eq. 44-45) tracks a moving setpoint
instead of saturating on a large step.  Paper frame (x north, y west, z up), SI.

The horizontal plane and the vertical axis are shaped separately (different speed and
acceleration limits, climb faster than descent).  Each is driven either towards a target
position (with an optional target velocity: a moving target) or at a commanded velocity;
in both cases the setpoint position is the integral of the shaped velocity, so the vehicle
also holds position when the velocity is zero.

The closing speed towards a target follows a square-root braking curve with a linear part
near the target (ArduPilot's `sqrt_controller`): far away it is sqrt(2 a d), which brakes at
exactly the acceleration limit a; inside d < a / k^2 it is k d, which settles without
chattering.  Time is an argument (dt_s).

Rounded corners (AUTO's pass-through waypoints): `plan_corner` fits a circular arc tangent
to both legs at a waypoint, small enough that the arc stays within a given distance of the
waypoint (and so of the legs), and the speed on it, sqrt(a R), keeps the centripetal
acceleration at the limit a.  The setpoint runs the first leg towards the arc's entry with
`step_xy(..., exit_speed_m_s=)` (the braking curve ends at that speed instead of at rest),
then `step_arc` moves it along the arc at that speed, velocity and acceleration fed forward.
"""
from __future__ import annotations

import math

from typing import NamedTuple

from firmware_sim.frames import wrap_pi

NAN = math.nan
CLOSING_GAIN_1_S = 2.0        # k of the linear part of the braking curve [1/s]
ARRIVE_DIST_M = 1e-3          # closer than this, at rest: snapped onto the target
ARRIVE_SPEED_M_S = 1e-2
MIN_CORNER_SPEED_M_S = 0.3    # a corner slower than this is no pass-through: stop there
MIN_TURN_RAD = 1e-3           # a smaller turn is straight on: no arc


class Corner(NamedTuple):
    """A rounded corner at a waypoint [paper frame x/y, m, m/s].  turn +1: left (about z up)."""
    wp: tuple[float, float]          # the waypoint
    entry: tuple[float, float]       # where the arc leaves the first leg
    exit: tuple[float, float]        # where it joins the second
    centre: tuple[float, float]
    radius_m: float
    turn: float
    angle_rad: float                 # the heading change, 0..pi
    speed_m_s: float                 # the speed on the arc
    u_in: tuple[float, float]        # unit direction of the first leg
    u_out: tuple[float, float]       # and of the second

    def passed(self, xy: tuple[float, float]) -> bool:
        """xy is beyond the waypoint's bisector (the line splitting the corner)."""
        bx, by = self.u_in[0] + self.u_out[0], self.u_in[1] + self.u_out[1]
        return (xy[0] - self.wp[0]) * bx + (xy[1] - self.wp[1]) * by > 0.0


def plan_corner(start: tuple[float, float], wp: tuple[float, float], nxt: tuple[float, float],
                bound_m: float, speed_m_s: float, accel_m_s2: float) -> Corner | None:
    """The arc that turns from the leg start->wp onto wp->nxt, staying within bound_m of wp
    (its mid-point is the nearest to wp, at R (1/cos(angle/2) - 1)); its ends at most the
    rest of the first leg and half of the second leg (the next corner's share) from wp.
    None when there is no pass-through: a leg too short, a reversal, too slow a corner."""
    l1 = math.hypot(wp[0] - start[0], wp[1] - start[1])
    l2 = math.hypot(nxt[0] - wp[0], nxt[1] - wp[1])
    if l1 < 1e-6 or l2 < 1e-6 or bound_m <= 0.0:
        return None
    u1 = ((wp[0] - start[0]) / l1, (wp[1] - start[1]) / l1)
    u2 = ((nxt[0] - wp[0]) / l2, (nxt[1] - wp[1]) / l2)
    cross = u1[0] * u2[1] - u1[1] * u2[0]
    angle = math.atan2(abs(cross), u1[0] * u2[0] + u1[1] * u2[1])
    if angle < MIN_TURN_RAD:                         # straight on: no arc, full speed
        return Corner(wp, wp, wp, wp, math.inf, 1.0, 0.0, speed_m_s, u1, u2)
    half = 0.5 * angle
    radius = min(bound_m / (1.0 / math.cos(half) - 1.0), min(l1, 0.5 * l2) / math.tan(half))
    v = min(speed_m_s, math.sqrt(accel_m_s2 * radius))
    if v < MIN_CORNER_SPEED_M_S:
        return None
    d = radius * math.tan(half)
    turn = 1.0 if cross > 0.0 else -1.0
    entry = (wp[0] - u1[0] * d, wp[1] - u1[1] * d)
    centre = (entry[0] - turn * u1[1] * radius, entry[1] + turn * u1[0] * radius)
    return Corner(wp, entry, (wp[0] + u2[0] * d, wp[1] + u2[1] * d), centre, radius, turn,
                  angle, v, u1, u2)


def closing_speed(dist_m: float, accel_m_s2: float, k_1_s: float = CLOSING_GAIN_1_S) -> float:
    """Speed towards a target dist_m away that can still stop at accel_m_s2 [m/s]."""
    if dist_m <= 0.0:
        return 0.0
    linear_dist = accel_m_s2 / (k_1_s * k_1_s)
    if dist_m <= linear_dist:
        return k_1_s * dist_m
    return math.sqrt(2.0 * accel_m_s2 * (dist_m - 0.5 * linear_dist))


class Trajectory:
    """Shaped position / velocity / acceleration setpoint [SI; paper frame]."""

    def __init__(self) -> None:
        self.pos = [0.0, 0.0, 0.0]
        self.vel = [0.0, 0.0, 0.0]
        self.acc = [0.0, 0.0, 0.0]
        self.arrived_xy = True       # the horizontal setpoint sits on its target, at rest
        self.arrived_z = True

    def reset(self, pos: tuple[float, float, float], vel: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Start from here (the current estimate: bumpless mode entry)."""
        self.pos = [float(pos[0]), float(pos[1]), float(pos[2])]
        self.vel = [float(vel[0]), float(vel[1]), float(vel[2])]
        self.acc = [0.0, 0.0, 0.0]
        self.arrived_xy = self.arrived_z = False

    # --- horizontal ----------------------------------------------------------------
    def step_xy(self, dt_s: float, speed_m_s: float, accel_m_s2: float, *,
                target: tuple[float, float] | None = None,
                target_vel: tuple[float, float] = (0.0, 0.0),
                vel_cmd: tuple[float, float] | None = None,
                exit_speed_m_s: float = 0.0) -> None:
        """Advance the horizontal setpoint by dt_s towards `target` (moving at target_vel)
        or at `vel_cmd` (target None). Speed and acceleration limited.  exit_speed_m_s > 0:
        arrive at the target at that speed (a corner's entry) instead of at rest."""
        px, py = self.pos[0], self.pos[1]
        if target is not None:
            dx, dy = target[0] - px, target[1] - py
            dist = math.hypot(dx, dy)
            if exit_speed_m_s > 0.0:
                s = min(speed_m_s, math.sqrt(exit_speed_m_s ** 2 + 2.0 * accel_m_s2 * dist))
            else:
                s = min(speed_m_s, closing_speed(dist, accel_m_s2))
            ux, uy = (dx / dist, dy / dist) if dist > 1e-9 else (0.0, 0.0)
            want = (ux * s + target_vel[0], uy * s + target_vel[1])
        else:
            want = vel_cmd if vel_cmd is not None else (0.0, 0.0)
        wx, wy = _limit2(want[0], want[1], speed_m_s)
        vx, vy = self.vel[0], self.vel[1]
        ax, ay = _limit2((wx - vx) / dt_s, (wy - vy) / dt_s, accel_m_s2)
        nvx, nvy = vx + ax * dt_s, vy + ay * dt_s
        px += 0.5 * (vx + nvx) * dt_s
        py += 0.5 * (vy + nvy) * dt_s
        arrived = False
        if target is not None and target_vel == (0.0, 0.0) and exit_speed_m_s <= 0.0:
            if (math.hypot(target[0] - px, target[1] - py) < ARRIVE_DIST_M
                    and math.hypot(nvx, nvy) < ARRIVE_SPEED_M_S):
                px, py, nvx, nvy, ax, ay = target[0], target[1], 0.0, 0.0, 0.0, 0.0
                arrived = True
        self.pos[0], self.pos[1] = px, py
        self.vel[0], self.vel[1] = nvx, nvy
        self.acc[0], self.acc[1] = ax, ay
        self.arrived_xy = arrived

    def step_arc(self, dt_s: float, c: Corner, speed_m_s: float = math.inf) -> bool:
        """Move the horizontal setpoint along the corner's arc at its speed (or speed_m_s,
        a lower speed set since it was planned), from where the setpoint is projected onto
        it; True (setpoint at the exit, on the second leg) when the arc is done."""
        v = min(c.speed_m_s, speed_m_s)
        if c.angle_rad > 0.0:
            rx, ry = self.pos[0] - c.centre[0], self.pos[1] - c.centre[1]
            ex, ey = c.entry[0] - c.centre[0], c.entry[1] - c.centre[1]
            start = math.atan2(ey, ex)
            # (behind the entry, e.g. pulled back by the leash: counted from the entry)
            done = max(0.0, c.turn * wrap_pi(math.atan2(ry, rx) - start))
            done += v * dt_s / c.radius_m
            if done < c.angle_rad:
                phi = start + c.turn * done
                cph, sph = math.cos(phi), math.sin(phi)
                r = c.radius_m
                self.pos[0], self.pos[1] = c.centre[0] + r * cph, c.centre[1] + r * sph
                self.vel[0], self.vel[1] = -c.turn * v * sph, c.turn * v * cph
                self.acc[0], self.acc[1] = -v * v / r * cph, -v * v / r * sph
                self.arrived_xy = False
                return False
        self.pos[0], self.pos[1] = c.exit
        self.vel[0], self.vel[1] = c.u_out[0] * v, c.u_out[1] * v
        self.acc[0], self.acc[1] = 0.0, 0.0
        self.arrived_xy = False
        return True

    # --- vertical ------------------------------------------------------------------
    def step_z(self, dt_s: float, up_m_s: float, down_m_s: float, accel_m_s2: float, *,
               target: float | None = None, target_vel: float = 0.0,
               vel_cmd: float | None = None) -> None:
        """Advance the vertical setpoint (z up) towards `target` or at `vel_cmd`."""
        pz, vz = self.pos[2], self.vel[2]
        if target is not None:
            d = target - pz
            s = closing_speed(abs(d), accel_m_s2)
            want = math.copysign(s, d) + target_vel
        else:
            want = vel_cmd if vel_cmd is not None else 0.0
        want = min(up_m_s, max(-down_m_s, want))
        az = min(accel_m_s2, max(-accel_m_s2, (want - vz) / dt_s))
        nvz = vz + az * dt_s
        pz += 0.5 * (vz + nvz) * dt_s
        arrived = False
        if target is not None and target_vel == 0.0:
            if abs(target - pz) < ARRIVE_DIST_M and abs(nvz) < ARRIVE_SPEED_M_S:
                pz, nvz, az = target, 0.0, 0.0
                arrived = True
        self.pos[2], self.vel[2], self.acc[2] = pz, nvz, az
        self.arrived_z = arrived

    # --- keeping the setpoint near the vehicle --------------------------------------
    def leash(self, est_pos: tuple[float, float, float], max_xy_m: float, max_z_m: float) -> bool:
        """Pull the setpoint back to within max_xy_m / max_z_m of the vehicle (a vehicle that
        cannot follow, e.g. against a limit, must not leave its setpoint running away).
        Returns True when it had to."""
        pulled = False
        dx, dy = self.pos[0] - est_pos[0], self.pos[1] - est_pos[1]
        d = math.hypot(dx, dy)
        if d > max_xy_m:
            k = max_xy_m / d
            self.pos[0], self.pos[1] = est_pos[0] + dx * k, est_pos[1] + dy * k
            pulled = True
        dz = self.pos[2] - est_pos[2]
        if abs(dz) > max_z_m:
            self.pos[2] = est_pos[2] + math.copysign(max_z_m, dz)
            pulled = True
        return pulled


class YawSlew:
    """A heading setpoint that turns towards its target at a limited rate [rad, rad/s; psi]."""

    def __init__(self, psi_rad: float = 0.0):
        self.psi = psi_rad
        self.rate = 0.0

    def reset(self, psi_rad: float) -> None:
        self.psi = wrap_pi(psi_rad)
        self.rate = 0.0

    def step_to(self, target_psi_rad: float, max_rate_rad_s: float, dt_s: float) -> None:
        err = wrap_pi(target_psi_rad - self.psi)
        step = max(-max_rate_rad_s * dt_s, min(max_rate_rad_s * dt_s, err))
        self.psi = wrap_pi(self.psi + step)
        self.rate = step / dt_s

    def step_rate(self, rate_rad_s: float, max_rate_rad_s: float, dt_s: float) -> None:
        r = max(-max_rate_rad_s, min(max_rate_rad_s, rate_rad_s))
        self.psi = wrap_pi(self.psi + r * dt_s)
        self.rate = r


def _limit2(x: float, y: float, limit: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    if n > limit > 0.0:
        k = limit / n
        return x * k, y * k
    if limit <= 0.0:
        return 0.0, 0.0
    return x, y
