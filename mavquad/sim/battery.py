"""A simple battery on the plant side: a LiPo pack whose open-circuit voltage follows its
state of charge, with an internal resistance, drained by the power the motors draw.

Power: each rotor's shaft power is its drag torque times its speed, d w^2 * w (the d of
Table 3.1, eq. 38's yaw torque coefficient), so the pack delivers
    P = sum_i(d w_i^3) / efficiency + avionics power.
With open-circuit voltage E(soc) and resistance R the current solves P = (E - R I) I:
    I = (E - sqrt(E^2 - 4 R P)) / (2 R),   terminal voltage V = E - R I.
The charge drawn is the integral of I.  For Table 3.1 at hover (340 rad/s) the shaft power
is 123 W, about 11 A from a 4S pack: some 27 minutes from 5 Ah.
"""
from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

# Resting voltage of one LiPo cell against its state of charge (a typical discharge curve).
_SOC = (0.0, 0.05, 0.10, 0.20, 0.30, 0.40, 0.50, 0.60, 0.70, 0.80, 0.90, 1.00)
_CELL_V = (3.27, 3.61, 3.69, 3.73, 3.77, 3.79, 3.82, 3.87, 3.93, 4.02, 4.11, 4.20)


def cell_ocv_v(soc: float) -> float:
    """Open-circuit cell voltage at state of charge soc in [0, 1] [V] (linear in the table)."""
    soc = 0.0 if not soc > 0.0 else (1.0 if soc > 1.0 else soc)
    i = min(len(_SOC) - 2, bisect_right(_SOC, soc) - 1)
    s0, s1 = _SOC[i], _SOC[i + 1]
    return _CELL_V[i] + (_CELL_V[i + 1] - _CELL_V[i]) * (soc - s0) / (s1 - s0)


@dataclass(frozen=True)
class BatteryConfig:
    capacity_mah: float = 5000.0
    cells: int = 4
    resistance_ohm: float = 0.02       # whole pack
    efficiency: float = 0.75           # motors + ESCs: electrical -> shaft power
    avionics_w: float = 5.0
    initial_soc: float = 1.0

    def __post_init__(self) -> None:
        if not (self.capacity_mah > 0 and self.cells >= 1 and self.resistance_ohm >= 0
                and 0 < self.efficiency <= 1 and self.avionics_w >= 0 and 0 <= self.initial_soc <= 1):
            raise ValueError(f"bad battery configuration {self}")


# The host adds these to its parameter store (SIM_BATT_CAP_AH is ArduPilot SITL's name).
BATTERY_PARAMS: list[ParamDef] = [
    ParamDef("SIM_BATT_CAP_AH", F, 5.0, "Ah", 0.01, 1000.0, "simulated pack capacity"),
    ParamDef("SIM_BATT_CELLS", I, 4, "", 1, 14, "simulated pack: LiPo cells in series"),
    ParamDef("SIM_BATT_R_OHM", F, 0.02, "ohm", 0.0, 10.0, "simulated pack internal resistance"),
    ParamDef("SIM_BATT_EFF", F, 0.75, "", 0.05, 1.0, "motor + ESC efficiency (electrical to shaft)"),
    ParamDef("SIM_BATT_AVI_W", F, 5.0, "W", 0.0, 1000.0, "avionics power"),
    ParamDef("SIM_BATT_SOC", F, 1.0, "", 0.0, 1.0, "state of charge at start / reset"),
    ParamDef("SIM_BATT_VOLTAGE", F, 16.8, "V", 0.0, 60.0,
             "setting it re-initialises the state of charge to this resting pack voltage "
             "(ArduPilot SITL's; 16.8 V: a full 4S pack)"),
]


def config_from_params(p) -> BatteryConfig:
    """BatteryConfig from a ParamStore holding BATTERY_PARAMS."""
    return BatteryConfig(capacity_mah=p["SIM_BATT_CAP_AH"] * 1000.0, cells=int(p["SIM_BATT_CELLS"]),
                         resistance_ohm=p["SIM_BATT_R_OHM"], efficiency=p["SIM_BATT_EFF"],
                         avionics_w=p["SIM_BATT_AVI_W"], initial_soc=p["SIM_BATT_SOC"])


def soc_at_cell_v(cell_v: float) -> float:
    """The state of charge whose open-circuit cell voltage is cell_v (the table inverted;
    clamped to [0, 1])."""
    if not cell_v > _CELL_V[0]:
        return 0.0
    if cell_v >= _CELL_V[-1]:
        return 1.0
    i = bisect_right(_CELL_V, cell_v) - 1
    v0, v1, s0, s1 = _CELL_V[i], _CELL_V[i + 1], _SOC[i], _SOC[i + 1]
    return s0 + (s1 - s0) * (cell_v - v0) / (v1 - v0)


EMPTY_CELL_V = 3.6      # PX4's BAT1_V_EMPTY: the voltage of a pack forced empty (a failure)


class Battery:
    def __init__(self, rotor_drag_nm_s2: float, config: BatteryConfig = BatteryConfig()):
        """rotor_drag_nm_s2: the plant's d (Table 3.1: 7.8e-7 N m s^2)."""
        self.d = rotor_drag_nm_s2
        self.config = config
        self.forced_empty = False      # PX4's injected battery failure (BatterySimulator)
        self.reset()

    def set_open_circuit_voltage(self, volts: float) -> None:
        """Re-initialise the state of charge to the pack voltage `volts` at rest (ArduPilot
        SITL's SIM_BATT_VOLTAGE: "changing this parameter will re-initialize the state of
        charge of the battery based on this voltage")."""
        self.soc = soc_at_cell_v(volts / self.config.cells)
        self.volts = self.config.cells * cell_ocv_v(self.soc)

    def reset(self, soc: float | None = None) -> None:
        c = self.config
        self.soc = c.initial_soc if soc is None else min(1.0, max(0.0, soc))
        self._consumed_mah = 0.0
        self.amps = 0.0
        self.volts = c.cells * cell_ocv_v(self.soc)

    def power_w(self, motor_w_rad_s: tuple) -> float:
        """Electrical power the pack must deliver for these rotor speeds [W]."""
        shaft = 0.0
        for w in motor_w_rad_s:
            w = abs(w) if math.isfinite(w) else 0.0
            shaft += self.d * w * w * w
        return shaft / self.config.efficiency + self.config.avionics_w

    def step(self, motor_w_rad_s: tuple, dt_s: float) -> tuple[float, float]:
        """Draw power for dt_s at these rotor speeds [rad/s]; returns (volts, amps)."""
        c = self.config
        e = c.cells * cell_ocv_v(self.soc)
        p = self.power_w(motor_w_rad_s)
        r = c.resistance_ohm
        if r <= 0.0:
            amps = p / e
        else:
            disc = e * e - 4.0 * r * p
            amps = (e - math.sqrt(disc)) / (2.0 * r) if disc > 0.0 else e / (2.0 * r)
        mah = amps * dt_s / 3.6
        self._consumed_mah += mah
        self.soc = max(0.0, self.soc - mah / c.capacity_mah)
        self.amps = amps
        self.volts = e - r * amps
        if self.forced_empty:          # PX4 BatterySimulator: empty cell voltage x cells
            self.volts = EMPTY_CELL_V * c.cells
        return self.volts, self.amps

    @property
    def voltage_v(self) -> float:
        """Terminal voltage after the last step [V]."""
        return self.volts

    @property
    def current_a(self) -> float:
        """Current drawn in the last step [A]."""
        return self.amps

    @property
    def consumed_mah(self) -> float:
        return self._consumed_mah

    @property
    def remaining_pct(self) -> float:
        return 100.0 * self.soc
