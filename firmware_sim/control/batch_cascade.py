"""The cascade in array form: N vehicles at once, one numpy array element per vehicle.

This mirrors, operation for operation, the scalar code the real-time loop runs:
  - PIDArrays.update         <- pid.PID.update            (eq. 42 with the PID's extras)
  - thrust_and_tilt          <- position_control.thrust_and_tilt   (eq. 44, erratum 6)
  - euler_rates              <- attitude_control.euler_rates       (eq. 35)
  - mix                      <- mixer.mix                 (eq. 41 + saturation strategy)
  - BatchCascade             <- cascade.Cascade           (eq. 45 -> 44, eq. 46 -> 47 -> 41)
Every branch of the scalar code is an `np.where` here, evaluated in the same order with
the same floating-point operations, so a batch vehicle follows the scalar vehicle to
rounding (tests/test_batch_cascade.py binds each pair with hypothesis; the whole
trajectory is bound by tests/test_batch.py).  The scalar code stays branchy CPython
because, for one vehicle, numpy's per-call cost would dominate (ARCHITECTURE.md).

Limits of the array form (checked, ValueError otherwise): every vehicle tracks a finite
position and a finite heading (the step experiments and Monte Carlo runs this serves);
the velocity-only axis and the yaw-rate mode of the scalar loop are not mirrored.
Parameters may differ per vehicle (gains, limits, the airframe the firmware believes);
the loop rates are common to the batch.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.control.cascade import MIN_VERTICAL_ACCEL_FRACTION
from firmware_sim.control.gains import AXES

TWO_PI = 2.0 * math.pi
_TWO_PI_LITERAL = 6.283185307179586     # the constant pid.py writes out


def wrap_pi(angle_rad):
    """frames.wrap_pi on arrays: [-pi, pi) (numpy's % is Python's floor modulo)."""
    return (angle_rad + math.pi) % TWO_PI - math.pi


def _map(fn, *arrays):
    """fn (a `math` function) element by element.  numpy's SIMD arcsin and hypot differ
    from libm's in the last bit for some arguments; the position loop runs at 50 Hz, so
    calling the scalar loop's own functions costs little and keeps the twins identical."""
    n = max(np.size(a) for a in arrays)
    lists = [np.broadcast_to(a, (n,)).tolist() for a in arrays]
    return np.fromiter(map(fn, *lists), dtype=float, count=n)


class PIDArrays:
    """pid.PID for N vehicles: every gain and limit an array (or a scalar for all)."""

    def __init__(self, n: int, kp, ki, kd, *, i_limit=math.inf, out_limit=math.inf,
                 d_cutoff_hz=0.0, i_zone=math.inf):
        self.n = n
        self.kp, self.ki, self.kd = kp, ki, kd
        self.i_limit, self.out_limit, self.i_zone = i_limit, out_limit, i_zone
        self._out_limited = bool(np.isfinite(out_limit).any())
        self.set_cutoff(d_cutoff_hz)
        self.integral = np.zeros(n)
        self._rate_filtered = np.zeros(n)
        self._has_rate = False           # the batch starts and resets together

    def set_cutoff(self, d_cutoff_hz) -> None:
        fc = np.broadcast_to(np.asarray(d_cutoff_hz, dtype=float), (self.n,))
        self._filtered = fc > 0.0
        self._any_filtered = bool(self._filtered.any())
        rc = np.full(self.n, math.inf)
        # the same operation as pid.py: rc = 1 / (2 pi fc)
        with np.errstate(over="ignore"):
            np.divide(1.0, _TWO_PI_LITERAL * fc, out=rc, where=self._filtered)
        self._rc = rc

    def reset(self) -> None:
        self.integral = np.zeros(self.n)
        self._rate_filtered = np.zeros(self.n)
        self._has_rate = False

    def update(self, error, measured_rate, dt_s: float, reference_rate=0.0, saturation=0):
        """pid.PID.update for every vehicle; saturation is an int array (+1, -1, 0)."""
        if self._any_filtered and self._has_rate:
            rf = self._rate_filtered
            filt = rf + (dt_s / (self._rc + dt_s)) * (measured_rate - rf)
            rate = np.where(self._filtered, filt, measured_rate)
        else:
            rate = measured_rate
            self._has_rate = True
        self._rate_filtered = rate
        p_d = self.kp * error + self.kd * (reference_rate - rate)
        ki = self.ki
        integral = self.integral
        step = ki * error * dt_s
        zone = self.i_zone
        active = (ki != 0.0) & (-zone <= error) & (error <= zone)
        grown = integral + step
        up = active & (step > 0.0) & (saturation <= 0)
        down = active & (step < 0.0) & (saturation >= 0)
        limited = self._out_limited
        if limited:
            trial = p_d + integral + step
            up &= trial <= self.out_limit
            down &= trial >= -self.out_limit
        integral = np.where(up, np.minimum(self.i_limit, grown),
                            np.where(down, np.maximum(-self.i_limit, grown), integral))
        self.integral = integral
        out = p_d + integral
        if not limited:          # +-inf limits: the clamp and the test above are no-ops
            return out
        lim = self.out_limit
        return np.where(out > lim, lim, np.where(out < -lim, -lim, out))


def thrust_and_tilt(ax, ay, az, psi, mass_kg, g, max_thrust_n, tan_tilt_max, min_az_m_s2):
    """position_control.thrust_and_tilt for arrays (tan of the tilt limit passed in).

    Returns (U1 [N], phi, theta [rad], sx, sy, sz saturation flags as int arrays)."""
    fz = az + g
    fz_max = max_thrust_n / mass_kg
    hi, lo = fz > fz_max, fz < min_az_m_s2
    sz = np.where(hi, 1, np.where(lo, -1, 0))
    fz = np.where(hi, fz_max, np.where(lo, min_az_m_s2, fz))
    h = _map(math.hypot, ax, ay)
    h_max = fz * tan_tilt_max
    room = np.sqrt(np.maximum(0.0, fz_max * fz_max - fz * fz))
    h_max = np.where(room < h_max, room, h_max)
    over = h > h_max
    k = np.where(over, h_max / np.where(over, h, 1.0), 1.0)
    ax = np.where(over, ax * k, ax)
    ay = np.where(over, ay * k, ay)
    sx = np.where(over, np.where(ax > 0, 1, -1), 0)
    sy = np.where(over, np.where(ay > 0, 1, -1), 0)
    u1 = mass_kg * np.sqrt(ax * ax + ay * ay + fz * fz)       # eq. 44, erratum 6
    s_ps, c_ps = np.sin(psi), np.cos(psi)
    phi = _map(math.asin, np.clip(mass_kg * (s_ps * ax - c_ps * ay) / u1, -1.0, 1.0))
    theta = _map(math.asin, np.clip(mass_kg * (c_ps * ax + s_ps * ay) / (u1 * np.cos(phi)),
                                    -1.0, 1.0))
    return u1, phi, theta, sx, sy, sz


def euler_rates(phi, theta, wx, wy, wz):
    """attitude_control.euler_rates (eq. 35) for arrays."""
    s_ph, c_ph = np.sin(phi), np.cos(phi)
    c_th = np.cos(theta)
    c_th = np.where(np.abs(c_th) < 1e-6, np.where(c_th >= 0.0, 1e-6, -1e-6), c_th)
    t_th = np.sin(theta) / c_th
    k = wz * c_ph + wy * s_ph
    return wx + k * t_th, wy * c_ph - wz * s_ph, k / c_th


def mix(u1, u2, u3, u4, b, l, d, w_sq_max):
    """mixer.mix for arrays: eq. 41 with the saturation strategy (roll/pitch kept first,
    then yaw, the collective last).  Returns ((w1..w4 squared), (s1..s4 flags))."""
    c = u1 / (4.0 * b)
    lb2 = 2.0 * l * b
    roll = u2 / lb2
    pitch = u3 / lb2
    yaw = u4 / (4.0 * d)
    a, r = np.abs(pitch), np.abs(roll)
    zero = np.zeros(np.shape(c), dtype=int)
    # 1. roll/pitch spread  (each `if x.any()` only skips work that would change nothing)
    spread = 2.0 * np.where(a > r, a, r)
    over = spread > w_sq_max * (1.0 + 1e-9)
    s2 = s3 = zero
    if over.any():
        s2 = np.where(over & (spread == 2.0 * r), np.where(roll > 0.0, 1, -1), 0)
        s3 = np.where(over & (spread == 2.0 * a), np.where(pitch > 0.0, 1, -1), 0)
        k = w_sq_max / np.where(over, spread, 1.0)
        roll = np.where(over, roll * k, roll)
        pitch = np.where(over, pitch * k, pitch)
        a = np.where(over, a * k, a)
        r = np.where(over, r * k, r)
    # 2. yaw gets the range left
    yaw_room = 0.5 * (w_sq_max - a - r)
    yaw_room = np.where(yaw_room < 0.0, 0.0, yaw_room)
    up, down = yaw > yaw_room, yaw < -yaw_room
    s4 = zero
    if up.any() or down.any():
        s4 = np.where(up, np.where(yaw > yaw_room * (1.0 + 1e-9) + 1e-9 * w_sq_max, 1, 0),
                      np.where(down, np.where(yaw < -yaw_room * (1.0 + 1e-9) - 1e-9 * w_sq_max,
                                              -1, 0), 0))
        yaw = np.where(up, yaw_room, np.where(down, -yaw_room, yaw))
    p1, p2, p3, p4 = -pitch - yaw, -roll + yaw, pitch - yaw, roll + yaw
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    # 3. the collective shifts to fit
    tol = 1e-9 * w_sq_max
    top = w_sq_max - hi
    c_hi = c > top
    s1 = zero
    if c_hi.any():
        s1 = np.where(c_hi, np.where(c > top + tol, 1, 0), 0)
        c = np.where(c_hi, top, c)
    c_lo = c < -lo
    if c_lo.any():
        s1 = np.where(c_lo, np.where(c < -lo - tol, -1, 0), s1)
        c = np.where(c_lo, -lo, c)
    w = tuple(np.minimum(w_sq_max, np.maximum(0.0, c + p)) for p in (p1, p2, p3, p4))
    return w, (s1, s2, s3, s4)


def _column(params: Mapping[str, object], name: str, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(params[name], dtype=float), (n,)).copy()


class BatchCascade:
    """cascade.Cascade for N vehicles.  `params` maps every cascade parameter name to a
    scalar (all vehicles) or an array of N values (one per vehicle)."""

    def __init__(self, params: Mapping[str, object], n: int):
        self.n = n
        z = lambda: PIDArrays(n, 0.0, 0.0, 0.0)   # noqa: E731
        self.pids = {axis: z() for axis in AXES}
        self.configure(params)
        self.reset()

    def configure(self, params: Mapping[str, object]) -> None:
        """cascade.Cascade.configure, parameter for parameter."""
        n = self.n
        col = lambda name: _column(params, name, n)   # noqa: E731
        for axis, pid in self.pids.items():
            pre = f"{'PSC' if axis in ('X', 'Y', 'Z') else 'ATC'}_{axis}_"
            pid.kp, pid.ki, pid.kd = col(pre + "P"), col(pre + "I"), col(pre + "D")
        for axis in ("X", "Y"):
            self.pids[axis].i_limit = col("PSC_XY_IMAX")
            self.pids[axis].set_cutoff(col("PSC_D_FLT_HZ"))
        for axis in ("X", "Y", "Z"):
            self.pids[axis].i_zone = col("PSC_I_ZONE")
        self.pids["Z"].i_limit = col("PSC_Z_IMAX")
        self.pids["Z"].set_cutoff(col("PSC_D_FLT_HZ"))
        for axis in ("RLL", "PIT", "YAW"):
            self.pids[axis].i_limit = col("ATC_IMAX")
            self.pids[axis].set_cutoff(col("ATC_D_FLT_HZ"))
            self.pids[axis].i_zone = col("ATC_I_ZONE")
        mass = col("FRAME_MASS")
        unity = col("CTRL_MIX_UNITY") != 0
        one = np.ones(n)
        self.mix_b = np.where(unity, one, col("FRAME_B"))   # eq. 49 when unity
        self.mix_l = np.where(unity, one, col("FRAME_L"))
        self.mix_d = np.where(unity, one, col("FRAME_D"))
        tw = col("MOT_TW_RATIO")
        self.w_sq_max = tw * mass * GRAVITY_M_S2 / (4.0 * col("FRAME_B"))
        self.max_thrust_n = 4.0 * self.mix_b * self.w_sq_max
        self.mass_kg = mass
        # math.tan(math.radians(x)) per distinct value, exactly as the scalar loop has it
        self.tan_tilt_max = np.array([math.tan(math.radians(v)) for v in col("ANGLE_MAX_DEG")])
        self.min_az_m_s2 = MIN_VERTICAL_ACCEL_FRACTION * GRAVITY_M_S2
        self.ixx, self.iyy, self.izz = col("FRAME_IXX"), col("FRAME_IYY"), col("FRAME_IZZ")

    def reset(self) -> None:
        for pid in self.pids.values():
            pid.reset()
        zero = np.zeros(self.n, dtype=int)
        self.saturation = (zero, zero, zero, zero)       # the mixer's flags (s1..s4)
        self._sat_xyz = (zero, zero, zero)               # thrust_and_tilt's flags
        self.attitude_sp = None                          # (phi, theta, psi, psi_rate, U1)
        self.last_inputs = None

    def position_step(self, state, sp, dt_s: float) -> None:
        """eq. 45 per axis then eq. 44.  state: the 12 state rows (paper frame);
        sp = (x, y, z, psi[, vx, vy, vz, ax, ay, az, psi_rate]) arrays or scalars."""
        x, y, z, vx, vy, vz, _, _, psi = state[:9]
        sp_x, sp_y, sp_z, sp_psi = sp[:4]
        vx_sp, vy_sp, vz_sp, ax_ff, ay_ff, az_ff, psi_rate = (tuple(sp[4:]) + (0.0,) * 7)[:7]
        sx, sy, sz = self._sat_xyz
        s1 = self.saturation[0]
        sz = np.where(s1 != 0, s1, sz)
        p = self.pids
        ax = p["X"].update(sp_x - x, vx, dt_s, vx_sp, sx) + ax_ff
        ay = p["Y"].update(sp_y - y, vy, dt_s, vy_sp, sy) + ay_ff
        az = p["Z"].update(sp_z - z, vz, dt_s, vz_sp, sz) + az_ff
        u1, phi, theta, sx, sy, sz = thrust_and_tilt(
            ax, ay, az, psi, self.mass_kg, GRAVITY_M_S2, self.max_thrust_n,
            self.tan_tilt_max, self.min_az_m_s2)
        self._sat_xyz = (sx, sy, sz)
        self.attitude_sp = (phi, theta, sp_psi, psi_rate, u1)

    def attitude_step(self, state, dt_s: float):
        """eq. 46, eq. 47, then eq. 41: returns the motor command (w1..w4 squared)."""
        ph, th, ps, wx, wy, wz = state[6:12]
        sp_phi, sp_theta, sp_psi, psi_rate, thrust = self.attitude_sp
        _, s2, s3, s4 = self.saturation
        dphi, dtheta, dpsi = euler_rates(ph, th, wx, wy, wz)
        p = self.pids
        u_phi = p["RLL"].update(sp_phi - ph, dphi, dt_s, 0.0, s2)
        u_theta = p["PIT"].update(sp_theta - th, dtheta, dt_s, 0.0, s3)
        u_psi = p["YAW"].update(wrap_pi(sp_psi - ps), dpsi, dt_s, psi_rate, s4)
        u = (thrust, self.ixx * u_phi, self.iyy * u_theta, self.izz * u_psi)   # eq. 47
        self.last_inputs = u
        cmd, self.saturation = mix(*u, self.mix_b, self.mix_l, self.mix_d, self.w_sq_max)
        return cmd
