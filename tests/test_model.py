"""mavquad.sim.model against the paper's derivations (eq. 7, 28-29, 33-36, 39) and NOTES errata."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from firmware_sim.airframe import TABLE_3_1, Airframe
from mavquad.sim.model import (constants_from_airframe, derivatives_full, derivatives_simplified,
                           rk4_step, rk4_textbook, rotor_inputs)

C = constants_from_airframe(TABLE_3_1)
HOVER_W = math.sqrt(TABLE_3_1.hover_w_sq)
NO_WIND = (0.0, 0.0, 0.0)


def rot_ground_to_body(ph, th, ps):
    """eq. 7 from its factors eq. 1-3 (NOTES erratum 1: the product is Z-Y-X)."""
    cx = np.array([[1, 0, 0], [0, math.cos(ph), math.sin(ph)], [0, -math.sin(ph), math.cos(ph)]])
    cy = np.array([[math.cos(th), 0, -math.sin(th)], [0, 1, 0], [math.sin(th), 0, math.cos(th)]])
    cz = np.array([[math.cos(ps), math.sin(ps), 0], [-math.sin(ps), math.cos(ps), 0], [0, 0, 1]])
    return cx @ cy @ cz


def test_hover_is_an_equilibrium():
    s = (1.0, 2.0, 10.0, 0, 0, 0, 0, 0, 0.7, 0, 0, 0)
    u = rotor_inputs(HOVER_W, HOVER_W, HOVER_W, HOVER_W, C)
    for f in (derivatives_full, derivatives_simplified):
        d = f(s, u, C, NO_WIND, math)
        assert max(abs(v) for v in d) < 1e-12
    assert math.isclose(TABLE_3_1.hover_w_sq, 115_618, rel_tol=1e-4)   # NOTES: 340 rad/s


angles = st.floats(-1.2, 1.2)
rates = st.floats(-3, 3)
speeds = st.floats(0, 480)


@settings(max_examples=60)
@given(angles, angles, st.floats(-3, 3), rates, rates, rates, speeds, speeds, speeds, speeds)
def test_full_model_matches_newton_euler_derivation(ph, th, ps, wx, wy, wz, w1, w2, w3, w4):
    af = Airframe(rotor_inertia_kg_m2=3e-5, kd_x_n_s_m=0.1, kd_y_n_s_m=0.2, kd_z_n_s_m=0.3)
    c = constants_from_airframe(af)
    vel = np.array([0.5, -1.0, 0.3])
    wind = (0.2, 0.1, -0.1)
    s = (0, 0, 0, *vel, ph, th, ps, wx, wy, wz)
    u = rotor_inputs(w1, w2, w3, w4, c)
    d = derivatives_full(s, u, c, wind, math)
    # translation, eq. 9-15: m a = C_b^g (0, 0, U1) - K_D (v - wind) - m g
    r_bg = rot_ground_to_body(ph, th, ps).T
    f = r_bg @ np.array([0, 0, u[0]]) - np.array([0.1, 0.2, 0.3]) * (vel - wind) - [0, 0, af.mass_kg * 9.81]
    assert np.allclose(d[3:6], f / af.mass_kg, atol=1e-9)
    # rotation, eq. 17/20 with the gyroscopic torque of eq. 28: I w' = M - w x (I w) + M_g
    inertia = np.diag([af.ixx_kg_m2, af.iyy_kg_m2, af.izz_kg_m2])
    w = np.array([wx, wy, wz])
    m_t = np.array([u[1], u[2], u[3]])
    omegas = [np.array([0, 0, (-1) ** i * wi]) for i, wi in enumerate((w1, w2, w3, w4), start=1)]
    # eq. 28 as printed, M_g = sum W x (I_r Omega_i), which sums to eq. 29 (+I_r w_y w_s)
    m_g = sum(np.cross(w, af.rotor_inertia_kg_m2 * o) for o in omegas)
    expected = np.linalg.solve(inertia, m_t - np.cross(w, inertia @ w) + m_g)
    assert np.allclose(d[9:12], expected, rtol=1e-9, atol=1e-9)
    # kinematics, eq. 33 inverted (eq. 34 with erratum 5 = eq. 35)
    m33 = np.array([[1, 0, -math.sin(th)], [0, math.cos(ph), math.sin(ph) * math.cos(th)],
                    [0, -math.sin(ph), math.cos(ph) * math.cos(th)]])
    assert np.allclose(d[6:9], np.linalg.solve(m33, w), atol=1e-9)


def test_gyroscopic_term_is_eq29():
    af = Airframe(rotor_inertia_kg_m2=1e-4)
    c = constants_from_airframe(af)
    w1, w2, w3, w4 = 300.0, 350.0, 320.0, 340.0
    u = rotor_inputs(w1, w2, w3, w4, c)
    assert u[4] == -w1 + w2 - w3 + w4
    s = (0, 0, 0, 0, 0, 0, 0, 0, 0, 0.5, -0.3, 0.0)
    d = derivatives_full(s, u, c, NO_WIND, math)
    ws = u[4]
    assert math.isclose(d[9] * af.ixx_kg_m2, (af.iyy_kg_m2 - af.izz_kg_m2) * 0 * -0.3
                        + af.rotor_inertia_kg_m2 * -0.3 * ws + u[1], rel_tol=1e-12)


def test_simplified_is_eq39():
    s = (0, 0, 5, 0, 0, 0, 0.1, -0.2, 0.3, 0.4, 0.5, 0.6)
    u = rotor_inputs(330, 345, 350, 335, C)
    d = derivatives_simplified(s, u, C, NO_WIND, math)
    ph, th, ps = 0.1, -0.2, 0.3
    f = u[0] / C.mass_kg
    assert np.allclose(d[3:6], [f * (math.sin(th) * math.cos(ph) * math.cos(ps) + math.sin(ph) * math.sin(ps)),
                                f * (math.sin(th) * math.cos(ph) * math.sin(ps) - math.sin(ph) * math.cos(ps)),
                                f * math.cos(th) * math.cos(ph) - 9.81])
    assert d[6:9] == (0.4, 0.5, 0.6)                                       # eq. 37
    assert np.allclose(d[9:12], [u[1] / C.ixx, u[2] / C.iyy, u[3] / C.izz])


def test_linearisation_at_hover_has_the_analytic_a_and_b():
    """d(accel)/d(angle) = +-g, d(rate')/d(w_i^2) = the eq. 40 rows over the inertias."""
    s0 = np.zeros(12)
    u0 = rotor_inputs(HOVER_W, HOVER_W, HOVER_W, HOVER_W, C)
    eps = 1e-6
    a = np.zeros((12, 12))
    for j in range(12):
        sp, sm = s0.copy(), s0.copy()
        sp[j] += eps
        sm[j] -= eps
        a[:, j] = (np.array(derivatives_full(tuple(sp), u0, C, NO_WIND, math))
                   - np.array(derivatives_full(tuple(sm), u0, C, NO_WIND, math))) / (2 * eps)
    expected = np.zeros((12, 12))
    expected[0:3, 3:6] = np.eye(3)
    expected[3, 7] = 9.81        # x'' = g theta
    expected[4, 6] = -9.81       # y'' = -g phi
    expected[6:9, 9:12] = np.eye(3)
    assert np.allclose(a, expected, atol=1e-6)
    # B: with respect to w_i^2 via finite differences on the rotor speeds
    bmat = np.zeros((12, 4))
    for i in range(4):
        wp = [HOVER_W] * 4
        wm = [HOVER_W] * 4
        wp[i] = math.sqrt(HOVER_W ** 2 + 1.0)
        wm[i] = math.sqrt(HOVER_W ** 2 - 1.0)
        bmat[:, i] = (np.array(derivatives_full(tuple(s0), rotor_inputs(*wp, C), C, NO_WIND, math))
                      - np.array(derivatives_full(tuple(s0), rotor_inputs(*wm, C), C, NO_WIND, math))) / 2.0
    lb, b, d = C.arm_m * C.b, C.b, C.d
    expected_b = np.zeros((12, 4))
    expected_b[5] = [b / C.mass_kg] * 4
    expected_b[9] = [0, -lb / C.ixx, 0, lb / C.ixx]
    expected_b[10] = [-lb / C.iyy, 0, lb / C.iyy, 0]
    expected_b[11] = [-d / C.izz, d / C.izz, -d / C.izz, d / C.izz]
    assert np.allclose(bmat, expected_b, rtol=1e-5, atol=1e-12)


def test_full_and_simplified_agree_near_hover():
    """No drag, no rotor inertia: the two differ only by second-order terms near hover."""
    s = (0, 0, 10, 0.1, -0.1, 0.05, 0.004, -0.004, 0.3, 0.002, -0.002, 0.004)
    u = rotor_inputs(*[HOVER_W] * 4, C)
    a, b = s, s
    for _ in range(1000):     # 1 s open loop
        a = rk4_step(derivatives_full, a, 0.001, u, C, NO_WIND, math)
        b = rk4_step(derivatives_simplified, b, 0.001, u, C, NO_WIND, math)
    # second-order terms only (the largest: (I_y - I_z) w_z w_y / I_x, since I_z >> I_x)
    assert np.allclose(a[:3], b[:3], atol=1e-4) and np.allclose(a[3:], b[3:], atol=5e-4)
    assert abs(a[0] - s[0]) > 0.05        # and the vehicle did move


def test_rk4_is_fourth_order():
    # a model-shaped system: positions integrate velocities, v' = k v (exact: exponentials)
    def f(s, k, xp):
        return (s[3], s[4], s[5]) + tuple(k * v for v in s[3:])
    s0 = tuple([1.0] * 12)
    errs = []
    for n in (10, 20):
        s = s0
        for _ in range(n):
            s = rk4_step(f, s, 1.0 / n, -2.0, math)
        errs.append((abs(s[3] - math.exp(-2.0)), abs(s[0] - (1.0 + (math.exp(-2.0) - 1.0) / -2.0))))
    for e1, e2 in zip(*errs):
        assert 14 < e1 / e2 < 18     # halving the step cuts the error 16 x


@settings(max_examples=40)
@given(angles, angles, st.floats(-3, 3), rates, rates, rates, speeds, speeds, speeds, speeds)
def test_rk4_step_equals_the_textbook_form_to_the_bit(ph, th, ps, wx, wy, wz, w1, w2, w3, w4):
    af = Airframe(rotor_inertia_kg_m2=3e-5, kd_x_n_s_m=0.1, kd_y_n_s_m=0.2, kd_z_n_s_m=0.3)
    c = constants_from_airframe(af)
    s = (1.5, -2.0, 7.0, 0.5, -1.0, 0.3, ph, th, ps, wx, wy, wz)
    u = rotor_inputs(w1, w2, w3, w4, c)
    for f in (derivatives_full, derivatives_simplified):
        assert rk4_step(f, s, 0.001, u, c, (0.3, 0.0, -0.1), math) == \
            rk4_textbook(f, s, 0.001, u, c, (0.3, 0.0, -0.1), math)


def test_same_formula_runs_on_arrays():
    s = tuple(np.array([v, v]) for v in (0, 0, 10, 0.1, 0, 0, 0.05, 0.02, 0.3, 0.1, 0.2, 0.3))
    w = [np.array([330.0, 330.0])] * 4
    d = derivatives_full(s, rotor_inputs(*w, C), C, NO_WIND, np)
    d1 = derivatives_full(tuple(float(v[0]) for v in s), rotor_inputs(*[330.0] * 4, C), C, NO_WIND, math)
    assert np.allclose([v[0] for v in d], d1, rtol=1e-14)
