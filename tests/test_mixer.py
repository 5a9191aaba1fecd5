"""firmware_sim.mixer: eq. 40 allocation, eq. 41 inverse, saturation strategy."""
import numpy as np
from hypothesis import given, strategies as st

from firmware_sim.airframe import TABLE_3_1 as AF
from firmware_sim.control.mixer import allocate, mix, mix_unlimited
from firmware_sim.types import MotorCommand, VirtualInputs

B, L, D, W = AF.b_n_s2, AF.arm_m, AF.d_nm_s2, AF.max_w_sq


def test_eq41_is_the_inverse_matrix_of_eq40():
    m40 = np.array([[B, B, B, B], [0, -L * B, 0, L * B], [-L * B, 0, L * B, 0], [-D, D, -D, D]])
    m41 = 0.25 * np.array([[1 / B, 0, -2 / (L * B), -1 / D], [1 / B, -2 / (B * L), 0, 1 / D],
                           [1 / B, 0, 2 / (B * L), -1 / D], [1 / B, 2 / (B * L), 0, 1 / D]])
    assert np.allclose(m41 @ m40, np.eye(4), atol=1e-12)
    u = VirtualInputs(14.0, 0.3, -0.2, 0.01)
    assert np.allclose(mix_unlimited(u, B, L, D), m41 @ np.array(u), rtol=1e-12)


@given(st.lists(st.floats(0.0, W), min_size=4, max_size=4))
def test_mixer_inverts_the_allocation(w_sq):
    u = allocate(MotorCommand(*w_sq), B, L, D)
    back, sat = mix(u, B, L, D, W)
    assert np.allclose(back, w_sq, rtol=1e-9, atol=1e-6 * W)
    assert sat == (0, 0, 0, 0)


@given(st.floats(-100, 100), st.floats(-10, 10), st.floats(-10, 10), st.floats(-1, 1))
def test_mixer_output_always_in_range(u1, u2, u3, u4):
    w, _ = mix(VirtualInputs(u1, u2, u3, u4), B, L, D, W)
    assert all(0.0 <= q <= W for q in w)


def test_roll_pitch_kept_before_thrust_and_yaw():
    hover = AF.mass_kg * 9.81
    # a roll demand at full thrust: the collective gives way, the roll torque is kept
    u = VirtualInputs(2.0 * hover, 2.0, 0.0, 0.0)
    w, sat = mix(u, B, L, D, W)
    got = allocate(w, B, L, D)
    assert np.isclose(got.u2_nm, 2.0) and got.u1_n < u.u1_n and sat.u1 == 1 and sat.u2 == 0


def test_roll_pitch_scaled_together_when_too_big():
    w, sat = mix(VirtualInputs(14.0, 50.0, 25.0, 0.0), B, L, D, W)
    got = allocate(w, B, L, D)
    assert np.isclose(got.u2_nm / got.u3_nm, 2.0)     # direction of the tilt torque kept
    assert sat.u2 == 1


def test_yaw_gives_way_before_thrust():
    hover = AF.mass_kg * 9.81
    w, sat = mix(VirtualInputs(hover, 0.0, 0.0, 5.0), B, L, D, W)
    got = allocate(w, B, L, D)
    assert np.isclose(got.u1_n, hover)                 # the thrust stayed
    assert 0 < got.u4_nm < 5.0 and sat.u4 == 1
