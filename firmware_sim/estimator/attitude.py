"""Attitude from gyro, accelerometer and magnetometer: the complementary filter of PX4's
attitude_estimator_q (src/modules/attitude_estimator_q/attitude_estimator_q_main.cpp), in
the paper frame (body forward-left-up, ground north-west-up) with the quaternion of
C_b^g (eq. 7).

Per IMU reading (dt):
    corr  = w_acc (f_n x k) + w_mag R^T (0, 0, -e_psi)      (f_n x k: or the GPS's tilt term)
    bias -= w_bias corr dt                      (gyro bias, clamped to 0.05 rad/s as PX4)
    q    += 0.5 q (x) (gyro - bias + corr) dt,  then normalised
where k = R^T e_z is the estimated "up" in the body, f_n the measured specific force,
normalised, used only while its norm is within 10 % of g (PX4 with ATT_ACC_COMP = 0), and
e_psi the heading error of the horizontal field, R m against -declination.  With a GPS the
tilt term is the estimator's instead (estimator.py _track_tilt, ArduPilot DCM's): the
accelerometer alone pulls a multirotor's attitude towards level in accelerated flight.
PX4's ATT_ACC_COMP (the GPS velocity's derivative taken off f) was tried first: 100 ms late
and noisy, it made the tilt error worse than none.  The start (align) takes roll and pitch from the accelerometer and yaw from the
tilt-compensated magnetometer (PX4's init_attq).
"""
from __future__ import annotations

import math

from firmware_sim.airframe import GRAVITY_M_S2

BIAS_MAX_RAD_S = 0.05
_ACC_GATE = 0.1 * GRAVITY_M_S2


def rotation(q) -> tuple:
    """C_b^g of a unit quaternion (w, x, y, z), row-major 3x3 as 9 floats."""
    w, x, y, z = q
    return (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


def euler(q) -> tuple[float, float, float]:
    """(phi, theta, psi) of the Z-Y-X sequence [rad; paper frame]."""
    w, x, y, z = q
    phi = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    s = 2 * (w * y - z * x)
    theta = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
    psi = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return phi, theta, psi


def euler_of_rotation(R) -> tuple[float, float, float]:
    """euler(q) from rotation(q): the same expressions (R[7] = 2 (y z + w x), R[8] =
    1 - 2 (x^2 + y^2), -R[6] = 2 (w y - x z), R[3], R[0]), so the same floats, without
    recomputing the products (the 400 Hz path)."""
    s = -R[6]
    return (math.atan2(R[7], R[8]), math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)),
            math.atan2(R[3], R[0]))


def from_euler(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def heading_from_mag(phi: float, theta: float, mx: float, my: float, mz: float, dec_rad: float) -> float:
    """psi from a body field reading at a known roll and pitch: the field levelled
    (Ry(theta) Rx(phi) m) points at psi_field - psi, and psi_field = -declination in the
    north-west-up frame."""
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    wy = cf * my - sf * mz
    wz = sf * my + cf * mz
    lx = ct * mx + st * wz
    return wrap_pi(-dec_rad - math.atan2(wy, lx))


class AttitudeFilter:
    def __init__(self) -> None:
        self.q = (1.0, 0.0, 0.0, 0.0)
        self.bias = [0.0, 0.0, 0.0]
        self.aligned = False
        self.R = rotation(self.q)
        self.mag_ratio = 0.0          # heading innovation / its 5-sigma gate (EKF-style)
        self.rates = (0.0, 0.0, 0.0)

    def align(self, ax: float, ay: float, az: float, mag, dec_rad: float) -> None:
        phi = math.atan2(ay, az)
        theta = math.atan2(-ax, math.hypot(ay, az))
        psi = heading_from_mag(phi, theta, mag[0], mag[1], mag[2], dec_rad) if mag is not None else 0.0
        self.q = from_euler(phi, theta, psi)
        self.R = rotation(self.q)
        self.aligned = True

    def update(self, gyro_x: float, gyro_y: float, gyro_z: float, fx: float, fy: float, fz: float,
               mag, tilt_ground, dt: float, w_acc: float, w_mag: float, w_bias: float,
               dec_rad: float) -> None:
        """One IMU reading (body rates [rad/s], specific force [m/s^2]; FLU, as floats: the
        400 Hz path); mag: a new (x, y, z) body field or None; tilt_ground: the GPS
        tilt correction [rad/s; ground frame] (estimator.py) or None: then the
        accelerometer's own, while its norm is within 10 % of g."""
        R = self.R
        cx = cy = cz = 0.0
        if tilt_ground is not None:
            tx, ty, tz = tilt_ground              # R^T t: into the body
            cx = R[0] * tx + R[3] * ty + R[6] * tz
            cy = R[1] * tx + R[4] * ty + R[7] * tz
            cz = R[2] * tx + R[5] * ty + R[8] * tz
        else:
            norm = math.sqrt(fx * fx + fy * fy + fz * fz)
            if abs(norm - GRAVITY_M_S2) < _ACC_GATE:
                kx, ky, kz = R[6], R[7], R[8]          # R^T e_z: "up" in the body
                fx, fy, fz = fx / norm, fy / norm, fz / norm
                cx = w_acc * (fy * kz - fz * ky)
                cy = w_acc * (fz * kx - fx * kz)
                cz = w_acc * (fx * ky - fy * kx)
        if mag is not None:
            mx, my, mz = mag
            ex = R[0] * mx + R[1] * my + R[2] * mz
            ey = R[3] * mx + R[4] * my + R[5] * mz
            if math.isfinite(ex) and math.isfinite(ey):
                err = wrap_pi(math.atan2(ey, ex) + dec_rad)
                self.mag_ratio = abs(err) / (5.0 * 0.05)     # 0.05 rad: a heading's 1-sigma
                k = -w_mag * err
                cx += R[6] * k                     # R^T (0, 0, k)
                cy += R[7] * k
                cz += R[8] * k
        b = self.bias
        if dt > 0.0:
            b0, b1, b2 = b[0] - w_bias * cx * dt, b[1] - w_bias * cy * dt, b[2] - w_bias * cz * dt
            m = BIAS_MAX_RAD_S
            if not (-m <= b0 <= m and -m <= b1 <= m and -m <= b2 <= m):
                b0, b1, b2 = (m if v > m else (-m if v < -m else v) for v in (b0, b1, b2))
            b[0], b[1], b[2] = b0, b1, b2
        gx, gy, gz = gyro_x - b[0], gyro_y - b[1], gyro_z - b[2]
        self.rates = (gx, gy, gz)
        wx, wy, wz = gx + cx, gy + cy, gz + cz
        w, x, y, z = self.q
        h = 0.5 * dt
        w, x, y, z = (w - h * (x * wx + y * wy + z * wz), x + h * (w * wx + y * wz - z * wy),
                      y + h * (w * wy - x * wz + z * wx), z + h * (w * wz + x * wy - y * wx))
        n = math.sqrt(w * w + x * x + y * y + z * z)
        if n > 0.0 and math.isfinite(n):
            self.q = (w / n, x / n, y / n, z / n)
            self.R = rotation(self.q)
