"""The flight-mode interface (as ArduCopter's `Mode`: init/run/exit, one subclass per mode)
and the pieces every mode shares: the setpoint from the trajectory, ground idle, lift-off,
holding here, touchdown.  Paper frame, SI, vehicle time.

A mode's `run(ctx, dt)` returns what the cascade tracks: a PositionSetpoint (the whole
cascade, eq. 44-47) or an AttitudeSetpoint (the attitude loop alone, eq. 46-47).
"""
from __future__ import annotations

from firmware_sim.modes.context import ModeContext
from firmware_sim.types import AttitudeSetpoint, Estimate, PositionSetpoint

TOUCHDOWN_CONFIRM_S = 0.25    # landed this long while flying ends the flight
CLIMB_OUT_TIMEOUT_S = 5.0     # after lift-off, a vehicle still on the ground counts as landed
LEASH_XY_M = 3.0              # velocity-driven setpoints stay this close to the vehicle
LEASH_Z_M = 1.5

Setpoint = PositionSetpoint | AttitudeSetpoint


class Mode:
    """One flight mode.  Class attributes say what the commander and failsafes may assume."""
    name = ""
    armable = True            # arming is allowed in this mode
    manual_throttle = False   # the throttle stick is the thrust (STABILIZE)
    pilot_climb = False       # the throttle stick is a climb rate (ALT_HOLD, LOITER, POSHOLD)
    keeps_takeoff = False     # a take-off in progress goes on when this mode is entered
    requires_position = True  # arming needs a position estimate (ArduCopter Mode::requires_GPS)

    def enter(self, ctx: ModeContext) -> None:
        """The mode becomes active (the trajectory already holds here, bumpless)."""

    def on_arm(self, ctx: ModeContext) -> None:
        """Armed in this mode: start it afresh (by default as if entered)."""
        self.enter(ctx)

    def exit(self, ctx: ModeContext) -> None:
        """Another mode takes over."""

    def run(self, ctx: ModeContext, dt: float) -> Setpoint:
        raise NotImplementedError

    def entry_reason(self, ctx: ModeContext) -> str | None:
        """Why a switch to this mode is refused now, or None."""
        return None

    def arming_reason(self, ctx: ModeContext) -> str | None:
        """Why arming in this mode is refused (besides the commander's checks), or None."""
        return None

    def estimator_reset(self, ctx: ModeContext, dxy: tuple[float, float] | None,
                        dz: float | None) -> None:
        """The estimate jumped by dxy [m; paper x, y] (None: no horizontal reset) and dz [m,
        up] (None) since the last update (the estimator's reset counts, compared once per
        position step by the commander).  By default what the profile's position controller
        does, whatever the mode: ArduCopter moves its target with the estimate
        (shift_setpoint), PX4's flight tasks restart their setpoint at the vehicle
        (restart_at_estimate).  Either way the vehicle stays where it is; a goal a mode
        keeps of its own (a GUIDED or AUTO destination, RTL's home) does not move, so the
        vehicle then flies the difference to it, as both autopilots do.  Modes that hold a
        point the autopilot holds in its controller instead override this."""
        if ctx.profile == "px4":
            restart_at_estimate(ctx, dxy, dz)
        else:
            shift_setpoint(ctx, dxy, dz)

    def in_landing(self, ctx: ModeContext) -> bool:
        """Descending to land (EXTENDED_SYS_STATE's landed state)."""
        return False

    def lands(self, ctx: ModeContext) -> bool:
        """Touching down in this mode ends the flight: disarm LAND_DISARM_S later."""
        return False


# --- shared pieces --------------------------------------------------------------------
def pos_setpoint(ctx: ModeContext, acc_ff: tuple[float, float, float] | None = None) -> PositionSetpoint:
    """The trajectory's setpoint and the heading slew, for the whole cascade."""
    t, y = ctx.traj, ctx.yaw
    a = t.acc if acc_ff is None else acc_ff
    return PositionSetpoint(t.pos[0], t.pos[1], t.pos[2], t.vel[0], t.vel[1], t.vel[2],
                            a[0], a[1], a[2], y.psi, y.rate)


def ground_idle(ctx: ModeContext, est: Estimate) -> AttitudeSetpoint:
    """Armed on the ground: motors at MOT_SPIN_ARM, no attitude error to fight the ground."""
    ctx.yaw.reset(est.psi_rad)
    thrust = ctx.params["MOT_SPIN_ARM"] * ctx.hover_n()
    return AttitudeSetpoint(est.phi_rad, est.theta_rad, est.psi_rad, 0.0, thrust)


def liftoff(ctx: ModeContext, est: Estimate) -> None:
    """Start flying from here: the setpoint at the vehicle, the integrators empty."""
    f = ctx.flight
    f.flying = True
    f.liftoff_us = ctx.t_us
    f.left_ground = False
    ctx.traj.reset((est.x_m, est.y_m, est.z_m))
    ctx.yaw.reset(est.psi_rad)
    ctx.cascade.reset_cascade()


def hold_here(ctx: ModeContext, est: Estimate) -> None:
    """The setpoint where the vehicle is, moving as it moves (a bumpless start)."""
    ctx.traj.reset((est.x_m, est.y_m, est.z_m), (est.vx_m_s, est.vy_m_s, est.vz_m_s))
    ctx.yaw.reset(est.psi_rad)


def shift_setpoint(ctx: ModeContext, dxy: tuple[float, float] | None, dz: float | None) -> None:
    """Move the setpoint by an estimator reset's jump: ArduCopter's AC_PosControl
    (libraries/AC_AttitudeControl/AC_PosControl.cpp handle_ekf_xy_reset / handle_ekf_z_reset,
    since renamed handle_ekf_NE_reset / handle_ekf_U_reset, run by every update_xy_controller
    / update_z_controller: pos_target and pos_desired = the new position + the old position
    error, when getLastPosNorthEastReset / getLastPosDownReset report a new reset time) and
    PX4's mc_pos_control (MulticopterPositionControl.cpp Run: a setpoint older
    than the estimate += delta_xy, delta_z when xy_reset_counter / z_reset_counter moved).
    The error stays what it was: the vehicle does not move, and no PID sees a step (the
    position loop's integrators hold accelerations, its D acts on the velocity)."""
    p = ctx.traj.pos
    if dxy is not None:
        p[0] += dxy[0]
        p[1] += dxy[1]
    if dz is not None:
        p[2] += dz


def restart_at_estimate(ctx: ModeContext, dxy: tuple[float, float] | None, dz: float | None) -> None:
    """Restart the setpoint where the vehicle now is, on the axes that were reset: PX4's
    flight tasks (FlightTask::_checkEkfResetCounters calls the task's handlers:
    FlightTaskAuto::_ekfResetHandlerPositionXY / Z, _position_smoothing.forceSetPosition(the
    current position); FlightTaskManualAcceleration's StickAccelerationXY::resetPosition,
    which locks again at the current position; FlightTaskManualAltitude's z lock and
    FlightTaskManualAltitudeSmoothVel's setCurrentPosition).  The velocity is kept."""
    p, est = ctx.traj.pos, ctx.est
    if dxy is not None:
        p[0], p[1] = est.x_m, est.y_m
    if dz is not None:
        p[2] = est.z_m


def check_touchdown(ctx: ModeContext) -> bool:
    """While flying: True (and flying cleared) once the vehicle has settled on the ground."""
    t, f = ctx.t_us, ctx.flight
    if not ctx.land_detector.landed:
        f.left_ground = True
        f.landed_since_us = None
        return False
    if not f.left_ground and t - f.liftoff_us < CLIMB_OUT_TIMEOUT_S * 1e6:
        return False                       # still climbing out
    if f.landed_since_us is None:
        f.landed_since_us = t
    if t - f.landed_since_us < TOUCHDOWN_CONFIRM_S * 1e6:
        return False
    f.flying = False
    f.takeoff_z = None
    f.touchdown_us = t
    ctx.cascade.reset_cascade()
    return True
