"""The outer loop: position PID per axis (eq. 45) -> desired accelerations -> U1 and the
roll/pitch setpoints (eq. 44).  Paper frame (x north, y west, z up), SI.

Departures from the printed equations (see ../shared/seed/NOTES.md):
- eq. 44 as corrected by erratum 6 (m outside the root, m inside the phi arcsin);
- theta is computed from c(psi) x'' + s(psi) y'' = (U1/m) s(theta) c(phi), which follows
  from eq. 43 just as the printed form does, but has no 1/cos(psi): the printed form is
  singular at psi = +-90 deg;
- the arcsin arguments are clamped, the tilt is limited by scaling the horizontal demand,
  and the vertical demand has priority over the horizontal one when thrust runs out;
- the x'' term of eq. 45 is the reference-acceleration feed-forward (erratum 8).
"""
from __future__ import annotations

import math

from firmware_sim.control.pid import PID
from firmware_sim.types import AttitudeSetpoint, Estimate, PositionSetpoint, Saturation

_isfinite = math.isfinite


def thrust_and_tilt(ax: float, ay: float, az: float, psi: float, mass_kg: float, g: float,
                    max_thrust_n: float, tilt_max_rad: float, min_az_m_s2: float
                    ) -> tuple[float, float, float, int, int, int]:
    """eq. 44: desired accelerations [m/s^2; paper frame] -> (U1 [N], phi, theta [rad],
    and the saturation flags of the x, y and z demands)."""
    sx = sy = sz = 0
    fz = az + g                      # specific force needed along z
    fz_max = max_thrust_n / mass_kg
    if fz > fz_max:
        fz, sz = fz_max, 1
    elif fz < min_az_m_s2:
        fz, sz = min_az_m_s2, -1
    h = math.hypot(ax, ay)
    h_max = fz * math.tan(tilt_max_rad)
    room = math.sqrt(max(0.0, fz_max * fz_max - fz * fz))   # thrust left for tilting
    if room < h_max:
        h_max = room
    if h > h_max:
        k = h_max / h
        ax, ay = ax * k, ay * k
        sx = 1 if ax > 0 else -1
        sy = 1 if ay > 0 else -1
    u1 = mass_kg * math.sqrt(ax * ax + ay * ay + fz * fz)     # eq. 44, erratum 6
    s_ps, c_ps = math.sin(psi), math.cos(psi)
    arg = mass_kg * (s_ps * ax - c_ps * ay) / u1
    phi = math.asin(1.0 if arg > 1.0 else (-1.0 if arg < -1.0 else arg))
    arg = mass_kg * (c_ps * ax + s_ps * ay) / (u1 * math.cos(phi))
    theta = math.asin(1.0 if arg > 1.0 else (-1.0 if arg < -1.0 else arg))
    return u1, phi, theta, sx, sy, sz


class PositionController:
    """eq. 45 per axis, then eq. 44. Gains in SI: [1/s^2], [1/s^3], [1/s]."""

    def __init__(self, x: PID, y: PID, z: PID, *, mass_kg: float, g: float, max_thrust_n: float,
                 tilt_max_rad: float, min_az_m_s2: float):
        self.x, self.y, self.z = x, y, z
        self.mass_kg, self.g, self.max_thrust_n = mass_kg, g, max_thrust_n
        self.tilt_max_rad, self.min_az_m_s2 = tilt_max_rad, min_az_m_s2
        self._sat_xyz = (0, 0, 0)

    def reset(self) -> None:
        self.x.reset(); self.y.reset(); self.z.reset()
        self._sat_xyz = (0, 0, 0)

    @staticmethod
    def _axis(pid: PID, pos_sp: float, pos: float, vel_sp: float, vel: float, acc_ff: float,
              dt_s: float, sat: int) -> float:
        if _isfinite(pos_sp):   # eq. 45: position PID with the velocity as reference rate
            return pid.update(pos_sp - pos, vel, dt_s, vel_sp, sat) + acc_ff
        # Velocity-only axis: the D gain acts on the velocity error; the integrator is held.
        return pid.kd * (vel_sp - vel) + pid.integral + acc_ff

    def update(self, est: Estimate, sp: PositionSetpoint, dt_s: float,
               mixer_sat: Saturation | None = None) -> AttitudeSetpoint:
        sx, sy, sz = self._sat_xyz
        if mixer_sat is not None and mixer_sat.u1 != 0:
            sz = mixer_sat.u1
        ax = self._axis(self.x, sp.x_m, est.x_m, sp.vx_m_s, est.vx_m_s, sp.ax_m_s2, dt_s, sx)
        ay = self._axis(self.y, sp.y_m, est.y_m, sp.vy_m_s, est.vy_m_s, sp.ay_m_s2, dt_s, sy)
        az = self._axis(self.z, sp.z_m, est.z_m, sp.vz_m_s, est.vz_m_s, sp.az_m_s2, dt_s, sz)
        u1, phi, theta, sx, sy, sz = thrust_and_tilt(
            ax, ay, az, est.psi_rad, self.mass_kg, self.g, self.max_thrust_n,
            self.tilt_max_rad, self.min_az_m_s2)
        self._sat_xyz = (sx, sy, sz)
        return AttitudeSetpoint(phi, theta, sp.psi_rad, sp.psi_rate_rad_s, u1)
