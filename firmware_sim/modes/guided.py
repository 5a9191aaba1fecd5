"""GUIDED: the MAVLink targets (position, velocity, acceleration, yaw, yaw rate, attitude,
reposition, speed changes) and the mode that flies them.  Targets arrive in NED/FRD (the
CommanderAPI convention) and are kept in the paper frame, converted through frames.py.

- A position target goes through the trajectory generator (WP_SPD, WP_SPD_UP/DN, WP_ACC):
  a far step becomes a moving setpoint the cascade can track.  With a velocity (and an
  acceleration) it is a moving target, extrapolated between the client's updates.
- A velocity or acceleration target drives the setpoint at that velocity (the setpoint
  position integrates it, so the vehicle holds position when it ends); it and attitude
  targets must be refreshed within GUID_TIMEOUT, else the vehicle stops and holds.
- Targets sent before the switch to GUIDED are applied when the switch comes within 1 s
  (MAVSDK sends the first offboard setpoint before its mode command).
- On the ground (armed), a target that climbs takes off (PX4's offboard take-off).
"""
from __future__ import annotations

import math
from typing import Callable

from firmware_sim import frames
from firmware_sim.modes.flight_modes import LEASH_XY_M, LEASH_Z_M, TAKEOFF_TRIGGER_M
from firmware_sim.types import AttitudeSetpoint, Estimate


class GuidedTarget:
    """The last GUIDED target [paper frame]. kind: hold | pos | vel | acc | att."""

    def __init__(self) -> None:
        self.clear_to_hold()
        self.t_us = -(1 << 62)

    def clear_to_hold(self) -> None:
        self.kind = "hold"
        self.streamed = False       # from a setpoint stream (px4 OFFBOARD's loss check)
        self.pos = self.vel = self.acc = None
        self.psi = self.psi_rate = None
        self.att = (0.0, 0.0)
        self.thrust_n = 0.0

    def set_position(self, pos, vel, t_us: int, acc=None) -> None:
        self.kind, self.pos, self.vel, self.acc, self.t_us = "pos", pos, vel, acc, t_us


class GuidedMode:
    """GUIDED of the Commander (mixin: uses its attributes)."""

    # --- GUIDED targets (NED in, paper frame inside) ----------------------------------
    def _guided_call(self, apply: Callable[[], None]) -> None:
        """Apply now in GUIDED; otherwise keep it for a switch to GUIDED within 1 s (MAVSDK
        sends the first offboard setpoint before the mode command)."""
        self._offboard_setpoint()
        if self.mode == "GUIDED":
            apply()
        else:
            self._pending_guided = (self._t_us, apply)

    def _too_far(self, pos_paper) -> str | None:
        lim = self.params["HOME_MAX_DIST"]
        if math.hypot(pos_paper[0], pos_paper[1]) > lim or abs(pos_paper[2]) > lim:
            return f"target farther than HOME_MAX_DIST ({lim:g} m)"
        return None

    def reposition(self, pos_ned_m, yaw_rad) -> str | None:
        if not self.armed:
            return "not armed"
        if not self.flying:
            return "not flying: take off first"
        cur = self._current_target_paper()
        want = frames.paper_from_ned(*pos_ned_m)
        pos = tuple(w if math.isfinite(w) else c for w, c in zip(want, cur))
        reason = self._too_far(pos)
        if reason:
            return reason
        if self.mode != "GUIDED":
            self._enter_mode("GUIDED")
        g = self.guided
        g.set_position(pos, None, self._t_us)
        g.streamed = False
        if yaw_rad is not None and math.isfinite(yaw_rad):
            g.psi, g.psi_rate = frames.paper_yaw_from_ned(yaw_rad), None
        self.takeoff_z = None
        return None

    def _current_target_paper(self) -> tuple[float, float, float]:
        g = self.guided
        if self.mode == "GUIDED" and g.kind == "pos":
            return g.pos
        return tuple(self.traj.pos)

    def set_speed(self, horizontal_m_s, vertical_m_s) -> str | None:
        for v, top, what in ((horizontal_m_s, 30.0, "horizontal"), (vertical_m_s, 10.0, "vertical")):
            if v is not None and math.isfinite(v) and v > top:
                return f"{what} speed {v:g} m/s above {top:g}"
        if horizontal_m_s is not None and math.isfinite(horizontal_m_s) and horizontal_m_s > 0:
            self._speed_h = float(horizontal_m_s)
        if vertical_m_s is not None and math.isfinite(vertical_m_s) and vertical_m_s > 0:
            self._speed_v = float(vertical_m_s)
        return None

    def set_position_target(self, pos_ned_m, vel_ned_m_s, acc_ned_m_s2, yaw_rad, yaw_rate_rad_s) -> str | None:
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
            reason = self._too_far(pos)
            if reason:
                return reason
        for v in (yaw_rad, yaw_rate_rad_s):
            if v is not None and not math.isfinite(v):
                return "yaw not finite"
        psi = frames.paper_yaw_from_ned(yaw_rad) if yaw_rad is not None else None
        psi_rate = (frames.paper_rates_from_frd(0.0, 0.0, yaw_rate_rad_s)[2]
                    if yaw_rate_rad_s is not None else None)

        def apply() -> None:
            g, t = self.guided, self._t_us
            g.streamed = True
            if pos is not None:
                g.set_position(pos, vel, t, acc)
            elif vel is not None:
                g.kind, g.vel, g.acc, g.t_us = "vel", vel, None, t
            elif acc is not None:
                if g.kind not in ("vel", "acc"):
                    g.vel = tuple(self.traj.vel)
                g.kind, g.acc, g.t_us = "acc", acc, t
            else:
                g.t_us = t
                if g.kind == "hold":                    # yaw only: hold here, turn
                    g.set_position(self._current_target_paper(), None, t)
            if psi is not None:
                g.psi, g.psi_rate = psi, None
            elif psi_rate is not None:
                g.psi, g.psi_rate = None, psi_rate
            if pos is not None or vel is not None or acc is not None:
                self.takeoff_z = None           # a target replaces a take-off in progress

        self._guided_call(apply)
        return None

    def set_attitude_target(self, roll_rad, pitch_rad, yaw_rad, yaw_rate_rad_s, thrust_fraction) -> str | None:
        vals = [roll_rad, pitch_rad, thrust_fraction] + [v for v in (yaw_rad, yaw_rate_rad_s) if v is not None]
        if not all(math.isfinite(v) for v in vals):
            return "attitude target not finite"
        tilt_max = math.radians(self.params["ANGLE_MAX_DEG"]) if "ANGLE_MAX_DEG" in self.params else 0.6
        if abs(roll_rad) > tilt_max or abs(pitch_rad) > tilt_max:
            return f"attitude target beyond {math.degrees(tilt_max):.0f} deg"
        if not 0.0 <= thrust_fraction <= 1.0:
            return "thrust must be in [0, 1]"
        phi, theta, _ = frames.paper_euler_from_ned(roll_rad, pitch_rad, 0.0)
        psi = frames.paper_yaw_from_ned(yaw_rad) if yaw_rad is not None else None
        psi_rate = (frames.paper_rates_from_frd(0.0, 0.0, yaw_rate_rad_s)[2]
                    if yaw_rate_rad_s is not None else 0.0)
        thrust = thrust_fraction * self._max_n()

        def apply() -> None:
            g = self.guided
            g.kind, g.att, g.thrust_n, g.t_us = "att", (phi, theta), thrust, self._t_us
            g.streamed = True
            g.psi, g.psi_rate = psi, (None if psi is not None else psi_rate)
            self.takeoff_z = None

        self._guided_call(apply)
        return None

    # --- GUIDED ---------------------------------------------------------------------
    def _run_guided(self, est: Estimate, dt: float):
        g = self.guided
        if not self.flying:
            if not self._guided_wants_air(est):
                return self._ground_idle(est)
            self._liftoff(est)
        elif self.takeoff_z is None and self._check_touchdown():
            g.clear_to_hold()
            return self._ground_idle(est)
        p = self.params
        h, up, dn = self._wp_speeds()
        stale = self._t_us - g.t_us > p["GUID_TIMEOUT"] * 1e6
        if self.takeoff_z is not None:
            self.traj.step_xy(dt, h, p["WP_ACC"], target=self.takeoff_xy)
            self.traj.step_z(dt, up, dn, p["WP_ACC_Z"], target=self.takeoff_z)
            self.yaw.step_rate(0.0, math.inf, dt)
            if abs(est.z_m - self.takeoff_z) < p["WP_RADIUS_M"] and self._left_ground:
                g.set_position((self.takeoff_xy[0], self.takeoff_xy[1], self.takeoff_z), None, self._t_us)
                g.streamed = False
                self.takeoff_z = None
                self.message(6, "Takeoff complete")
                if self.guided_is_offboard:     # PX4: Takeoff ends in Hold, not Offboard
                    self._enter_mode("BRAKE")
            return self._pos_setpoint()
        if g.kind == "att":
            if not stale:
                return self._guided_attitude(est, dt)
            self.message(4, "Guided: attitude target timed out, holding position")
            g.clear_to_hold()
            self._hold_here(est)
        self._guided_yaw(dt, stale)
        if g.kind == "pos":
            age_s = (self._t_us - g.t_us) / 1e6
            vel = g.vel if g.vel is not None else (0.0, 0.0, 0.0)
            acc = g.acc if g.acc is not None else (0.0, 0.0, 0.0)
            # a moving target: extrapolate between the client's updates
            tgt = [g.pos[i] + vel[i] * age_s + 0.5 * acc[i] * age_s * age_s for i in range(3)]
            tv = [vel[i] + acc[i] * age_s for i in range(3)]
            if stale:
                tv = [0.0, 0.0, 0.0]
            self.traj.step_xy(dt, h, p["WP_ACC"], target=(tgt[0], tgt[1]), target_vel=(tv[0], tv[1]))
            self.traj.step_z(dt, up, dn, p["WP_ACC_Z"], target=tgt[2], target_vel=tv[2])
            if stale and g.vel is not None:     # a moving target that stopped updating stops
                g.set_position(tuple(tgt), None, self._t_us)
            return self._pos_setpoint()
        # velocity, acceleration or hold: a commanded velocity, position integrated
        if g.kind == "acc" and not stale:
            g.vel = tuple(g.vel[i] + g.acc[i] * dt for i in range(3))
            vh = math.hypot(g.vel[0], g.vel[1])
            k = h / vh if vh > h else 1.0
            g.vel = (g.vel[0] * k, g.vel[1] * k, min(up, max(-dn, g.vel[2])))
        vel = g.vel if (g.kind in ("vel", "acc") and not stale) else (0.0, 0.0, 0.0)
        if stale and g.kind in ("vel", "acc"):
            self.message(4, "Guided: velocity target timed out, holding position")
            g.clear_to_hold()
        self.traj.step_xy(dt, h, p["WP_ACC"], vel_cmd=(vel[0], vel[1]))
        self.traj.step_z(dt, up, dn, p["WP_ACC_Z"], vel_cmd=vel[2])
        self.traj.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
        return self._pos_setpoint()

    def _guided_wants_air(self, est: Estimate) -> bool:
        """On the ground in GUIDED: take-off requested, or a target that climbs."""
        g = self.guided
        if self.takeoff_z is not None:
            return True
        if self._t_us - g.t_us > self.params["GUID_TIMEOUT"] * 1e6:
            return False
        if g.kind == "pos":
            return g.pos[2] > est.z_m + TAKEOFF_TRIGGER_M
        if g.kind in ("vel", "acc"):
            return g.vel[2] > 0.1 or (g.kind == "acc" and g.acc[2] > 0.1)
        if g.kind == "att":
            return g.thrust_n > self._hover_n()
        return False

    def _guided_yaw(self, dt: float, stale: bool) -> None:
        g = self.guided
        if g.psi is not None:
            self.yaw.step_to(g.psi, math.radians(self.params["NAV_YAW_RATE"]), dt)
        elif g.psi_rate is not None and not stale:
            self.yaw.step_rate(g.psi_rate, math.inf, dt)
        else:
            self.yaw.step_rate(0.0, math.inf, dt)

    def _guided_attitude(self, est: Estimate, dt: float) -> AttitudeSetpoint:
        g = self.guided
        if g.psi is not None:
            self.yaw.step_to(g.psi, math.radians(self.params["NAV_YAW_RATE"]), dt)
        else:
            self.yaw.step_rate(g.psi_rate or 0.0, math.inf, dt)
        self.traj.reset((est.x_m, est.y_m, est.z_m), (est.vx_m_s, est.vy_m_s, est.vz_m_s))
        return AttitudeSetpoint(g.att[0], g.att[1], self.yaw.psi, self.yaw.rate, g.thrust_n)
