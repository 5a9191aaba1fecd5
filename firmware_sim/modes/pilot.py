"""The pilot's sticks as the manual modes read them: throttle curve, climb rate, tilt and
yaw rate.  MAVLink stick axes in (x pitch fwd +, y roll right +, z throttle 0..1, r yaw
right +), paper frame out, through firmware_sim.frames."""
from __future__ import annotations

import math

from firmware_sim.frames import paper_euler_from_ned, paper_rates_from_frd
from firmware_sim.modes.context import ModeContext


def stick_climb_rate(z: float, dead_zone: float, up_m_s: float, down_m_s: float) -> float:
    """Throttle stick 0..1 -> climb rate [m/s, up +]; mid stick +- dead zone holds."""
    half = 0.5 - dead_zone
    if z > 0.5 + dead_zone:
        return min(1.0, (z - 0.5 - dead_zone) / half) * up_m_s
    if z < 0.5 - dead_zone:
        return max(-1.0, (z - 0.5 + dead_zone) / half) * down_m_s
    return 0.0


def stick_thrust(z: float, hover_n: float, max_n: float) -> float:
    """STABILIZE throttle curve: 0 -> 0, mid stick -> hover thrust, full -> max thrust [N]."""
    z = min(1.0, max(0.0, z))
    if z <= 0.5:
        return 2.0 * z * hover_n
    return hover_n + (z - 0.5) * 2.0 * (max_n - hover_n)


def accel_for_tilt(phi: float, theta: float, psi: float, g: float) -> tuple[float, float]:
    """The horizontal acceleration [m/s^2; paper frame] that eq. 44 turns back into exactly
    (phi, theta) at heading psi when U1 carries the weight (eq. 43 with U1/m = g/(c th c ph))."""
    c_ph = math.cos(phi)
    k = g / (math.cos(theta) * c_ph)
    s_th, s_ph = math.sin(theta), math.sin(phi)
    c_ps, s_ps = math.cos(psi), math.sin(psi)
    return (k * (s_th * c_ph * c_ps + s_ph * s_ps), k * (s_th * c_ph * s_ps - s_ph * c_ps))


def stick_angles(ctx: ModeContext, x: float, y: float) -> tuple[float, float]:
    """Roll/pitch sticks -> (phi, theta) [rad; paper frame], up to PILOT_TILT_DEG."""
    tilt = math.radians(ctx.params["PILOT_TILT_DEG"])
    # stick forward = nose down (negative NED pitch); stick right = roll right
    phi, theta, _ = paper_euler_from_ned(y * tilt, -x * tilt, 0.0)
    return phi, theta


def pilot_yaw(ctx: ModeContext, r: float, dt: float) -> None:
    """The yaw stick turns the heading at up to PILOT_Y_RATE."""
    rate_ned = r * math.radians(ctx.params["PILOT_Y_RATE"])
    # yaw about FRD z (down) -> psi rate about the paper's z (up)
    ctx.yaw.step_rate(paper_rates_from_frd(0.0, 0.0, rate_ned)[2], math.inf, dt)


def pilot_climb(ctx: ModeContext, z: float) -> float:
    """Throttle stick -> climb rate [m/s, up +] (THR_DZ_FRAC, PILOT_SPD_UP/DN)."""
    p = ctx.params
    return stick_climb_rate(z, p["THR_DZ_FRAC"], p["PILOT_SPD_UP"], p["PILOT_SPD_DN"])
