"""Gain sets of the cascade: the 18 gains of eq. 45 (x, y, z) and eq. 46 (phi, theta, psi).

- `tuned` (the default): SI gains for the Table 3.1 airframe. Position gains act on the
  position error in m and give m/s^2 ([1/s^2], [1/s^3], [1/s] for P, I, D); attitude gains
  act on rad and give rad/s^2, turned into torque by eq. 47.
- `tuned-robust`: SI gains of the same kind, tuned (issue 14) against the +-20 % corners of
  mass, inertia and the rotor constants b and d on both models; slower on the nominal step,
  robust at the corners (TUNED_ROBUST below).
- `paper-3.2`, `paper-3.3`: Tables 3.2 and 3.3 as printed, under the reading the README
  and docs document: the controller works in the pseudo units of eq. 49 (l = b = d = 1 in
  its mixer) while the plant applies Table 3.1's b, l and d.  `CTRL_MIX_UNITY = 1` selects
  that mixer.  Used as SI gains instead, the 3.3 set diverges within milliseconds
  (docs/PAPER_NOTES.md, "The published gains").
"""
from __future__ import annotations

import math

import numpy as np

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


# Found by `mavquad tune --seed 0` before issue 14 (40 generations x 96 candidates; frozen
# as mavquad.experiments.tune.V1): the worst 2 % settling time of the standard step (1 m N,
# 1 m E, 1 m up, 30 deg yaw) on the Table 3.1 airframe, eq. 36 and eq. 39 models, minimised
# subject to overshoot <= 10 %, tilt <= 40 deg, rotors at their limit <= 1.25 s and settling
# within 2.5 s at +-20 % mass and inertia.  Measured (docs/PAPER.md): 1.67 s on both models
# (overshoot 1.4 % on eq. 36, 4.7 % on eq. 39); at the corners of +-20 % b and d as well it
# does not hold up (half of the 32 corners never settle): see TUNED_ROBUST.
TUNED = _table({
    "X": (15.18, 1.108, 6.609),
    "Y": (14.58, 0.7523, 5.993),
    "Z": (25.88, 27.37, 9.026),
    "RLL": (1597.0, 15.42, 95.86),
    "PIT": (1154.0, 6.513, 94.13),
    "YAW": (11.8, 0.4224, 6.756),
})

# `tuned-robust`, found by `mavquad tune --start v1 --generations 80 --population 64
# --nominal-settle 1.5` (issue 14; its report is docs/tune_report.md): the same objective
# against both models and the 16 corners of +-20 % mass, inertia, b and d on both models,
# subject to issue 14's goals (nominal within 1.5 s, every corner within 2.2 s, overshoot
# <= 5 %).  No candidate met them all; this is the least bad: nominal 2.21 s on both
# models, every corner settled within 3.10 s, overshoot <= 5.3 %, tilt <= 40.8 deg.
TUNED_ROBUST = _table({
    "X": (15.75, 1.104, 6.911),
    "Y": (13.39, 0.7087, 6.743),
    "Z": (52.34, 51.56, 15.88),
    "RLL": (2622.0, 18.09, 79.07),
    "PIT": (1706.0, 7.124, 82.95),
    "YAW": (9.935, 0.3487, 5.973),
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
# PSC_Z_IMAX 8 m/s^2: a vehicle 20 % heavier with rotors 20 % weaker than the firmware
# believes needs 1.2 / 0.8 = 1.5 times the believed hover thrust, an offset of 0.5 g that
# only the z integrator can carry (4 m/s^2 left those corners 0.9 m/s^2 short, unsettled).
_TUNED_LIMITS = {"CTRL_MIX_UNITY": 0, "PSC_XY_IMAX": 2.0, "PSC_Z_IMAX": 8.0, "ATC_IMAX": 20.0,
                 "PSC_I_ZONE": 0.1, "ATC_I_ZONE": 0.05}
_PAPER_LIMITS = {"CTRL_MIX_UNITY": 1, "PSC_XY_IMAX": 1e7, "PSC_Z_IMAX": 1e7, "ATC_IMAX": 1e7,
                 "PSC_I_ZONE": 1e6, "ATC_I_ZONE": 1e6}
PRESETS: dict[str, dict[str, float]] = {
    "tuned": {**TUNED, **_TUNED_LIMITS},
    "tuned-robust": {**TUNED_ROBUST, **_TUNED_LIMITS},
    "paper-3.2": {**PAPER_3_2, **_PAPER_LIMITS},
    "paper-3.3": {**PAPER_3_3, **_PAPER_LIMITS},
}


# --- the arming check "parameters inconsistent (gains out of range)" ---------------------
# Each axis of the cascade, in the SI reading (CTRL_MIX_UNITY 0), is a double integrator
# closed by its PID: the gains turn the error [m, rad] into an acceleration [m/s^2, rad/s^2]
# (eq. 45, 46; eq. 47 only scales by the inertia the controller believes in), so the error
# obeys e''' + Kd e'' + Kp e' + Ki e = 0.  Routh-Hurwitz for that cubic: Kd > 0, Kp > 0,
# Ki >= 0 and Kd Kp > Ki (Ki = 0 leaves a PD loop, stable).  A loop sampled at f Hz cannot
# realise a pole much faster than its rate: the fastest root must satisfy |s| <= f
# (|s| dt <= 1, about a sixth of the sample rate -- the usual rule of thumb).
# In the pseudo-unit reading (CTRL_MIX_UNITY 1) the printed gains are scaled by the
# airframe's b, l and inertia on their way to the plant, so only the signs are checked.

def _axis_rate_hz(axis: str, params) -> float:
    name = "POS_RATE_HZ" if axis in ("X", "Y", "Z") else "ATT_RATE_HZ"
    return float(params[name]) if name in params else math.inf


_GAIN_NAMES = tuple(f"{'PSC' if a in ('X', 'Y', 'Z') else 'ATC'}_{a}_{t}" for a in AXES for t in "PID")
_RATE_NAMES = ("POS_RATE_HZ", "ATT_RATE_HZ", "CTRL_MIX_UNITY")


def gain_inconsistency(params) -> str | None:
    """Why the 18 gains cannot close a stable cascade, or None (see above).  Asked with
    every SYS_STATUS (its pre-arm bit): the answer is kept for the values it was computed
    from (np.roots costs 20 us an axis)."""
    key = (tuple(float(params[n]) for n in _GAIN_NAMES),
           tuple(float(params[n]) if n in params else None for n in _RATE_NAMES))
    if key != _last[0]:
        _last[0], _last[1] = key, _gain_inconsistency(params)
    return _last[1]


_last: list = [None, None]          # (key, answer) of the last call


def _gain_inconsistency(params) -> str | None:
    for axis in AXES:
        prefix = "PSC" if axis in ("X", "Y", "Z") else "ATC"
        kp, ki, kd = (float(params[f"{prefix}_{axis}_{t}"]) for t in "PID")
        name = f"{prefix}_{axis}"
        if not (kp > 0.0 and kd > 0.0 and ki >= 0.0):
            return f"{name}_P and {name}_D must be > 0, {name}_I >= 0"
        if params["CTRL_MIX_UNITY"]:
            continue
        if kp * kd <= ki:
            return f"{name} gains unstable: P*D {kp * kd:.4g} <= I {ki:.4g} (Routh-Hurwitz)"
        fastest = float(max(abs(np.roots([1.0, kd, kp, ki]))))
        rate_hz = _axis_rate_hz(axis, params)
        if fastest > rate_hz:
            return f"{name} gains too fast for the loop: pole {fastest:.0f} rad/s > {rate_hz:.0f} Hz rate"
    return None
