"""What each flight mode asks of the cascade: the setpoint generators of the commander.

Paper frame (x north, y west, z up), SI; MAVLink-convention inputs (sticks, NED targets)
are converted through firmware_sim.frames before they get here.  Per mode:

- STABILIZE: sticks -> roll/pitch angles, yaw stick -> yaw rate, throttle -> U1
  (an AttitudeSetpoint: the attitude loop eq. 46-47 alone).
- ALT_HOLD: sticks -> roll/pitch (as the horizontal accelerations eq. 43 gives for those
  angles, fed forward through eq. 44 with a velocity-only x/y axis whose error is zero),
  throttle stick -> climb rate; the z position loop of eq. 45 holds the altitude.
- LOITER, POSHOLD: the full cascade; sticks move the position setpoint as a velocity
  (body-relative, speed and acceleration limited). POSHOLD is LOITER here (ArduCopter's
  POSHOLD differs only in stick feel).
- GUIDED (guided.py): MAVLink position / velocity / acceleration / yaw targets, take-off,
  reposition, attitude targets; large steps go through the trajectory generator.
- BRAKE: decelerate to a stop and hold there.
- LAND: hold x/y, descend at LAND_SPD_HIGH_MS then LAND_SPD_MS, touch down.
- RTL: climb to RTL_ALT_M, fly home or to the nearest rally point (rally.py: ArduPilot
  Copter's RALLY_LIMIT_KM / RALLY_INCL_HOME rule; at max(RTL altitude, rally altitude)),
  then LAND there.  Phases: "climb" (set where RTL is entered; its first update chooses
  the destination) -> "ascend" (climb in place) -> "return" -> "land".

The mixin reads and writes the Commander's state (commander.py).
"""
from __future__ import annotations

import math

from firmware_sim.frames import paper_euler_from_ned, paper_rates_from_frd
from firmware_sim.nav.mission import RALLY
from firmware_sim.nav.rally import Destination, choose_destination, points_from_items
from firmware_sim.types import NAN, AttitudeSetpoint, Estimate, PositionSetpoint

BRAKE_ACCEL_M_S2 = 5.0        # BRAKE's deceleration (ArduCopter: 7.5 m/s^2), within 35 deg tilt
LEASH_XY_M = 3.0              # velocity-driven setpoints stay this close to the vehicle
LEASH_Z_M = 1.5
TOUCHDOWN_CONFIRM_S = 0.25    # landed this long while flying ends the flight
CLIMB_OUT_TIMEOUT_S = 5.0     # after lift-off, a vehicle still on the ground counts as landed
TAKEOFF_TRIGGER_M = 0.5       # a GUIDED target this far above the vehicle takes off (PX4 style)


def stick_climb_rate(z: float, dead_zone: float, up_m_s: float, down_m_s: float) -> float:
    """Throttle stick 0..1 -> climb rate [m/s, up +]; mid stick +- dead zone holds."""
    half = 0.5 - dead_zone
    if z > 0.5 + dead_zone:
        return min(1.0, (z - 0.5 - dead_zone) / half) * up_m_s
    if z < 0.5 - dead_zone:
        return max(-1.0, (z - 0.5 + dead_zone) / half) * down_m_s
    return 0.0


def stick_thrust(z: float, hover_n: float, max_n: float) -> float:
    """STABILIZE throttle curve: 0 -> 0, mid stick -> hover thrust, full -> max thrust [N]."""
    z = min(1.0, max(0.0, z))
    if z <= 0.5:
        return 2.0 * z * hover_n
    return hover_n + (z - 0.5) * 2.0 * (max_n - hover_n)


def accel_for_tilt(phi: float, theta: float, psi: float, g: float) -> tuple[float, float]:
    """The horizontal acceleration [m/s^2; paper frame] that eq. 44 turns back into exactly
    (phi, theta) at heading psi when U1 carries the weight (eq. 43 with U1/m = g/(c th c ph))."""
    c_ph = math.cos(phi)
    k = g / (math.cos(theta) * c_ph)
    s_th, s_ph = math.sin(theta), math.sin(phi)
    c_ps, s_ps = math.cos(psi), math.sin(psi)
    return (k * (s_th * c_ph * c_ps + s_ph * s_ps), k * (s_th * c_ph * s_ps - s_ph * c_ps))


class FlightModes:
    """Mode logic of the Commander (mixin: uses its attributes)."""

    # --- shared pieces -------------------------------------------------------------
    def _sticks_now(self) -> tuple[float, float, float, float]:
        """(x, y, z, r) of the last manual input, or centred (throttle mid) when stale."""
        s = self._sticks
        if s is None or self._t_us - s[4] > self.params["MAN_TIMEOUT"] * 1e6:
            return (0.0, 0.0, 0.5, 0.0)
        return s[:4]

    def _sticks_fresh(self) -> bool:
        s = self._sticks
        return s is not None and self._t_us - s[4] <= self.params["MAN_TIMEOUT"] * 1e6

    def _pilot_yaw(self, r: float, dt: float) -> None:
        rate_ned = r * math.radians(self.params["PILOT_Y_RATE"])
        # yaw about FRD z (down) -> psi rate about the paper's z (up)
        self.yaw.step_rate(paper_rates_from_frd(0.0, 0.0, rate_ned)[2], math.inf, dt)

    def _pilot_climb(self, z: float) -> float:
        p = self.params
        return stick_climb_rate(z, p["THR_DZ_FRAC"], p["PILOT_SPD_UP"], p["PILOT_SPD_DN"])

    def _wp_speeds(self) -> tuple[float, float, float]:
        """(horizontal, up, down) navigation speeds, DO_CHANGE_SPEED overrides applied."""
        p = self.params
        h = self._speed_h if self._speed_h is not None else p["WP_SPD"]
        up = self._speed_v if self._speed_v is not None else p["WP_SPD_UP"]
        dn = self._speed_v if self._speed_v is not None else p["WP_SPD_DN"]
        return h, up, dn

    def _pos_setpoint(self, acc_ff: tuple[float, float, float] | None = None) -> PositionSetpoint:
        t = self.traj
        a = t.acc if acc_ff is None else acc_ff
        return PositionSetpoint(t.pos[0], t.pos[1], t.pos[2], t.vel[0], t.vel[1], t.vel[2],
                                a[0], a[1], a[2], self.yaw.psi, self.yaw.rate)

    def _ground_idle(self, est: Estimate) -> AttitudeSetpoint:
        """Armed on the ground: motors at MOT_SPIN_ARM, no attitude error to fight the ground."""
        self.yaw.reset(est.psi_rad)
        thrust = self.params["MOT_SPIN_ARM"] * self._hover_n()
        return AttitudeSetpoint(est.phi_rad, est.theta_rad, est.psi_rad, 0.0, thrust)

    def _liftoff(self, est: Estimate) -> None:
        self.flying = True
        self._liftoff_us = self._t_us
        self._left_ground = False
        self.traj.reset((est.x_m, est.y_m, est.z_m))
        self.yaw.reset(est.psi_rad)
        self._reset_cascade()

    def _hold_here(self, est: Estimate) -> None:
        self.traj.reset((est.x_m, est.y_m, est.z_m), (est.vx_m_s, est.vy_m_s, est.vz_m_s))
        self.yaw.reset(est.psi_rad)

    def _check_touchdown(self) -> bool:
        """While flying: True (and flying cleared) once the vehicle has settled on the ground."""
        t = self._t_us
        if not self.land_detector.landed:
            self._left_ground = True
            self._landed_since_us = None
            return False
        if not self._left_ground and t - self._liftoff_us < CLIMB_OUT_TIMEOUT_S * 1e6:
            return False                       # still climbing out
        if self._landed_since_us is None:
            self._landed_since_us = t
        if t - self._landed_since_us < TOUCHDOWN_CONFIRM_S * 1e6:
            return False
        self.flying = False
        self.takeoff_z = None
        self._touchdown_us = t
        self._reset_cascade()
        return True

    # --- STABILIZE ------------------------------------------------------------------
    def _run_stabilize(self, est: Estimate, dt: float) -> AttitudeSetpoint:
        x, y, z, r = self._sticks_now() if self._sticks_fresh() else (0.0, 0.0, 0.0, 0.0)
        phi, theta = self._stick_angles(x, y)
        if self.land_detector.landed:
            self.yaw.reset(est.psi_rad)        # no heading wind-up on the ground
        else:
            self._pilot_yaw(r, dt)
        self.flying = not self.land_detector.landed
        thrust = max(self.params["MOT_SPIN_ARM"] * self._hover_n(),
                     stick_thrust(z, self._hover_n(), self._max_n()))
        return AttitudeSetpoint(phi, theta, self.yaw.psi, self.yaw.rate, thrust)

    def _stick_angles(self, x: float, y: float) -> tuple[float, float]:
        tilt = math.radians(self.params["PILOT_TILT_DEG"])
        # stick forward = nose down (negative NED pitch); stick right = roll right
        phi, theta, _ = paper_euler_from_ned(y * tilt, -x * tilt, 0.0)
        return phi, theta

    def _pilot_lift_or_idle(self, est: Estimate, z: float, r: float, dt: float):
        """ALT_HOLD's and LOITER's shared start: (climb rate from the throttle stick,
        None), or (climb, ground-idle setpoint) while landed and not climbing or just
        touched down; taking off when the stick climbs; the yaw stick turns the heading."""
        climb = self._pilot_climb(z)
        if not self.flying:
            if climb <= 0.0:
                return climb, self._ground_idle(est)
            self._liftoff(est)
        elif self._check_touchdown():
            return climb, self._ground_idle(est)
        self._pilot_yaw(r, dt)
        return climb, None

    # --- ALT_HOLD -------------------------------------------------------------------
    def _run_alt_hold(self, est: Estimate, dt: float):
        x, y, z, r = self._sticks_now()
        p = self.params
        climb, idle = self._pilot_lift_or_idle(est, z, r, dt)
        if idle is not None:
            return idle
        self.traj.step_z(dt, p["PILOT_SPD_UP"], p["PILOT_SPD_DN"], p["PILOT_ACC_Z"], vel_cmd=climb)
        self.traj.leash((est.x_m, est.y_m, est.z_m), math.inf, LEASH_Z_M)
        phi, theta = self._stick_angles(x, y)
        ax, ay = accel_for_tilt(phi, theta, est.psi_rad, self._g())
        t = self.traj
        # x/y: velocity-only axes with zero velocity error, so the D and (held, reset on
        # entry) I terms vanish and the stick's acceleration is what eq. 44 tilts for.
        return PositionSetpoint(NAN, NAN, t.pos[2], est.vx_m_s, est.vy_m_s, t.vel[2],
                                ax, ay, t.acc[2], self.yaw.psi, self.yaw.rate)

    # --- LOITER / POSHOLD -----------------------------------------------------------
    def _run_loiter(self, est: Estimate, dt: float):
        x, y, z, r = self._sticks_now()
        p = self.params
        climb, idle = self._pilot_lift_or_idle(est, z, r, dt)
        if idle is not None:
            return idle
        speed = p["LOIT_SPEED_MS"]
        fwd, left, _ = paper_rates_from_frd(x * speed, y * speed, 0.0)   # FRD -> body FLU
        c, s = math.cos(est.psi_rad), math.sin(est.psi_rad)
        vel = (fwd * c - left * s, fwd * s + left * c)
        self.traj.step_xy(dt, speed, p["LOIT_ACC_MAX_M"], vel_cmd=vel)
        self.traj.step_z(dt, p["PILOT_SPD_UP"], p["PILOT_SPD_DN"], p["PILOT_ACC_Z"], vel_cmd=climb)
        self.traj.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
        return self._pos_setpoint()

    # --- BRAKE ----------------------------------------------------------------------
    def _run_brake(self, est: Estimate, dt: float):
        if not self.flying:
            return self._ground_idle(est)
        if self._check_touchdown():
            return self._ground_idle(est)
        _, up, dn = self._wp_speeds()
        self.traj.step_xy(dt, max(self._wp_speeds()[0], math.hypot(*self.traj.vel[:2])),
                          BRAKE_ACCEL_M_S2, vel_cmd=(0.0, 0.0))
        self.traj.step_z(dt, max(up, self.traj.vel[2]), max(dn, -self.traj.vel[2]),
                         self.params["WP_ACC_Z"], vel_cmd=0.0)
        self.traj.leash((est.x_m, est.y_m, est.z_m), LEASH_XY_M, LEASH_Z_M)
        self.yaw.step_rate(0.0, math.inf, dt)
        return self._pos_setpoint()

    # --- LAND (and the end of RTL) ----------------------------------------------------
    def _run_land(self, est: Estimate, dt: float):
        if not self.flying:
            return self._ground_idle(est)
        if self._check_touchdown():
            self.message(6, "Land complete")
            return self._ground_idle(est)
        p = self.params
        h, _, dn = self._wp_speeds()
        height = est.z_m - self.home_pos[2]
        if height > p["LAND_ALT_LOW_M"]:
            rate = p["LAND_SPD_HIGH_MS"] or dn
        else:
            rate = p["LAND_SPD_MS"]
        self.traj.step_xy(dt, h, p["WP_ACC"], target=self.land_xy)
        self.traj.step_z(dt, p["WP_SPD_UP"], max(rate, dn), p["WP_ACC_Z"], vel_cmd=-rate)
        self.traj.leash((est.x_m, est.y_m, est.z_m), math.inf, LEASH_Z_M)
        self.yaw.step_rate(0.0, math.inf, dt)
        return self._pos_setpoint()

    # --- RTL ------------------------------------------------------------------------
    def _rtl_choose(self, est: Estimate) -> Destination:
        """The first update of an RTL (phase "climb", as RTL is entered, from RTL mode or a
        mission's NAV_RETURN_TO_LAUNCH): home or the nearest rally point (rally.py), from
        here; the return altitude becomes max(the entry's, the rally point's)."""
        p = self.params
        allowed = None
        if self._fence_enabled():          # AP_Rally::is_valid: inside an enabled fence
            fence = self.fence()
            allowed = lambda pos: fence.breach(pos)[0] == 0
        points = points_from_items(self.mission.items[RALLY], self.origin, self.home[2], allowed)
        dest = choose_destination((est.x_m, est.y_m), self.home_pos[:2], points,
                                  p["RALLY_LIMIT_KM"], p["RALLY_INCL_HOME"] >= 1)
        self.rtl_dest = dest
        self.land_xy = (dest.x, dest.y)
        if dest.point is not None:
            self.rtl_z = max(self.rtl_z, dest.point.z)
        self.rtl_phase = "ascend"
        return dest

    def _run_rtl(self, est: Estimate, dt: float):
        if self.rtl_phase == "land" or not self.flying:
            self.rtl_phase = "land"
            return self._run_land(est, dt)
        p = self.params
        h, up, dn = self._wp_speeds()
        if p["RTL_SPEED_MS"] > 0.0 and self._speed_h is None:
            h = p["RTL_SPEED_MS"]
        radius = p["WP_RADIUS_M"]
        if self.rtl_phase == "climb":
            self._rtl_choose(est)
        dest = self.rtl_dest
        if self.rtl_phase == "ascend":
            self.traj.step_xy(dt, h, p["WP_ACC"], target=self.rtl_xy)
            self.traj.step_z(dt, up, dn, p["WP_ACC_Z"], target=self.rtl_z)
            if abs(est.z_m - self.rtl_z) < radius and abs(self.traj.pos[2] - self.rtl_z) < 0.05:
                self.rtl_phase = "return"
        if self.rtl_phase == "return":
            self.traj.step_xy(dt, h, p["WP_ACC"], target=(dest.x, dest.y))
            self.traj.step_z(dt, up, dn, p["WP_ACC_Z"], target=self.rtl_z)
            d_vehicle = math.hypot(est.x_m - dest.x, est.y_m - dest.y)
            d_sp = math.hypot(self.traj.pos[0] - dest.x, self.traj.pos[1] - dest.y)
            if d_vehicle < radius and d_sp < 0.05:
                self.rtl_phase = "land"
                self.land_xy = (dest.x, dest.y)
                self.message(6, f"RTL: {dest.name} reached, landing")
        self.yaw.step_rate(0.0, math.inf, dt)
        return self._pos_setpoint()
