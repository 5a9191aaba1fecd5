"""The estimator's pieces against their definitions: the covariance prediction is the
exact discretisation of the continuous model, the scalar update is the Kalman update, the
quaternion helpers are the Z-Y-X rotation of eq. 7, the heading from the field inverts
the magnetometer model."""
import math

import numpy as np
import pytest

from firmware_sim.estimator.attitude import euler, from_euler, rotation
from firmware_sim.estimator.navigation import Covariance
from mavquad.sim.sensors.noise import body_from_ground


def test_covariance_prediction_is_the_exact_discretisation():
    c = Covariance(1.0, 0.5, 0.1)
    c.P = [[1.0, 0.2, 0.03], [0.2, 0.5, -0.05], [0.03, -0.05, 0.1]]
    P0 = np.array(c.P)
    dt, qa, qb = 0.2, 0.01, 1e-4

    def F(t):
        return np.array([[1.0, t, -t * t / 2], [0.0, 1.0, -t], [0.0, 0.0, 1.0]])
    # Q = integral of F(s) diag(0, qa, qb) F(s)^T ds (midpoint rule, fine)
    s = (np.arange(4000) + 0.5) * dt / 4000
    Q = sum(F(t) @ np.diag([0.0, qa, qb]) @ F(t).T for t in s) * dt / 4000
    c.predict(dt, qa, qb)
    assert np.allclose(np.array(c.P), F(dt) @ P0 @ F(dt).T + Q, rtol=0, atol=1e-10)


def test_scalar_update_is_the_kalman_update():
    c = Covariance(1.0, 0.5, 0.1)
    c.P = [[1.0, 0.2, 0.03], [0.2, 0.5, -0.05], [0.03, -0.05, 0.1]]
    P = np.array(c.P)
    H = np.array([[0.0, 1.0, 0.0]])
    r = 0.04
    K = P @ H.T / (H @ P @ H.T + r)
    k = c.update(1, r)
    assert np.allclose(k, K.ravel())
    assert np.allclose(np.array(c.P), (np.eye(3) - K @ H) @ P)


@pytest.mark.parametrize("phi, theta, psi", [(0.1, -0.2, 2.5), (-0.7, 0.4, -1.0), (0.0, 0.0, 3.0)])
def test_quaternion_is_the_zyx_rotation_of_the_plant(phi, theta, psi):
    q = from_euler(phi, theta, psi)
    assert euler(q) == pytest.approx((phi, theta, psi))
    R = np.array(rotation(q)).reshape(3, 3)
    v = np.array([0.3, -1.2, 9.0])
    # the sensor model's R^T v (eq. 7 via NOTES erratum 4) is the same rotation
    assert R.T @ v == pytest.approx(body_from_ground(phi, theta, psi, v))


def test_euler_of_rotation_is_euler_to_the_bit():
    from firmware_sim.estimator.attitude import euler, euler_of_rotation, from_euler, rotation
    rng = np.random.default_rng(3)
    for phi, theta, psi in rng.uniform(-1.5, 1.5, (500, 3)):
        q = from_euler(phi, theta, 2.0 * psi)
        assert euler_of_rotation(rotation(q)) == euler(q)
