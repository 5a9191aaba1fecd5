"""POSHOLD: LOITER here (ArduCopter's POSHOLD differs only in stick feel: it brakes with its
own rate once the sticks are centred; PX4 maps both onto Position)."""
from __future__ import annotations

from firmware_sim.modes.loiter import Loiter


class PosHold(Loiter):
    name = "POSHOLD"
