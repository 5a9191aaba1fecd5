"""GUIDED (PX4: Offboard, and the Takeoff and goto of its Hold): the MAVLink targets and the
mode that flies them.  Targets arrive in NED/FRD (the CommanderAPI convention) and are kept
in the paper frame, converted through frames.py.  Sub-modes, by the kind of the last target:
hold, pos (position, optionally moving), vel, acc, att (attitude), and a take-off.

- A position target goes through the trajectory generator (WP_SPD, WP_SPD_UP/DN, WP_ACC):
  a far step becomes a moving setpoint the cascade can track.  With a velocity (and an
  acceleration) it is a moving target, extrapolated between the client's updates.
- A velocity or acceleration target drives the setpoint at that velocity (the setpoint
  position integrates it, so the vehicle holds position when it ends); it and attitude
  targets must be refreshed within GUID_TIMEOUT, else the vehicle stops and holds.
- Targets sent before the switch to GUIDED are applied when the switch comes within 1 s
  (MAVSDK sends the first offboard setpoint before its mode command).
- On the ground (armed), a target that climbs takes off (PX4's offboard take-off).
- offboard (the px4 profile): entering needs a setpoint stream (COM_OF_LOSS_T), and a
  take-off ends in Hold (BRAKE), as PX4's Takeoff mode does.
"""
from __future__ import annotations

import math
from typing import Callable

from firmware_sim import frames
from firmware_sim.modes.base import (LEASH_XY_M, LEASH_Z_M, Mode, check_touchdown, ground_idle,
                                     hold_here, liftoff, pos_setpoint, restart_at_estimate,
                                     shift_setpoint)
from firmware_sim.modes.context import NEVER_US, ModeContext
from firmware_sim.types import AttitudeSetpoint, Estimate, Reason

TAKEOFF_TRIGGER_M = 0.5       # a GUIDED target this far above the vehicle takes off (PX4 style)
PENDING_S = 1.0               # a target sent this long before the switch to GUIDED still counts
MAX_TAKEOFF_ALT_M = 1000.0


CLIMB_GAIN_1_S = 3.0         # vertical speed loop of attitude targets with a climb rate

class GuidedTarget:
    """The last GUIDED target [paper frame]. kind: hold | pos | vel | acc | att."""

    def __init__(self) -> None:
        self.clear_to_hold()
        self.t_us = NEVER_US

    def clear_to_hold(self) -> None:
        self.kind = "hold"
        self.streamed = False       # from a setpoint stream (px4 OFFBOARD's loss check)
        self.pos = self.vel = self.acc = None
        self.psi = self.psi_rate = None
        self.att = (0.0, 0.0)
        self.thrust_n = 0.0
        self.climb_m_s: float | None = None    # ArduCopter's thrust read as a climb rate (z up)

    def set_position(self, pos, vel, t_us: int, acc=None) -> None:
        self.kind, self.pos, self.vel, self.acc, self.t_us = "pos", pos, vel, acc, t_us


class Guided(Mode):
    name = "GUIDED"
    keeps_takeoff = True

    def __init__(self, offboard: bool = False, refuses_takeoff_in_flight: bool = False) -> None:
        self.offboard = offboard            # PX4's OFFBOARD rules (the px4 profile)
        self.refuses_takeoff_in_flight = refuses_takeoff_in_flight   # ArduCopter's rule
        self.target = GuidedTarget()
        self.takeoff_xy = (0.0, 0.0)
        self.stream_t_us = NEVER_US         # the last streamed target (offboard loss)
        self._pending: tuple[int, Callable[[], None]] | None = None

    def reset(self) -> None:
        """At boot: no target, no stream."""
        self.target.clear_to_hold()
        self.target.t_us = NEVER_US
        self.stream_t_us = NEVER_US
        self._pending = None

    # --- the mode ------------------------------------------------------------------------
    def entry_reason(self, ctx: ModeContext) -> str | None:
        if self.offboard and ctx.t_us - self.stream_t_us > ctx.params["COM_OF_LOSS_T"] * 1e6:
            return "Offboard needs a setpoint stream: send setpoints first"
        return None

    def enter(self, ctx: ModeContext) -> None:
        self.target.clear_to_hold()
        pend = self._pending
        if pend is not None and ctx.t_us - pend[0] <= PENDING_S * 1e6:
            pend[1]()
        self._pending = None

    def on_arm(self, ctx: ModeContext) -> None:
        """Armed in GUIDED: keep a target sent just before (the client streams it anyway)."""

    def estimator_reset(self, ctx: ModeContext, dxy, dz) -> None:
        """ArduCopter: the target moves with the estimate (AC_PosControl, the default), and
        so does a take-off's x/y (AC_AutoTakeoff::run holds it with input_vel_accel_NE_m(0);
        its altitude, complete_alt, is absolute); a position target stays
        (ModeGuided::pos_control_run shapes towards guided_pos_target_cm again with
        input_pos_xyz): the vehicle flies the difference; velocity, acceleration and hold
        targets have no point, so the vehicle stays put.  PX4: a streamed (Offboard) target
        is mc_pos_control's setpoint, shifted by the jump until the client's next one, which
        is where the client says (the same); a take-off or a reposition is flown by
        FlightTaskAuto (the setpoint restarts at the vehicle, the navigator's point stays)."""
        flight = ctx.flight
        if ctx.profile == "px4":
            if flight.takeoff_z is not None or self.commanded(ctx):
                restart_at_estimate(ctx, dxy, dz)
            else:
                shift_setpoint(ctx, dxy, dz)
            return
        shift_setpoint(ctx, dxy, dz)
        if flight.takeoff_z is not None and dxy is not None:
            self.takeoff_xy = (self.takeoff_xy[0] + dxy[0], self.takeoff_xy[1] + dxy[1])

    def commanded(self, ctx: ModeContext) -> bool:
        """Flying to a target a command gave (DO_REPOSITION, a take-off's end), not a stream:
        PX4 shows that as Hold, not Offboard."""
        g = self.target
        return ctx.flight.takeoff_z is None and g.kind == "pos" and not g.streamed

    # --- targets (NED in, paper frame inside) ------------------------------------------
    def _call(self, ctx: ModeContext, apply: Callable[[], None]) -> None:
        """Apply now in GUIDED; otherwise keep it for a switch to GUIDED within 1 s."""
        self.stream_t_us = ctx.t_us
        if ctx.mode == self.name:
            apply()
        else:
            self._pending = (ctx.t_us, apply)

    def takeoff(self, ctx: ModeContext, alt_m: float | None) -> str | None:
        """NAV_TAKEOFF to `alt_m` above home (None, NaN or 0: PILOT_TKO_ALT_M).  In flight,
        per profile: ArduCopter refuses (Mode::do_user_takeoff returns false unless
        ap.land_complete: "can't takeoff again!"), the Reason key "flying"; PX4 takes off
        from where it is and never descends (navigator/takeoff.cpp set_takeoff_position: no
        altitude -> the current one + MIS_TAKEOFF_ALT, "Using default takeoff altitude";
        one below the vehicle -> the current one, "Already higher than takeoff altitude")."""
        default = alt_m is None or math.isnan(alt_m) or alt_m == 0.0   # unused param: NaN or 0
        if default:
            alt_m = ctx.params["PILOT_TKO_ALT_M"]
        if not 0.0 < alt_m <= MAX_TAKEOFF_ALT_M:
            return f"take-off altitude {alt_m:g} m out of range (0, {MAX_TAKEOFF_ALT_M:g}]"
        if not ctx.armed:
            return "not armed"
        flying = ctx.flight.flying
        if flying and self.refuses_takeoff_in_flight:
            return Reason("already flying", "flying")
        est = ctx.est
        target_z = ctx.home_pos[2] + alt_m
        if flying:
            if default:
                target_z = est.z_m + alt_m
                ctx.message(6, f"Using default takeoff altitude: {alt_m:.1f} m")
            elif target_z < est.z_m:
                target_z = est.z_m
                ctx.message(2, "Already higher than takeoff altitude")
        if ctx.mode != self.name:        # a take-off needs no offboard stream (px4: Takeoff)
            ctx.request_mode(self.name)
        self.takeoff_xy = (est.x_m, est.y_m)
        ctx.flight.takeoff_z = target_z
        if not flying:
            liftoff(ctx, est)
        ctx.message(6, f"Takeoff to {target_z - ctx.home_pos[2]:.1f} m")
        return None

    def reposition(self, ctx: ModeContext, pos_ned_m, yaw_rad) -> str | None:
        if not ctx.armed:
            return "not armed"
        if not ctx.flight.flying:
            return "not flying: take off first"
        if any(math.isinf(v) for v in pos_ned_m) or (yaw_rad is not None and math.isinf(yaw_rad)):
            return "reposition target not finite"        # NaN: keep that component
        cur = self._current_target(ctx)
        want = frames.paper_from_ned(*pos_ned_m)
        pos = tuple(w if math.isfinite(w) else c for w, c in zip(want, cur))
        reason = ctx.too_far(pos)
        if reason:
            return reason
        if ctx.mode != self.name:
            ctx.request_mode(self.name)
        g = self.target
        g.set_position(pos, None, ctx.t_us)
        g.streamed = False
        if yaw_rad is not None and math.isfinite(yaw_rad):
            g.psi, g.psi_rate = frames.paper_yaw_from_ned(yaw_rad), None
        ctx.flight.takeoff_z = None
        return None

    def _current_target(self, ctx: ModeContext) -> tuple[float, float, float]:
        g = self.target
        if ctx.mode == self.name and g.kind == "pos":
            return g.pos
        return tuple(ctx.traj.pos)

    def set_position_target(self, ctx: ModeContext, pos_ned_m, vel_ned_m_s, acc_ned_m_s2,
                            yaw_rad, yaw_rate_rad_s) -> str | None:
        if pos_ned_m is None and vel_ned_m_s is None and acc_ned_m_s2 is None \
                and yaw_rad is None and yaw_rate_rad_s is None:
            return "empty setpoint"
        pos = frames.paper_from_ned(*pos_ned_m) if pos_ned_m is not None else None
        vel = frames.paper_from_ned(*vel_ned_m_s) if vel_ned_m_s is not None else None
        acc = frames.paper_from_ned(*acc_ned_m_s2) if acc_ned_m_s2 is not None else None
        for v in (pos, vel, acc):
            if v is not None and not all(math.isfinite(c) for c in v):
                return "setpoint not finite"
        if pos is not None:
            reason = ctx.too_far(pos)
            if reason:
                return reason
        for v in (yaw_rad, yaw_rate_rad_s):
            if v is not None and not math.isfinite(v):
                return "yaw not finite"
        psi = frames.paper_yaw_from_ned(yaw_rad) if yaw_rad is not None else None
        psi_rate = (frames.paper_rates_from_frd(0.0, 0.0, yaw_rate_rad_s)[2]
                    if yaw_rate_rad_s is not None else None)

        def apply() -> None:
            g, t = self.target, ctx.t_us
            g.streamed = True
            if pos is not None:
                g.set_position(pos, vel, t, acc)
            elif vel is not None:
                g.kind, g.vel, g.acc, g.t_us = "vel", vel, None, t
            elif acc is not None:
                if g.kind not in ("vel", "acc"):
                    g.vel = tuple(ctx.traj.vel)
                g.kind, g.acc, g.t_us = "acc", acc, t
            else:
                g.t_us = t
                if g.kind == "hold":                    # yaw only: hold here, turn
                    g.set_position(self._current_target(ctx), None, t)
            if psi is not None:
                g.psi, g.psi_rate = psi, None
            elif psi_rate is not None:
                g.psi, g.psi_rate = None, psi_rate
            if pos is not None or vel is not None or acc is not None:
                ctx.flight.takeoff_z = None     # a target replaces a take-off in progress

        self._call(ctx, apply)
        return None

    def set_attitude_target(self, ctx: ModeContext, roll_rad, pitch_rad, yaw_rad, yaw_rate_rad_s,
                            thrust_fraction, climb_rate_m_s: float | None = None) -> str | None:
        """climb_rate_m_s (z up) given: the altitude follows it and thrust_fraction is ignored
        (ArduCopter's default reading of SET_ATTITUDE_TARGET's thrust, mavlink/setpoints.py)."""
        vals = [roll_rad, pitch_rad, thrust_fraction] + [v for v in (yaw_rad, yaw_rate_rad_s) if v is not None]
        if not all(math.isfinite(v) for v in vals):
            return "attitude target not finite"
        p = ctx.params
        tilt_max = math.radians(p["ANGLE_MAX_DEG"]) if "ANGLE_MAX_DEG" in p else 0.6
        if abs(roll_rad) > tilt_max or abs(pitch_rad) > tilt_max:
            return f"attitude target beyond {math.degrees(tilt_max):.0f} deg"
        if not 0.0 <= thrust_fraction <= 1.0:
            return "thrust must be in [0, 1]"
        phi, theta, _ = frames.paper_euler_from_ned(roll_rad, pitch_rad, 0.0)
        psi = frames.paper_yaw_from_ned(yaw_rad) if yaw_rad is not None else None
        psi_rate = (frames.paper_rates_from_frd(0.0, 0.0, yaw_rate_rad_s)[2]
                    if yaw_rate_rad_s is not None else 0.0)
        thrust = thrust_fraction * ctx.max_n()
        if climb_rate_m_s is not None and not math.isfinite(climb_rate_m_s):
            return "climb rate not finite"

        def apply() -> None:
            g = self.target
            g.kind, g.att, g.thrust_n, g.t_us = "att", (phi, theta), thrust, ctx.t_us
            g.climb_m_s = climb_rate_m_s
            g.streamed = True
            g.psi, g.psi_rate = psi, (None if psi is not None else psi_rate)
            ctx.flight.takeoff_z = None

        self._call(ctx, apply)
        return None

    # --- flying ----------------------------------------------------------------------------
    def run(self, ctx: ModeContext, dt: float):
        g, est, f = self.target, ctx.est, ctx.flight
        if not f.flying:
            if not self._wants_air(ctx, est):
                return ground_idle(ctx, est)
            liftoff(ctx, est)
        elif f.takeoff_z is None and check_touchdown(ctx):
            g.clear_to_hold()
            return ground_idle(ctx, est)
        p, t = ctx.params, ctx.traj
        h, up, dn = ctx.wp_speeds()
        stale = ctx.t_us - g.t_us > p["GUID_TIMEOUT"] * 1e6
        if f.takeoff_z is not None:
            return self._takeoff_step(ctx, dt)
        if g.kind == "att":
            if not stale:
                return self._attitude(ctx, est, dt)
            ctx.message(4, "Guided: attitude target timed out, holding position")
            g.clear_to_hold()
            hold_here(ctx, est)
        self._yaw(ctx, dt, stale)
        if ctx.land_detector.landed and not f.left_ground:
            # still on the ground: the heading cannot follow a yaw rate, and a yaw error that
            # grows there takes the whole motor range from the collective (the mixer gives
            # yaw its room first), so the vehicle never lifts (ArduCopter and PX4 hold the
            # yaw target at the heading while landed)
            ctx.yaw.reset(est.psi_rad)
        if g.kind == "pos":
            age_s = (ctx.t_us - g.t_us) / 1e6
            vel = g.vel if g.vel is not None else (0.0, 0.0, 0.0)
            acc = g.acc if g.acc is not None else (0.0, 0.0, 0.0)
            # a moving target: extrapolate between the client's updates
            tgt = [g.pos[i] + vel[i] * age_s + 0.5 * acc[i] * age_s * age_s for i in range(3)]
            tv = [vel[i] + acc[i] * age_s for i in range(3)]
            if stale:
                tv = [0.0, 0.0, 0.0]
            t.step_xy(dt, h, p["WP_ACC"], target=(tgt[0], tgt[1]), target_vel=(tv[0], tv[1]))
            t.step_z(dt, up, dn, p["WP_ACC_Z"], target=tgt[2], target_vel=tv[2])
            if stale and g.vel is not None:     # a moving target that stopped updating stops
                g.set_position(tuple(tgt), None, ctx.t_us)
            return pos_setpoint(ctx)
        # velocity, acceleration or hold: a commanded velocity, position integrated
        if g.kind == "acc" and not stale:
            g.vel = tuple(g.vel[i] + g.acc[i] * dt for i in range(3))
            vh = math.hypot(g.vel[0], g.vel[1])
            k = h / vh if vh > h else 1.0
            g.vel = (g.vel[0] * k, g.vel[1] * k, min(up, max(-dn, g.vel[2])))
        vel = g.vel if (g.kind in ("vel", "acc") and not stale) else (0.0, 0.0, 0.0)
        if stale and g.kind in ("vel", "acc"):
            ctx.message(4, "Guided: velocity target timed out, holding position")
            g.clear_to_hold()
        t.step_xy(dt, h, p["WP_ACC"], vel_cmd=(vel[0], vel[1]))
        t.step_z(dt, up, dn, p["WP_ACC_Z"], vel_cmd=vel[2])
        t.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
        return pos_setpoint(ctx)

    def _takeoff_step(self, ctx: ModeContext, dt: float):
        p, t, f, g = ctx.params, ctx.traj, ctx.flight, self.target
        h, up, dn = ctx.wp_speeds()
        t.step_xy(dt, h, p["WP_ACC"], target=self.takeoff_xy)
        t.step_z(dt, up, dn, p["WP_ACC_Z"], target=f.takeoff_z)
        ctx.yaw.step_rate(0.0, math.inf, dt)
        if abs(ctx.est.z_m - f.takeoff_z) < p["WP_RADIUS_M"] and f.left_ground:
            g.set_position((self.takeoff_xy[0], self.takeoff_xy[1], f.takeoff_z), None, ctx.t_us)
            g.streamed = False
            f.takeoff_z = None
            ctx.message(6, "Takeoff complete")
            if self.offboard:     # PX4: Takeoff ends in Hold, not Offboard
                ctx.request_mode("BRAKE")
        return pos_setpoint(ctx)

    def _wants_air(self, ctx: ModeContext, est: Estimate) -> bool:
        """On the ground in GUIDED: take-off requested, or a target that climbs."""
        g = self.target
        if ctx.flight.takeoff_z is not None:
            return True
        if ctx.t_us - g.t_us > ctx.params["GUID_TIMEOUT"] * 1e6:
            return False
        if g.kind == "pos":
            return g.pos[2] > est.z_m + TAKEOFF_TRIGGER_M
        if g.kind in ("vel", "acc"):
            return g.vel[2] > 0.1 or (g.kind == "acc" and g.acc[2] > 0.1)
        if g.kind == "att":
            return (g.climb_m_s > 0.0) if g.climb_m_s is not None else g.thrust_n > ctx.hover_n()
        return False

    def _yaw(self, ctx: ModeContext, dt: float, stale: bool) -> None:
        g = self.target
        if g.psi is not None:
            ctx.yaw.step_to(g.psi, math.radians(ctx.params["NAV_YAW_RATE"]), dt)
        elif g.psi_rate is not None and not stale:
            ctx.yaw.step_rate(g.psi_rate, math.inf, dt)
        else:
            ctx.yaw.step_rate(0.0, math.inf, dt)

    def _attitude(self, ctx: ModeContext, est: Estimate, dt: float) -> AttitudeSetpoint:
        g = self.target
        if g.psi is not None:
            ctx.yaw.step_to(g.psi, math.radians(ctx.params["NAV_YAW_RATE"]), dt)
        else:
            ctx.yaw.step_rate(g.psi_rate or 0.0, math.inf, dt)
        ctx.traj.reset((est.x_m, est.y_m, est.z_m), (est.vx_m_s, est.vy_m_s, est.vz_m_s))
        thrust = g.thrust_n
        if g.climb_m_s is not None:
            # the climb rate held by a vertical speed loop: thrust = m (g + k dvz) / tilt,
            # within the motors' range (ArduCopter's pos_control z-velocity controller)
            tilt = max(0.5, math.cos(g.att[0]) * math.cos(g.att[1]))
            want = ctx.hover_n() * (1.0 + CLIMB_GAIN_1_S * (g.climb_m_s - est.vz_m_s) / ctx.g()) / tilt
            thrust = min(ctx.max_n(), max(0.0, want))
        return AttitudeSetpoint(g.att[0], g.att[1], ctx.yaw.psi, ctx.yaw.rate, thrust)
