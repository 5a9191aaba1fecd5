"""The simulated vehicle hardware: the eq. 36 / eq. 39 model (mavquad.model) with rotors
(speed limit, optional first-order lag), ground contact and wind.  Paper frame, SI.

- Rotors: the commanded w^2 is clipped to [0, w_max^2] (w_max from the airframe's
  thrust-to-weight ratio); a NaN or negative command counts as 0, so NaN never reaches the
  physics. With motor_tau_s > 0 each rotor speed follows its command through a first-order
  lag, solved exactly over the step; rotor speeds are held over the RK4 step.
- Ground: the ground is the plane z = 0 (home altitude). A vehicle resting on it whose
  thrust does not exceed its weight stays put (no integration, no sinking, no bounce);
  touching down zeroes the velocity, the body rates, roll and pitch (it sits on its legs),
  and sets `on_ground`.
- Wind: a constant air-mass velocity plus seeded turbulence (an Ornstein-Uhlenbeck process
  per axis), acting through the drag K_D of eq. 13; the simplified model has no drag, so no
  wind.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from firmware_sim.airframe import GRAVITY_M_S2, TABLE_3_1, Airframe
from firmware_sim.types import Estimate, MotorCommand

from mavquad.sim.model import MODELS, constants_from_airframe, rk4_step, rotor_inputs

_TURB_BLOCK = 1024


@dataclass(frozen=True)
class PlantConfig:
    model: str = "full"                      # "full" (eq. 36) or "simplified" (eq. 39)
    wind_xyz_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)   # paper frame
    turbulence_sigma_m_s: float = 0.0        # per-axis standard deviation
    turbulence_tau_s: float = 2.0            # correlation time

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {sorted(MODELS)}, got {self.model!r}")
        if not all(math.isfinite(v) for v in self.wind_xyz_m_s):
            raise ValueError("wind must be finite")
        if not (self.turbulence_sigma_m_s >= 0 and self.turbulence_tau_s > 0):
            raise ValueError("turbulence sigma must be >= 0 and tau > 0")


def hover_state(x_m: float = 0.0, y_m: float = 0.0, z_m: float = 10.0, psi_rad: float = 0.0) -> tuple:
    """At rest, level, at the given position [paper frame]."""
    return (x_m, y_m, z_m, 0.0, 0.0, 0.0, 0.0, 0.0, psi_rad, 0.0, 0.0, 0.0)


class Plant:
    def __init__(self, airframe: Airframe = TABLE_3_1, config: PlantConfig = PlantConfig(),
                 rng: np.random.Generator | None = None):
        self.set_truth(airframe, config)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._turb = [0.0, 0.0, 0.0]
        self._noise = np.zeros((0, 3))
        self._noise_i = 0
        self.reset(hover_state(), on_ground=False)

    def set_truth(self, airframe: Airframe, config: PlantConfig) -> None:
        """Change the simulated hardware (airframe, model, wind); the state is kept."""
        self.airframe = airframe
        self.config = config
        self.constants = constants_from_airframe(airframe)
        self._deriv = MODELS[config.model]
        self.w_sq_max = airframe.max_w_sq
        self.w_max = math.sqrt(self.w_sq_max)
        self._last_cmd = None          # rotor speeds are recomputed at the next step

    def reset(self, state: tuple, on_ground: bool = False, rotor_w: tuple | None = None) -> None:
        """Place the vehicle. Rotors start at hover speed when airborne, stopped on the ground."""
        if len(state) != 12 or not all(math.isfinite(v) for v in state):
            raise ValueError("state must be 12 finite numbers")
        self.state = tuple(float(v) for v in state)
        self.on_ground = on_ground
        if rotor_w is None:
            w = 0.0 if on_ground else math.sqrt(self.airframe.hover_w_sq)
            rotor_w = (w, w, w, w)
        self.rotor_w = tuple(rotor_w)
        self.inputs = rotor_inputs(*self.rotor_w, self.constants)
        self._last_cmd = None

    def _wind(self, dt_s: float) -> tuple[float, float, float]:
        wx, wy, wz = self.config.wind_xyz_m_s
        sigma = self.config.turbulence_sigma_m_s
        if sigma <= 0.0:
            return (wx, wy, wz)
        if self._noise_i >= len(self._noise):   # draw in blocks: numpy per call is slow
            self._noise = self._rng.standard_normal((_TURB_BLOCK, 3))
            self._noise_i = 0
        n = self._noise[self._noise_i]
        self._noise_i += 1
        tau = self.config.turbulence_tau_s
        a = math.exp(-dt_s / tau)
        k = sigma * math.sqrt(1.0 - a * a)
        t = self._turb
        for i in range(3):
            t[i] = a * t[i] + k * float(n[i])
        return (wx + t[0], wy + t[1], wz + t[2])

    def _rotors(self, cmd: MotorCommand, dt_s: float) -> tuple:
        w_sq_max = self.w_sq_max
        target = []
        for q in cmd:
            if not q > 0.0:            # NaN, negative or zero
                q = 0.0
            elif q > w_sq_max:
                q = w_sq_max
            target.append(math.sqrt(q))
        tau = self.airframe.motor_tau_s
        if tau <= 0.0:
            return tuple(target)
        a = math.exp(-dt_s / tau)
        return tuple([t + (w - t) * a for t, w in zip(target, self.rotor_w)])

    def step(self, cmd: MotorCommand, dt_s: float) -> None:
        """Advance by dt_s with the motor command held."""
        c = self.constants
        if cmd is not self._last_cmd or self.airframe.motor_tau_s > 0.0:
            # Ideal motors reach a held command at once: recompute only when it changes
            # (the attitude loop runs at 400 Hz, the physics at 1 kHz).
            self.rotor_w = self._rotors(cmd, dt_s)
            self.inputs = rotor_inputs(*self.rotor_w, c)
            self._last_cmd = cmd
        u = self.inputs
        wind = self._wind(dt_s)
        s = self.state
        if self.on_ground:
            # Resting on the ground: lifts off only when the thrust exceeds the weight.
            if u[0] <= c.mass_kg * c.g:
                return
            self.on_ground = False
        s = rk4_step(self._deriv, s, dt_s, u, c, wind, math)
        if s[2] <= 0.0:
            if s[5] <= 0.0:      # touchdown: the legs stop it, it sits level
                s = (s[0], s[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, s[8], 0.0, 0.0, 0.0)
                self.on_ground = True
            else:
                s = s[:2] + (0.0,) + s[3:]
        self.state = s

    def estimate(self) -> Estimate:
        """The true state as an Estimate (the sensors are ideal in this version)."""
        return Estimate(*self.state)

    @property
    def hover_w_rad_s(self) -> float:
        return math.sqrt(self.airframe.hover_w_sq)

    @property
    def weight_n(self) -> float:
        return self.airframe.mass_kg * GRAVITY_M_S2
