"""What every sensor model shares: seeded Gaussian draws in blocks, and the fault field.

Draws come from one numpy Generator per sensor suite, taken a block at a time as Python
floats (numpy per call costs more than the model's arithmetic), so a seed gives the same
readings whatever the host's rates.

Each model has a `fault` (the hook for failure injection, issue 11 part 3): "off" (the
sensor sends nothing) is the model's own; the other MAV_CMD_INJECT_FAILURE types (stuck,
garbage, wrong, slow, delayed, intermittent) act on the model's readings in faults.py,
told of a change through the model's `_fault_listener` (the suite sets it).
"""
from __future__ import annotations

import math

import numpy as np

FAULTS_KNOWN = ("ok", "off", "stuck", "garbage", "wrong", "slow", "delayed", "intermittent")
FAULTS_WIRED = FAULTS_KNOWN        # every one modelled (faults.py)
_BLOCK = 4096


class NormalStream:
    """Standard normal draws from `rng`, one float at a time."""

    def __init__(self, rng: np.random.Generator):
        self._rng = rng
        self._buf: list[float] = []
        self._i = 0

    def next(self) -> float:
        if self._i >= len(self._buf):
            self._buf = self._rng.standard_normal(_BLOCK).tolist()
            self._i = 0
        v = self._buf[self._i]
        self._i += 1
        return v

    def take(self, k: int) -> list[float]:
        """The next k draws at once (the same numbers k calls of next() would give)."""
        i = self._i
        if i + k > len(self._buf):
            rest = self._buf[i:]
            self._buf = rest + self._rng.standard_normal(_BLOCK).tolist()
            i = 0
        self._i = i + k
        return self._buf[i:i + k]


def check_fault(name: str) -> str:
    """The fault name if it is one of FAILURE_TYPE's; else ValueError saying so."""
    if name in FAULTS_KNOWN:
        return name
    raise ValueError(f"unknown sensor fault {name!r}; known: {', '.join(FAULTS_KNOWN)}")


class FaultField:
    """A `fault` attribute that accepts only modelled faults.  Reading it is a plain
    instance-dict lookup (a data descriptor without __get__: the hot path pays nothing);
    each model sets it to "ok" in its __init__."""

    def __set_name__(self, owner, name):
        self._name = name

    def __set__(self, obj, value):
        d = obj.__dict__
        d[self._name] = check_fault(value)
        listener = d.get("_fault_listener")
        if listener is not None:
            listener(obj, self._name, value)


def body_from_ground(phi: float, theta: float, psi: float, v) -> tuple[float, float, float]:
    """R^T v: a ground vector in the body frame, R = C_b^g of eq. 7 (Z-Y-X; the rows of
    NOTES erratum 4) [paper frames]."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    x, y, z = v
    # columns of R are the body axes in the ground frame; R^T v projects v on them
    bx = ct * cp * x + ct * sp * y - st * z
    by = (st * sf * cp - cf * sp) * x + (st * sf * sp + cf * cp) * y + sf * ct * z
    bz = (st * cf * cp + sf * sp) * x + (st * cf * sp - sf * cp) * y + cf * ct * z
    return bx, by, bz
