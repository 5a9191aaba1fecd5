"""firmware_sim.frames: the one conversion module (paper frame <-> NED/FRD, NED <-> WGS-84)."""
import math

import numpy as np
from hypothesis import given, strategies as st

from firmware_sim import frames

finite = st.floats(-1e4, 1e4)
angle = st.floats(-3.1, 3.1)


@given(finite, finite, finite)
def test_position_round_trip(n, e, d):
    assert frames.ned_from_paper(*frames.paper_from_ned(n, e, d)) == (n, e, d)


@given(st.floats(-1.5, 1.5), st.floats(-1.4, 1.4), angle)
def test_euler_round_trip(roll, pitch, yaw):
    r, p, y = frames.ned_euler_from_paper(*frames.paper_euler_from_ned(roll, pitch, yaw))
    assert math.isclose(r, roll, abs_tol=1e-12) and math.isclose(p, pitch, abs_tol=1e-12)
    assert abs(frames.wrap_pi(y - yaw)) < 1e-12


@given(st.floats(-1.5, 1.5), st.floats(-1.4, 1.4), angle)
def test_quaternion_round_trip(roll, pitch, yaw):
    q = frames.quaternion_from_ned_euler(roll, pitch, yaw)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-12)
    r, p, y = frames.ned_euler_from_quaternion(*q)
    assert abs(r - roll) < 1e-9 and abs(p - pitch) < 1e-9 and abs(frames.wrap_pi(y - yaw)) < 1e-9


def test_mavlink_sees_ned_frd():
    # north stays north, east is -y (west), up is +z in the paper
    assert frames.paper_from_ned(1.0, 2.0, -3.0) == (1.0, -2.0, 3.0)
    # positive theta (thrust towards +x = north) is nose down: negative MAVLink pitch
    assert frames.ned_euler_from_paper(0.0, 0.2, 0.0)[1] == -0.2
    # yaw 90 deg east is psi = -90 deg in the paper (psi positive turns towards west, +y)
    assert math.isclose(frames.paper_yaw_from_ned(math.pi / 2), -math.pi / 2)
    assert frames.frd_rates_from_paper(0.1, 0.2, 0.3) == (0.1, -0.2, -0.3)


def test_moving_north_raises_latitude_and_east_raises_longitude():
    lat0, lon0, alt0 = 47.397742, 8.545594, 488.0
    lat, lon, alt = frames.global_from_ned(100.0, 0.0, -10.0, lat0, lon0, alt0)
    assert lat > lat0 and math.isclose(lon, lon0) and math.isclose(alt, 498.0)
    lat, lon, _ = frames.global_from_ned(0.0, 100.0, 0.0, lat0, lon0, alt0)
    assert lon > lon0 and math.isclose(lat, lat0)


@given(st.floats(-2000, 2000), st.floats(-2000, 2000), st.floats(-500, 100),
       st.floats(-80, 80), st.floats(-179, 179))
def test_geodesy_round_trip(n, e, d, lat0, lon0):
    lat, lon, alt = frames.global_from_ned(n, e, d, lat0, lon0, 100.0)
    back = frames.ned_from_global(lat, lon, alt, lat0, lon0, 100.0)
    assert np.allclose(back, (n, e, d), atol=1e-6)


def _exact_ned(lat, lon, alt, lat0, lon0, alt0):
    """Exact ECEF difference rotated into the local NED axes at home."""
    p = np.array(frames.ecef_from_global(lat, lon, alt)) - np.array(frames.ecef_from_global(lat0, lon0, alt0))
    la, lo = math.radians(lat0), math.radians(lon0)
    r = np.array([[-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)],
                  [-math.sin(lo), math.cos(lo), 0.0],
                  [-math.cos(la) * math.cos(lo), -math.cos(la) * math.sin(lo), -math.sin(la)]])
    return r @ p


def test_tangent_plane_matches_exact_wgs84_horizontally():
    lat0, lon0, alt0 = 47.397742, 8.545594, 488.0
    for n, e in ((250.0, 0.0), (0.0, 250.0), (-170.0, 170.0), (1000.0, 1000.0), (-2000.0, 0.0)):
        lat, lon, alt = frames.global_from_ned(n, e, 0.0, lat0, lon0, alt0)
        exact = _exact_ned(lat, lon, alt, lat0, lon0, alt0)
        r2 = n * n + e * e
        # horizontal error of the tangent plane: r^2 tan(lat) / 2R (under 1 cm at 250 m);
        # the vertical differs by the Earth's curvature, r^2 / 2R (altitude is above the
        # ellipsoid, as GPS reports it)
        bound = max(0.002, 1.2 * r2 * math.tan(math.radians(lat0)) / (2 * 6.371e6))
        assert abs(exact[0] - n) < bound and abs(exact[1] - e) < bound
        if r2 <= 250.0 ** 2:
            assert abs(exact[0] - n) < 0.01 and abs(exact[1] - e) < 0.01
        assert abs(exact[2] - r2 / (2 * 6.371e6)) < 0.05
