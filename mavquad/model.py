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


def derivatives_full(s, u, c: ModelConstants, wind, xp):
    """eq. 36 (errata 2-5 applied): ds/dt. u from rotor_inputs; wind = air velocity
    (x, y, z) [m/s; paper frame], drag acting on the air-relative velocity (eq. 13)."""
    _, _, _, vx, vy, vz, ph, th, ps, wx, wy, wz = s
    u1, u2, u3, u4, ws = u
    s_ph, c_ph = xp.sin(ph), xp.cos(ph)
    s_th, c_th = xp.sin(th), xp.cos(th)
    s_ps, c_ps = xp.sin(ps), xp.cos(ps)
    m = c.mass_kg
    ax = (u1 * (s_th * c_ph * c_ps + s_ph * s_ps) - c.kd_x * (vx - wind[0])) / m
    ay = (u1 * (s_th * c_ph * s_ps - s_ph * c_ps) - c.kd_y * (vy - wind[1])) / m
    az = (u1 * c_th * c_ph - c.kd_z * (vz - wind[2])) / m - c.g        # erratum 2
    ir = c.rotor_inertia
    dwx = ((c.iyy - c.izz) * wz * wy + ir * wy * ws + u2) / c.ixx      # eq. 31
    dwy = ((c.izz - c.ixx) * wx * wz - ir * wx * ws + u3) / c.iyy
    dwz = ((c.ixx - c.iyy) * wx * wy + u4) / c.izz
    k = wz * c_ph + wy * s_ph                                          # eq. 35
    return (vx, vy, vz, ax, ay, az,
            wx + k * s_th / c_th, wy * c_ph - wz * s_ph, k / c_th,
            dwx, dwy, dwz)


def derivatives_simplified(s, u, c: ModelConstants, wind, xp):
    """eq. 39 with eq. 37 (Euler rates = body rates): no drag (so no wind), no gyroscopic
    or inertial coupling."""
    _, _, _, vx, vy, vz, ph, th, ps, wx, wy, wz = s
    u1, u2, u3, u4, _ = u
    s_ph, c_ph = xp.sin(ph), xp.cos(ph)
    s_th, c_th = xp.sin(th), xp.cos(th)
    s_ps, c_ps = xp.sin(ps), xp.cos(ps)
    f = u1 / c.mass_kg
    return (vx, vy, vz,
            f * (s_th * c_ph * c_ps + s_ph * s_ps),
            f * (s_th * c_ph * s_ps - s_ph * c_ps),
            f * c_th * c_ph - c.g,
            wx, wy, wz,
            u2 / c.ixx, u3 / c.iyy, u4 / c.izz)


MODELS = {"full": derivatives_full, "simplified": derivatives_simplified}


def rk4_step(f, s, dt, *args):
    """Classical fourth-order Runge-Kutta step of ds/dt = f(s, *args), inputs held over dt.

    Why RK4: the model is smooth between control updates (inputs are zero-order held), its
    fastest closed-loop mode (~30 rad/s attitude, vs 6283 rad/s sampling at 1 kHz) is far
    inside RK4's stability region, and RK4's 4th-order error at dt = 1 ms is far below the
    1 cm / 0.5 deg the tests resolve; an adaptive or implicit method would cost more per
    step for nothing.  Works on tuples of floats or of numpy arrays alike."""
    h2 = 0.5 * dt
    k1 = f(s, *args)
    k2 = f(tuple([a + h2 * b for a, b in zip(s, k1)]), *args)
    k3 = f(tuple([a + h2 * b for a, b in zip(s, k2)]), *args)
    k4 = f(tuple([a + dt * b for a, b in zip(s, k3)]), *args)
    h6 = dt / 6.0
    return tuple([a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
                  for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)])
