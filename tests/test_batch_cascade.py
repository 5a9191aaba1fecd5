"""The array form of the cascade (firmware_sim.batch_cascade) against the scalar code it
mirrors, function by function: same inputs, same outputs (to the last bit where the
operations are the same; the tests allow 1e-12 relative)."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from firmware_sim.control import batch_cascade as bc
from firmware_sim.control import mixer
from firmware_sim.control.attitude_control import euler_rates
from firmware_sim.frames import wrap_pi
from firmware_sim.control.pid import PID
from firmware_sim.control.position_control import thrust_and_tilt
from firmware_sim.types import VirtualInputs

finite = st.floats(-1e3, 1e3, allow_nan=False)


def close(a, b, rel=1e-12):
    return math.isclose(float(a), float(b), rel_tol=rel, abs_tol=rel)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 50), st.floats(0, 20), st.floats(0, 20),     # kp ki kd
                          st.floats(0.01, 5), st.floats(0.01, 10), st.floats(0, 100),  # ilim zone fc
                          st.sampled_from([math.inf, 3.0, 50.0])),                    # out limit
                min_size=1, max_size=5),
       st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-2, 2),
                          st.sampled_from([-1, 0, 1]), st.sampled_from([0.002, 0.003, 0.02])),
                min_size=1, max_size=25))
def test_pid_arrays_follow_the_scalar_pid(configs, steps):
    n = len(configs)
    cols = list(zip(*configs))
    scal = [PID(kp, ki, kd, i_limit=il, i_zone=iz, d_cutoff_hz=fc, out_limit=ol)
            for kp, ki, kd, il, iz, fc, ol in configs]
    arr = bc.PIDArrays(n, np.array(cols[0]), np.array(cols[1]), np.array(cols[2]),
                       i_limit=np.array(cols[3]), i_zone=np.array(cols[4]),
                       d_cutoff_hz=np.array(cols[5]), out_limit=np.array(cols[6]))
    for k, (e, rate, ref, sat, dt) in enumerate(steps):
        # each vehicle sees a slightly different error so the branches differ across the batch
        errs = np.array([e * (1 + 0.1 * i) for i in range(n)])
        out = arr.update(errs, np.full(n, rate), dt, ref, np.full(n, sat))
        for i, p in enumerate(scal):
            want = p.update(float(errs[i]), rate, dt, ref, sat)
            assert close(out[i], want), (k, i)
            assert close(arr.integral[i], p.integral), (k, i)


@settings(max_examples=200, deadline=None)
@given(st.floats(-40, 40), st.floats(-40, 40), st.floats(-30, 30), st.floats(-3.2, 3.2),
       st.floats(0.5, 3), st.floats(5, 60), st.floats(1.5, 3.0))
def test_thrust_and_tilt_matches_eq44_scalar(ax, ay, az, psi, mass, tilt_deg, tw):
    g = 9.81
    max_thrust = tw * mass * g
    want = thrust_and_tilt(ax, ay, az, psi, mass, g, max_thrust, math.radians(tilt_deg), 0.2 * g)
    got = bc.thrust_and_tilt(np.array([ax]), np.array([ay]), np.array([az]), np.array([psi]),
                             np.array([mass]), g, np.array([max_thrust]),
                             np.array([math.tan(math.radians(tilt_deg))]), 0.2 * g)
    for w, a in zip(want, got):
        assert close(a[0], w), (want, got)


def test_thrust_and_tilt_batch_of_many_matches_elementwise():
    rng = np.random.default_rng(3)
    n = 500      # long arrays: numpy's SIMD loops would differ from libm; the batch must not
    ax, ay, az = rng.normal(0, 15, (3, n))
    psi = rng.uniform(-3.2, 3.2, n)
    mass = rng.uniform(0.8, 2.0, n)
    max_thrust = 2.0 * mass * 9.81
    tan_t = np.full(n, math.tan(math.radians(35.0)))
    got = bc.thrust_and_tilt(ax, ay, az, psi, mass, 9.81, max_thrust, tan_t, 1.962)
    for i in range(n):
        want = thrust_and_tilt(ax[i], ay[i], az[i], psi[i], mass[i], 9.81, max_thrust[i],
                               math.radians(35.0), 1.962)
        assert all(float(g[i]) == w for g, w in zip(got, want)), i


@settings(max_examples=200, deadline=None)
@given(st.floats(-1.5, 1.5), st.floats(-1.57, 1.57), finite, finite, finite)
def test_euler_rates_match_eq35_scalar(phi, theta, wx, wy, wz):
    want = euler_rates(phi, theta, wx, wy, wz)
    got = bc.euler_rates(*(np.array([v]) for v in (phi, theta, wx, wy, wz)))
    assert all(close(g[0], w) for g, w in zip(got, want))


@settings(max_examples=100, deadline=None)
@given(st.floats(-50, 50))
def test_wrap_pi_matches_frames(a):
    assert bc.wrap_pi(np.array([a]))[0] == wrap_pi(a)


airframes = st.sampled_from([(3.15e-5, 0.5, 7.8e-7), (1.0, 1.0, 1.0), (2e-5, 0.2, 5e-7)])


@settings(max_examples=300, deadline=None)
@given(st.floats(-5, 60), st.floats(-20, 20), st.floats(-20, 20), st.floats(-0.5, 0.5),
       st.sampled_from([1e-3, 0.1, 1.0, 30.0]), airframes, st.floats(1e4, 5e5))
def test_mixer_arrays_match_eq41_with_saturation(u1, u2, u3, u4, scale, frame, w_sq_max):
    b, l, d = frame
    u = VirtualInputs(u1 * b / 3.15e-5, u2 * scale * b / 3.15e-5, u3 * scale * b / 3.15e-5,
                      u4 * scale * d / 7.8e-7)
    want_w, want_s = mixer.mix(u, b, l, d, w_sq_max)
    got_w, got_s = bc.mix(*(np.array([v]) for v in u), b, l, d, w_sq_max)
    assert tuple(int(s[0]) for s in got_s) == tuple(want_s)
    assert all(close(g[0], w) for g, w in zip(got_w, want_w))


def test_mixer_saturation_branches_are_exercised():
    """Guard: the property test above really reaches every saturation flag."""
    rng = np.random.default_rng(0)
    n = 4000
    u = (rng.uniform(-5, 60, n), rng.normal(0, 20, n), rng.normal(0, 20, n), rng.normal(0, 0.3, n))
    _, flags = bc.mix(*u, 3.15e-5, 0.5, 7.8e-7, 2.3e5)
    for f in flags:
        assert (f == 1).any() and (f == -1).any()
    for i in range(0, n, 97):
        want_w, want_s = mixer.mix(VirtualInputs(*(float(v[i]) for v in u)), 3.15e-5, 0.5, 7.8e-7, 2.3e5)
        assert tuple(want_s) == tuple(int(f[i]) for f in flags)
