"""BRAKE (PX4: Hold): decelerate to a stop at BRAKE_ACCEL_M_S2 and hold there.  AUTO ends
a mission this way, and failsafes hold with it.

After an estimator reset the profiles differ (Brake.estimator_reset): ArduCopter's BRAKE
holds in its position controller, which moves with the estimate (the vehicle stays put);
PX4's Hold flies to the navigator's loiter point, a latitude and longitude that stays, so
the point the brake would have held becomes a goal flown to (`brake_step(..., goal)`)."""
from __future__ import annotations

import math

from firmware_sim.modes.base import (LEASH_XY_M, LEASH_Z_M, Mode, check_touchdown, ground_idle,
                                     pos_setpoint)
from firmware_sim.modes.context import ModeContext

BRAKE_ACCEL_M_S2 = 5.0        # BRAKE's deceleration (ArduCopter: 7.5 m/s^2), within 35 deg tilt


def brake_step(ctx: ModeContext, dt: float, goal: tuple[float, float, float] | None = None):
    """One step of stopping and holding (BRAKE, and AUTO's holds); with a goal [m; paper
    frame], of flying to it and holding there (PX4's Hold after an estimator reset)."""
    est = ctx.est
    if not ctx.flight.flying:
        return ground_idle(ctx, est)
    if check_touchdown(ctx):
        return ground_idle(ctx, est)
    h, up, dn = ctx.wp_speeds()
    t = ctx.traj
    if goal is None:
        t.step_xy(dt, max(h, math.hypot(*t.vel[:2])), BRAKE_ACCEL_M_S2, vel_cmd=(0.0, 0.0))
        t.step_z(dt, max(up, t.vel[2]), max(dn, -t.vel[2]), ctx.params["WP_ACC_Z"], vel_cmd=0.0)
    else:
        t.step_xy(dt, h, ctx.params["WP_ACC"], target=(goal[0], goal[1]))
        t.step_z(dt, up, dn, ctx.params["WP_ACC_Z"], target=goal[2])
    t.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
    ctx.yaw.step_rate(0.0, math.inf, dt)
    return pos_setpoint(ctx)


def stopping_point(ctx: ModeContext) -> tuple[float, float, float]:
    """Where brake_step's setpoint comes to rest from its present speed [m; paper frame]
    (the hold point: PX4's Hold loiters at the stopping point, navigator/loiter.cpp
    setLoiterItemFromCurrentPositionWithBraking)."""
    t = ctx.traj
    vx, vy, vz = t.vel
    k = math.hypot(vx, vy) / (2.0 * BRAKE_ACCEL_M_S2)
    kz = abs(vz) / (2.0 * ctx.params["WP_ACC_Z"])
    return (t.pos[0] + k * vx, t.pos[1] + k * vy, t.pos[2] + kz * vz)


def hold_goal_after_reset(ctx: ModeContext, goal):
    """The goal of a PX4 hold after an estimator reset: the hold point from before the reset
    (navigator/loiter.cpp keeps the loiter point as a latitude and longitude, which the
    reset does not move; FlightTaskAuto flies to it from the vehicle), taken before the
    setpoint restarts at the vehicle; an earlier goal stays.  ArduCopter: none (its holds
    move with the estimate)."""
    if ctx.profile != "px4" or not ctx.flight.flying:
        return goal
    return goal if goal is not None else stopping_point(ctx)


class Brake(Mode):
    name = "BRAKE"

    def __init__(self) -> None:
        self.goal: tuple[float, float, float] | None = None

    def enter(self, ctx: ModeContext) -> None:
        self.goal = None

    def run(self, ctx: ModeContext, dt: float):
        return brake_step(ctx, dt, self.goal)

    def estimator_reset(self, ctx: ModeContext, dxy, dz) -> None:
        """ArduCopter's ModeBrake holds with input_vel_accel_xy(0) in AC_PosControl, moved
        by handle_ekf_xy_reset / handle_ekf_z_reset (the default): it stays put.  PX4's Hold
        (FlightTaskAuto with the navigator's loiter triplet) flies back to its point."""
        self.goal = hold_goal_after_reset(ctx, self.goal)
        super().estimator_reset(ctx, dxy, dz)
