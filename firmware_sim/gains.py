"""Gain sets of the cascade: the 18 gains of eq. 45 (x, y, z) and eq. 46 (phi, theta, psi).

- `tuned` (the default): SI gains for the Table 3.1 airframe. Position gains act on the
  position error in m and give m/s^2 ([1/s^2], [1/s^3], [1/s] for P, I, D); attitude gains
  act on rad and give rad/s^2, turned into torque by eq. 47.
- `paper-3.2`, `paper-3.3`: Tables 3.2 and 3.3 as printed, under the reading the README
  and docs document: the controller works in the pseudo units of eq. 49 (l = b = d = 1 in
  its mixer) while the plant applies Table 3.1's b, l and d.  `CTRL_MIX_UNITY = 1` selects
  that mixer.  Used as SI gains instead, the 3.3 set diverges within milliseconds
  (NOTES.md, "The published gains").
"""
from __future__ import annotations

AXES = ("X", "Y", "Z", "RLL", "PIT", "YAW")


def gain_param_names() -> list[str]:
    """PSC_X_P, PSC_X_I, PSC_X_D, ..., ATC_YAW_D: the 18 gain parameters, in order."""
    names = []
    for axis in AXES:
        prefix = "PSC" if axis in ("X", "Y", "Z") else "ATC"
        names += [f"{prefix}_{axis}_{term}" for term in ("P", "I", "D")]
    return names


def _table(rows: dict[str, tuple[float, float, float]]) -> dict[str, float]:
    out = {}
    for axis, (p, i, d) in rows.items():
        prefix = "PSC" if axis in ("X", "Y", "Z") else "ATC"
        out[f"{prefix}_{axis}_P"], out[f"{prefix}_{axis}_I"], out[f"{prefix}_{axis}_D"] = p, i, d
    return out


# Chosen by closed-loop simulation of the standard step (1 m N, 1 m E, 1 m up, 30 deg yaw)
# on the Table 3.1 airframe: position natural frequency 6 rad/s with damping 0.9
# (P = 36, D = 10.8), attitude 40 rad/s with damping 0.8 (P = 1600, D = 64), yaw 5 rad/s
# critically damped (P = 25, D = 10); a fast z integrator (40) behind a 0.1 m zone carries a
# +-20 % mass error. See README "Gain sets" for the measured responses.
TUNED = _table({
    "X": (36.0, 0.5, 10.8),
    "Y": (36.0, 0.5, 10.8),
    "Z": (36.0, 40.0, 10.8),
    "RLL": (1600.0, 20.0, 64.0),
    "PIT": (1600.0, 20.0, 64.0),
    "YAW": (25.0, 1.0, 10.0),
})

PAPER_3_2 = _table({   # Table 3.2, as printed
    "X": (100000.0, 0.0, 100000.0),
    "Y": (28000.0, 500.0, 33000.0),
    "Z": (160000.0, 100000.0, 100000.0),
    "RLL": (100.0, 2.0, 200.0),
    "PIT": (100.0, 3.0, 200.0),
    "YAW": (10000.0, 1000.0, 100000.0),
})

PAPER_3_3 = _table({   # Table 3.3, as printed
    "X": (100000.0, 0.0, 100000.0),
    "Y": (40000.0, 500.0, 60000.0),
    "Z": (165000.0, 100000.0, 100000.0),
    "RLL": (100.0, 2.0, 200.0),
    "PIT": (100.0, 0.25, 200.0),
    "YAW": (10000.0, 1000.0, 100000.0),
})

# Every preset sets the gains and the mixer reading together.
# In pseudo units the z integrator alone must carry the weight (about g / b = 3.1e5), so the
# paper readings lift the integrator limits.
_TUNED_LIMITS = {"CTRL_MIX_UNITY": 0, "PSC_XY_IMAX": 2.0, "PSC_Z_IMAX": 4.0, "ATC_IMAX": 20.0,
                 "PSC_I_ZONE": 0.1, "ATC_I_ZONE": 0.05}
_PAPER_LIMITS = {"CTRL_MIX_UNITY": 1, "PSC_XY_IMAX": 1e7, "PSC_Z_IMAX": 1e7, "ATC_IMAX": 1e7,
                 "PSC_I_ZONE": 1e6, "ATC_I_ZONE": 1e6}
PRESETS: dict[str, dict[str, float]] = {
    "tuned": {**TUNED, **_TUNED_LIMITS},
    "paper-3.2": {**PAPER_3_2, **_PAPER_LIMITS},
    "paper-3.3": {**PAPER_3_3, **_PAPER_LIMITS},
}
