"""The one module that converts frames.

Inside mavquad and firmware_sim every vector is in the *paper frame* of "Research on PID
Control of Quadrotor Drones Based on MATLAB" (docs/PAPER.md): ground frame x north, y west, z up;
body frame forward-left-up; phi = roll, theta and psi as the paper defines them
(positive theta tilts the thrust towards +x, positive psi turns the nose from
north towards west).  MAVLink, logs and the command line speak NED / FRD:

    (x, y, z)_paper = (north, -east, -down)
    phi = roll,  theta = -pitch,  psi = -yaw
    (wx, wy, wz)_paper body = (p, -q, -r)

Nothing else in the tree flips a sign.  The geodesy (local NED about home
<-> WGS-84) lives here too.
"""
from __future__ import annotations

import functools
import math

TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Angle wrapped to [-pi, pi) [rad]."""
    return (angle_rad + math.pi) % TWO_PI - math.pi


# --- positions, velocities, accelerations -------------------------------------------

def paper_from_ned(n: float, e: float, d: float) -> tuple[float, float, float]:
    """NED vector -> paper ground-frame vector (x north, y west, z up)."""
    return (n, -e, -d)


def ned_from_paper(x: float, y: float, z: float) -> tuple[float, float, float]:
    """Paper ground-frame vector -> NED vector."""
    return (x, -y, -z)


# --- attitude -------------------------------------------------------------------------

def paper_euler_from_ned(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[float, float, float]:
    """MAVLink roll/pitch/yaw (NED, FRD, Z-Y-X) -> paper (phi, theta, psi)."""
    return (roll_rad, -pitch_rad, wrap_pi(-yaw_rad))


def ned_euler_from_paper(phi_rad: float, theta_rad: float, psi_rad: float) -> tuple[float, float, float]:
    """Paper (phi, theta, psi) -> MAVLink roll, pitch, yaw (yaw in [-pi, pi))."""
    return (phi_rad, -theta_rad, wrap_pi(-psi_rad))


def paper_yaw_from_ned(yaw_rad: float) -> float:
    """MAVLink yaw (0 north, positive east) -> paper psi."""
    return wrap_pi(-yaw_rad)


def ned_yaw_from_paper(psi_rad: float) -> float:
    """Paper psi -> MAVLink yaw (0 north, positive east)."""
    return wrap_pi(-psi_rad)


def paper_rates_from_frd(p: float, q: float, r: float) -> tuple[float, float, float]:
    """FRD body rates (p, q, r) -> paper body rates (wx, wy, wz) [rad/s]."""
    return (p, -q, -r)


def frd_rates_from_paper(wx: float, wy: float, wz: float) -> tuple[float, float, float]:
    """Paper body rates -> FRD body rates (p, q, r) [rad/s]."""
    return (wx, -wy, -wz)


def frd_from_paper_body(x: float, y: float, z: float) -> tuple[float, float, float]:
    """Any body vector (specific force, field) forward-left-up -> FRD."""
    return (x, -y, -z)


def paper_body_from_frd(x: float, y: float, z: float) -> tuple[float, float, float]:
    """Any body vector FRD -> forward-left-up."""
    return (x, -y, -z)


def quaternion_from_ned_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Z-Y-X Euler angles (NED/FRD) -> unit quaternion (w, x, y, z), MAVLink's order."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def ned_euler_from_quaternion(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Unit quaternion (w, x, y, z) -> Z-Y-X Euler angles (NED/FRD) [rad]."""
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError("quaternion is zero or not finite")
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return (roll, pitch, yaw)


# --- rotors ---------------------------------------------------------------------------
# Paper '+' layout (eq. 24/38): rotor 1 front, 2 right, 3 back, 4 left.  MAVLink motor
# outputs are reported in that same order (SERVO_OUTPUT_RAW servo1..4 = rotors 1..4).
# This is the paper's layout, not ArduPilot's or PX4's quad-plus (servo 1 right, 2 left,
# 3 front, 4 back; front/back clockwise seen from above): by eq. 38's
# U4 = d (-w1^2 + w2^2 - w3^2 + w4^2), the paper's right/left rotors turn clockwise and
# front/back counter-clockwise, the mirror of theirs.  (README, "Choices".)

# --- geodesy: local NED about home <-> WGS-84 -------------------------------------------
# Local NED is the plane tangent to the WGS-84 ellipsoid at home, exact at every range:
# north and east of a (lat, lon) are the ECEF offset from home of that point at home's
# altitude, projected on home's north and east axes (ENU/NED as in every geodesy text); down
# is home's altitude minus the point's, along the point's own vertical.  So a latitude and
# longitude have one north/east whatever their altitude, and altitude is kept apart from
# the horizontal offset as both autopilots keep it (ArduPilot's Location, PX4's map
# projection); the plant's flat ground (down = 0) is home's altitude everywhere, which is
# what a field is.
# Why not an approximation: ArduPilot's Location (libraries/AP_Common/Location.cpp) scales
# degrees on a sphere (LOCATION_SCALING_FACTOR, radius 6378100 m, longitude by cos(lat)), and
# the equirectangular form this module had (radii of curvature at home) is off by
# r^2 tan(lat) / 2R horizontally: 9 cm at 1 km but 34-38 m at 20 km, the default
# HOME_MAX_DIST.  The exact form costs a few microseconds, at telemetry and command rates.

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


def _radii_m(lat_rad: float) -> tuple[float, float]:
    """Meridian (M) and prime-vertical (N) radii of curvature at a latitude [m]."""
    s = math.sin(lat_rad)
    den = 1.0 - WGS84_E2 * s * s
    n = WGS84_A_M / math.sqrt(den)
    m = WGS84_A_M * (1.0 - WGS84_E2) / (den * math.sqrt(den))
    return m, n


def ecef_from_global(lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
    """WGS-84 geodetic (altitude above the ellipsoid) -> ECEF [m]."""
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    _, n = _radii_m(lat)
    return ((n + alt_m) * math.cos(lat) * math.cos(lon),
            (n + alt_m) * math.cos(lat) * math.sin(lon),
            (n * (1.0 - WGS84_E2) + alt_m) * math.sin(lat))


def global_from_ecef(x: float, y: float, z: float) -> tuple[float, float, float]:
    """ECEF [m] -> WGS-84 (lat_deg, lon_deg, alt_m).  Fixed-point iteration on the latitude
    (Bowring's form) with the height formula that holds at the poles too; near the surface
    each step gains about 7 digits, so it stops after two or three."""
    p = math.hypot(x, y)
    lon = math.atan2(y, x)
    lat = math.atan2(z, p * (1.0 - WGS84_E2))
    h = 0.0
    for _ in range(10):
        s, c = math.sin(lat), math.cos(lat)
        n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * s * s)
        h = p * c + z * s - WGS84_A_M * WGS84_A_M / n
        nxt = math.atan2(z, p * (1.0 - WGS84_E2 * n / (n + h)))
        done = abs(nxt - lat) < 1e-15
        lat = nxt
        if done:
            break
    s, c = math.sin(lat), math.cos(lat)
    h = p * c + z * s - WGS84_A_M * math.sqrt(1.0 - WGS84_E2 * s * s)
    return math.degrees(lat), math.degrees(lon), h


def _ned_axes(lat_deg: float, lon_deg: float):
    """Home's north, east and up unit vectors in ECEF."""
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    sla, cla, slo, clo = math.sin(la), math.cos(la), math.sin(lo), math.cos(lo)
    return (-sla * clo, -sla * slo, cla), (-slo, clo, 0.0), (cla * clo, cla * slo, sla)


def ned_from_global(lat_deg: float, lon_deg: float, alt_m: float,
                    home_lat_deg: float, home_lon_deg: float, home_alt_m: float) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m AMSL) -> local NED about home [m]."""
    px, py, pz = ecef_from_global(lat_deg, lon_deg, home_alt_m)
    ox, oy, oz = ecef_from_global(home_lat_deg, home_lon_deg, home_alt_m)
    dx, dy, dz = px - ox, py - oy, pz - oz
    nh, eh, _ = _ned_axes(home_lat_deg, home_lon_deg)
    return (dx * nh[0] + dy * nh[1] + dz * nh[2], dx * eh[0] + dy * eh[1], home_alt_m - alt_m)


@functools.lru_cache(maxsize=16)
def _tangent_plane(lat_deg: float, lon_deg: float, alt_m: float):
    """Home's ECEF point and NED axes: the same for every position about one home (the
    telemetry asks for them at every GLOBAL_POSITION_INT)."""
    return ecef_from_global(lat_deg, lon_deg, alt_m), _ned_axes(lat_deg, lon_deg)


def global_from_ned(n_m: float, e_m: float, d_m: float,
                    home_lat_deg: float, home_lon_deg: float, home_alt_m: float) -> tuple[float, float, float]:
    """Local NED about home -> (lat_deg, lon_deg, alt_m AMSL): the (lat, lon) whose point at
    home's altitude lies on home's vertical line through (n, e) of the tangent plane
    (Newton's method on the height along that line, which grows about 1 m per metre up it,
    finds it to 1e-9 m in two or three steps), and the altitude home - d."""
    alt = home_alt_m
    (ox, oy, oz), (nh, eh, uh) = _tangent_plane(home_lat_deg, home_lon_deg, home_alt_m)
    bx, by, bz = (ox + n_m * nh[0] + e_m * eh[0], oy + n_m * nh[1] + e_m * eh[1], oz + n_m * nh[2])
    u = -(n_m * n_m + e_m * e_m) / (2.0 * WGS84_A_M)   # the ellipsoid falls away from the plane
    lat, lon = home_lat_deg, home_lon_deg
    for _ in range(20):
        lat, lon, h = global_from_ecef(bx + u * uh[0], by + u * uh[1], bz + u * uh[2])
        err = alt - h
        if abs(err) < 1e-9:
            break
        _, _, up = _ned_axes(lat, lon)
        u += err / (uh[0] * up[0] + uh[1] * up[1] + uh[2] * up[2])
    return lat, lon, home_alt_m - d_m
