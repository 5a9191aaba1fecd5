"""The paper's quadrotor model: the nonlinear Newton-Euler model (eq. 36) and its
simplification (eq. 39), as state derivatives.  Paper frame (x north, y west, z up;
body forward-left-up), SI units.

State s = (x, y, z, x', y', z', phi, theta, psi, w_x, w_y, w_z): ground position and
ground velocity (so the navigation rows of eq. 36, which turn body velocities into ground
rates, are not needed: the velocity is integrated in the ground frame, as in eq. 15),
Euler angles (Z-Y-X, eq. 7) and body rates.

One formula, two speeds: every function takes the array namespace `xp` (the `math`
module for one vehicle in real time, `numpy` for many vehicles at once) and its
arguments may be floats or arrays of vehicles.
"""
from __future__ import annotations

from typing import NamedTuple

from firmware_sim.airframe import GRAVITY_M_S2, Airframe

N_STATE = 12


class ModelConstants(NamedTuple):
    """Airframe constants and the air-mass velocity [SI; paper frame] (floats or arrays)."""
    mass_kg: object
    b: object
    d: object
    arm_m: object
    ixx: object
    iyy: object
    izz: object
    rotor_inertia: object
    kd_x: object
    kd_y: object
    kd_z: object
    g: object = GRAVITY_M_S2


def constants_from_airframe(af: Airframe) -> ModelConstants:
    return ModelConstants(af.mass_kg, af.b_n_s2, af.d_nm_s2, af.arm_m, af.ixx_kg_m2, af.iyy_kg_m2,
                          af.izz_kg_m2, af.rotor_inertia_kg_m2, af.kd_x_n_s_m, af.kd_y_n_s_m,
                          af.kd_z_n_s_m)


def rotor_inputs(w1, w2, w3, w4, c: ModelConstants):
    """Rotor speeds [rad/s] -> (U1 [N], U2, U3, U4 [N m], w_s [rad/s]): eq. 26, 38, 29."""
    q1, q2, q3, q4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    return (c.b * (q1 + q2 + q3 + q4),       # eq. 38 U1
            c.arm_m * c.b * (q4 - q2),       # eq. 38 U2
            c.arm_m * c.b * (q3 - q1),       # eq. 38 U3
            c.d * (-q1 + q2 - q3 + q4),      # eq. 38 U4
            -w1 + w2 - w3 + w4)              # eq. 29 w_s


def _any_nonzero(*constants) -> bool:
    """Whether any of these constants (a float, or an array of one value per vehicle) is
    non-zero for some vehicle."""
    for v in constants:
        if v.any() if hasattr(v, "any") else v != 0.0:
            return True
    return False


def derivatives_full(s, u, c: ModelConstants, wind, xp):
    """eq. 36 (errata 2-5 applied): ds/dt. u from rotor_inputs; wind = air velocity
    (x, y, z) [m/s; paper frame], drag acting on the air-relative velocity (eq. 13).

    The drag (eq. 13) and the rotors' gyroscopic torque (eq. 28-31) are skipped when their
    constants are 0 for every vehicle (Table 3.1's case): x - 0 * y and x + 0 * y are x to
    the bit for a finite y, so the result is the same, and a batch of 1,000 saves 15 of
    its 50 array operations per call; so is the yaw coupling of a frame with I_x = I_y."""
    _, _, _, vx, vy, vz, ph, th, ps, wx, wy, wz = s
    u1, u2, u3, u4, ws = u
    m, _, _, _, ixx, iyy, izz, ir, kd_x, kd_y, kd_z, g = c   # unpacked: attribute reads cost
    sin, cos = xp.sin, xp.cos
    s_ph, c_ph = sin(ph), cos(ph)
    s_th, c_th = sin(th), cos(th)
    s_ps, c_ps = sin(ps), cos(ps)
    if type(m) is float:            # one vehicle (the 1 kHz loop): no call per test
        drag, gyro, asym = kd_x != 0.0 or kd_y != 0.0 or kd_z != 0.0, ir != 0.0, ixx != iyy
    else:
        drag, gyro, asym = _any_nonzero(kd_x, kd_y, kd_z), _any_nonzero(ir), _any_nonzero(ixx - iyy)
    t = s_th * c_ph
    fx = u1 * (t * c_ps + s_ph * s_ps)
    fy = u1 * (t * s_ps - s_ph * c_ps)
    fz = u1 * c_th * c_ph                                              # erratum 2
    if drag:                                                           # eq. 13
        fx = fx - kd_x * (vx - wind[0])
        fy = fy - kd_y * (vy - wind[1])
        fz = fz - kd_z * (vz - wind[2])
    tx = (iyy - izz) * wz * wy                                         # eq. 31
    ty = (izz - ixx) * wx * wz
    if gyro:                                                           # eq. 28-30
        tx = tx + ir * wy * ws
        ty = ty - ir * wx * ws
    tz = u4
    if asym:                                    # I_x = I_y for a symmetric frame (Table 3.1)
        tz = (ixx - iyy) * wx * wy + u4
    k = wz * c_ph + wy * s_ph                                          # eq. 35
    return (vx, vy, vz, fx / m, fy / m, fz / m - g,
            wx + k * s_th / c_th, wy * c_ph - wz * s_ph, k / c_th,
            (tx + u2) / ixx, (ty + u3) / iyy, tz / izz)


def derivatives_simplified(s, u, c: ModelConstants, wind, xp):
    """eq. 39 with eq. 37 (Euler rates = body rates): no drag (so no wind), no gyroscopic
    or inertial coupling."""
    _, _, _, vx, vy, vz, ph, th, ps, wx, wy, wz = s
    u1, u2, u3, u4, _ = u
    m, _, _, _, ixx, iyy, izz, _, _, _, _, g = c
    sin, cos = xp.sin, xp.cos
    s_ph, c_ph = sin(ph), cos(ph)
    s_th, c_th = sin(th), cos(th)
    s_ps, c_ps = sin(ps), cos(ps)
    f = u1 / m
    return (vx, vy, vz,
            f * (s_th * c_ph * c_ps + s_ph * s_ps),
            f * (s_th * c_ph * s_ps - s_ph * c_ps),
            f * c_th * c_ph - g,
            wx, wy, wz,
            u2 / ixx, u3 / iyy, u4 / izz)


MODELS = {"full": derivatives_full, "simplified": derivatives_simplified}


def rk4_step(f, s, dt, *args):
    """Classical fourth-order Runge-Kutta step of ds/dt = f(s, *args) for the 12-element
    state, inputs held over dt.  Works on tuples of floats or of numpy arrays alike.

    Why RK4: the model is smooth between control updates (inputs are zero-order held), its
    fastest closed-loop mode (~40 rad/s attitude, vs 6283 rad/s sampling at 1 kHz) is far
    inside RK4's stability region, and RK4's 4th-order error at dt = 1 ms is far below the
    1 cm / 0.5 deg the tests resolve; an adaptive or implicit method would cost more per
    step for nothing.

    Written out element by element (CPython runs this 30 % faster than zip comprehensions;
    this is the hottest code of the real-time loop), and using two facts of the models:
    the derivative does not depend on the position (no position-dependent force: the
    ground is handled by the plant between steps), so the stages carry the start position;
    and the position's derivative is the velocity (s[3:6]), returned unchanged.  The result
    is the same, to the bit, as the textbook form (tests/test_model.py)."""
    h2 = 0.5 * dt
    s0, s1, s2, s3, s4, s5, s6, s7, s8, s9, s10, s11 = s
    _, _, _, a3, a4, a5, a6, a7, a8, a9, a10, a11 = f(s, *args)
    b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11 = f(
        (s0, s1, s2, s3 + h2 * a3, s4 + h2 * a4, s5 + h2 * a5,
         s6 + h2 * a6, s7 + h2 * a7, s8 + h2 * a8, s9 + h2 * a9, s10 + h2 * a10, s11 + h2 * a11), *args)
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11 = f(
        (s0, s1, s2, s3 + h2 * b3, s4 + h2 * b4, s5 + h2 * b5,
         s6 + h2 * b6, s7 + h2 * b7, s8 + h2 * b8, s9 + h2 * b9, s10 + h2 * b10, s11 + h2 * b11), *args)
    d0, d1, d2, d3, d4, d5, d6, d7, d8, d9, d10, d11 = f(
        (s0, s1, s2, s3 + dt * c3, s4 + dt * c4, s5 + dt * c5,
         s6 + dt * c6, s7 + dt * c7, s8 + dt * c8, s9 + dt * c9, s10 + dt * c10, s11 + dt * c11), *args)
    h6 = dt / 6.0
    return (s0 + h6 * (s3 + 2.0 * (b0 + c0) + d0), s1 + h6 * (s4 + 2.0 * (b1 + c1) + d1),
            s2 + h6 * (s5 + 2.0 * (b2 + c2) + d2), s3 + h6 * (a3 + 2.0 * (b3 + c3) + d3),
            s4 + h6 * (a4 + 2.0 * (b4 + c4) + d4), s5 + h6 * (a5 + 2.0 * (b5 + c5) + d5),
            s6 + h6 * (a6 + 2.0 * (b6 + c6) + d6), s7 + h6 * (a7 + 2.0 * (b7 + c7) + d7),
            s8 + h6 * (a8 + 2.0 * (b8 + c8) + d8), s9 + h6 * (a9 + 2.0 * (b9 + c9) + d9),
            s10 + h6 * (a10 + 2.0 * (b10 + c10) + d10), s11 + h6 * (a11 + 2.0 * (b11 + c11) + d11))


def rk4_textbook(f, s, dt, *args):
    """The textbook RK4 on any state tuple: the reference rk4_step is tested against."""
    h2 = 0.5 * dt
    k1 = f(s, *args)
    k2 = f(tuple([a + h2 * b for a, b in zip(s, k1)]), *args)
    k3 = f(tuple([a + h2 * b for a, b in zip(s, k2)]), *args)
    k4 = f(tuple([a + dt * b for a, b in zip(s, k3)]), *args)
    h6 = dt / 6.0
    return tuple([a + h6 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)])
