"""Motor mixing: the allocation of eq. 40 and its inverse, eq. 41 (= eq. 48; eq. 49 is
the same with l = b = d = 1), with a saturation strategy.

Saturation strategy (attitude authority before collective thrust):
  1. roll and pitch (U2, U3) are kept whole if the motors' range allows, else scaled
     down together (their ratio, hence the tilt direction, is kept);
  2. yaw (U4) gets what range is left, limited on its own;
  3. the collective (U1) is then shifted to fit the range: thrust gives way last.
The flags of what was limited go back to the integrators (anti-windup).
"""
from __future__ import annotations

from firmware_sim.types import NO_SATURATION, MotorCommand, Saturation, VirtualInputs


def allocate(w_sq: MotorCommand, b: float, l: float, d: float) -> VirtualInputs:
    """eq. 40: rotor speeds squared -> U1 [N], U2, U3, U4 [N m]."""
    w1, w2, w3, w4 = w_sq
    return VirtualInputs(b * (w1 + w2 + w3 + w4),
                         l * b * (w4 - w2),
                         l * b * (w3 - w1),
                         d * (-w1 + w2 - w3 + w4))


def mix_unlimited(u: VirtualInputs, b: float, l: float, d: float) -> MotorCommand:
    """eq. 41: U1..U4 -> rotor speeds squared, no limits (may be negative)."""
    c = u.u1_n / (4.0 * b)
    roll = u.u2_nm / (2.0 * l * b)
    pitch = u.u3_nm / (2.0 * l * b)
    yaw = u.u4_nm / (4.0 * d)
    return MotorCommand(c - pitch - yaw, c - roll + yaw, c + pitch - yaw, c + roll + yaw)


def mix(u: VirtualInputs, b: float, l: float, d: float, w_sq_max: float) -> tuple[MotorCommand, Saturation]:
    """eq. 41 with the saturation strategy above; every w^2 in [0, w_sq_max]."""
    u1, u2, u3, u4 = u
    c = u1 / (4.0 * b)
    lb2 = 2.0 * l * b
    roll = u2 / lb2          # rotors 4 (+) and 2 (-)
    pitch = u3 / lb2         # rotors 3 (+) and 1 (-)
    yaw = u4 / (4.0 * d)     # rotors 2, 4 (+) and 1, 3 (-)
    s1 = s2 = s3 = s4 = 0
    a, r = abs(pitch), abs(roll)
    # 1. roll/pitch: their spread, 2 max(|roll|, |pitch|), must fit in the range.
    spread = 2.0 * (a if a > r else r)
    if spread > w_sq_max * (1.0 + 1e-9):
        k = w_sq_max / spread
        if spread == 2.0 * r:
            s2 = 1 if roll > 0.0 else -1
        if spread == 2.0 * a:
            s3 = 1 if pitch > 0.0 else -1
        roll, pitch, a, r = roll * k, pitch * k, a * k, r * k
    # 2. yaw: the spread becomes max(2 max(a, r), a + r + 2 |yaw|).
    yaw_room = 0.5 * (w_sq_max - a - r)
    if yaw_room < 0.0:
        yaw_room = 0.0
    if yaw > yaw_room:
        yaw, s4 = yaw_room, (1 if yaw > yaw_room * (1.0 + 1e-9) + 1e-9 * w_sq_max else 0)
    elif yaw < -yaw_room:
        yaw, s4 = -yaw_room, (-1 if yaw < -yaw_room * (1.0 + 1e-9) - 1e-9 * w_sq_max else 0)
    p1, p2, p3, p4 = -pitch - yaw, -roll + yaw, pitch - yaw, roll + yaw
    hi, lo = max(p1, p2, p3, p4), min(p1, p2, p3, p4)
    # 3. collective: c in [-lo, w_sq_max - hi] (flagged beyond rounding only).
    tol = 1e-9 * w_sq_max
    if c > w_sq_max - hi:
        c, s1 = w_sq_max - hi, (1 if c > w_sq_max - hi + tol else 0)
    if c < -lo:
        c, s1 = -lo, (-1 if c < -lo - tol else 0)
    w1, w2, w3, w4 = c + p1, c + p2, c + p3, c + p4
    # Only rounding can leave the range here: clamp with comparisons (cheaper than calls).
    if w1 < 0.0: w1 = 0.0  # noqa: E701
    if w2 < 0.0: w2 = 0.0  # noqa: E701
    if w3 < 0.0: w3 = 0.0  # noqa: E701
    if w4 < 0.0: w4 = 0.0  # noqa: E701
    if w1 > w_sq_max: w1 = w_sq_max  # noqa: E701
    if w2 > w_sq_max: w2 = w_sq_max  # noqa: E701
    if w3 > w_sq_max: w3 = w_sq_max  # noqa: E701
    if w4 > w_sq_max: w4 = w_sq_max  # noqa: E701
    sat = NO_SATURATION if not (s1 or s2 or s3 or s4) else Saturation(s1, s2, s3, s4)
    return MotorCommand(w1, w2, w3, w4), sat
