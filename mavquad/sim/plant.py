"""The simulated vehicle hardware: the eq. 36 / eq. 39 model (mavquad.sim.model) with rotors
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
- Motor faults: each rotor's thrust (and torque) scaled by `motor_gain` (1 healthy, 0 dead,
  0.5 a weak motor: ArduPilot SITL's SIM_ENGINE_MUL, PX4's injected "motor off"), applied
  to the commanded w^2 before the speed limit, so the mixer saturates as it would.
- Steps over a held input (PlantConfig.merge_held_steps, on by default): the rotor inputs change only
  when the flight controller commands (its attitude loop, 400 Hz), and the wind only with
  turbulence, so consecutive physics ticks with the same command and a constant wind are
  one RK4 step over their sum (at most MAX_MERGED_STEP_S), taken when the state is next
  read (`state`, `on_ground`), the command changes, or the sum reaches the limit.  The
  host's tick stays 1 ms (time stamps, the lockstep clock, fault times); what changes is
  the integrator's step: 2-3 ms instead of 1 ms, for RK4 on this model a difference far
  below what any test or sensor resolves (tests/test_plant.py measures it: README, Design),
  at 2.5 times fewer model evaluations.  With motor lag or turbulence every tick is a step.
- Crashes (`crash_limits`): touching the ground faster than a vertical speed, or tilted
  more than an angle, is a crash: the vehicle ends on its side (roll 90 deg towards where
  it leaned), at rest, its propellers broken (no thrust) until the next reset.  What the
  flight controller makes of it is its own business (the commander's crash check).

The rotor and ground rules are written once (rotor_speeds, stays_put, ground_contact)
against an array namespace (firmware_sim.xp): Plant runs their scalar form for one
vehicle, mavquad.sim.batch.BatchPlant their numpy form for N.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from firmware_sim.airframe import GRAVITY_M_S2, TABLE_3_1, Airframe
from firmware_sim.types import Estimate, MotorCommand
from firmware_sim.xp import scalar_form

from mavquad.sim.model import MODELS, constants_from_airframe, rk4_step, rotor_inputs

_TURB_BLOCK = 1024
# the longest RK4 step over a held input: the longest interval of the 400 Hz attitude loop
# on the 1 ms tick (its commands come 2 or 3 ms apart); PX4's gz worlds step 4 ms
MAX_MERGED_STEP_S = 0.003


@dataclass(frozen=True)
class PlantConfig:
    model: str = "full"                      # "full" (eq. 36) or "simplified" (eq. 39)
    wind_xyz_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)   # paper frame
    turbulence_sigma_m_s: float = 0.0        # per-axis standard deviation
    turbulence_tau_s: float = 2.0            # correlation time
    # one RK4 step over consecutive ticks with a held input (module docstring); False: a
    # step per tick, as mavquad.sim.batch.BatchPlant steps (tests compare the two)
    merge_held_steps: bool = True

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


def rotor_speeds(cmd, w_prev, w_sq_max, lag_a, lagged, xp):
    """The rotor speeds after one step [rad/s]: each commanded w^2 clipped to [0, w_sq_max]
    (NaN and negative count as 0) and reached at once, or, where `lagged`, through the
    first-order lag from w_prev (lag_a = exp(-dt / tau): the exact solution over the step)."""
    target = [xp.sqrt(xp.where(q > 0.0, xp.where(q > w_sq_max, w_sq_max, q), 0.0)) for q in cmd]
    if not xp.any(lagged):
        return tuple(target)
    return tuple([xp.where(lagged, t + (w - t) * lag_a, t) for t, w in zip(target, w_prev)])


def stays_put(thrust_n, weight_n):
    """A vehicle resting on the ground lifts off only when the thrust exceeds its weight."""
    return thrust_n <= weight_n


def ground_contact(s, xp):
    """The ground after an integration step: at or below z = 0 a vehicle is put on it, and
    one that was descending touches down: at rest and level (x, y, psi kept).
    s: the 12 state elements; returns (state, touched down)."""
    below = s[2] <= 0.0
    touch = below & (s[5] <= 0.0)
    z = xp.where(below, 0.0, s[2])
    vx, vy, vz, ph, th = (xp.where(touch, 0.0, v) for v in (s[3], s[4], s[5], s[6], s[7]))
    wx, wy, wz = (xp.where(touch, 0.0, v) for v in (s[9], s[10], s[11]))
    return (s[0], s[1], z, vx, vy, vz, ph, th, s[8], wx, wy, wz), touch


_rotor_speeds = scalar_form(rotor_speeds)
_ground_contact = scalar_form(ground_contact)
HEALTHY = (1.0, 1.0, 1.0, 1.0)


def crashes(vz_m_s, cos_tilt, crash_speed_m_s, cos_crash_tilt):
    """Whether a touchdown at vertical speed vz (up positive) with cos(tilt) =
    cos(phi) cos(theta) is a crash (floats or arrays)."""
    return (-vz_m_s > crash_speed_m_s) | (cos_tilt < cos_crash_tilt)


def crashed_state(s) -> tuple:
    """Where a crash leaves the vehicle: on the ground at (x, y), on its side (roll +-90 deg
    towards where it rolled, pitch 0, heading kept), at rest."""
    roll = math.copysign(0.5 * math.pi, s[6]) if s[6] != 0.0 else 0.5 * math.pi
    return (s[0], s[1], 0.0, 0.0, 0.0, 0.0, roll, 0.0, s[8], 0.0, 0.0, 0.0)


class Plant:
    def __init__(self, airframe: Airframe = TABLE_3_1, config: PlantConfig = PlantConfig(),
                 rng: np.random.Generator | None = None):
        self.revision = 0              # bumped by set_truth and reset (a fleet re-reads them)
        self._pending_s = 0.0          # time stepped but not yet integrated (a held input)
        self.set_truth(airframe, config)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._turb = [0.0, 0.0, 0.0]
        self._noise = np.zeros((0, 3))
        self._noise_i = 0
        self.motor_gain = HEALTHY
        self.crash_speed_m_s = math.inf         # crash_limits(): off until the host sets them
        self.cos_crash_tilt = -2.0
        self.crashed = False
        self.crash_reason: str | None = None
        self.reset(hover_state(), on_ground=False)

    # --- the state, integrated up to now when read ---------------------------------------
    @property
    def state(self) -> tuple:
        """(x, y, z, x', y', z', phi, theta, psi, w_x, w_y, w_z) now [paper frame, SI]."""
        if self._pending_s:
            self._integrate()
        return self._state

    @state.setter
    def state(self, state: tuple) -> None:
        self._pending_s = 0.0          # placed: what was pending is void
        self._state = state

    @property
    def on_ground(self) -> bool:
        if self._pending_s:
            self._integrate()
        return self._on_ground

    @on_ground.setter
    def on_ground(self, value: bool) -> None:
        if self._pending_s:
            self._integrate()
        self._on_ground = value

    def set_truth(self, airframe: Airframe, config: PlantConfig) -> None:
        """Change the simulated hardware (airframe, model, wind); the state is kept."""
        if self._pending_s:
            self._integrate()          # the time flown so far, on the old truth
        self.airframe = airframe
        self.config = config
        self.constants = constants_from_airframe(airframe)
        self._deriv = MODELS[config.model]
        self.w_sq_max = airframe.max_w_sq
        self.w_max = math.sqrt(self.w_sq_max)
        self._last_cmd = None          # rotor speeds are recomputed at the next step
        self.revision += 1

    def reset(self, state: tuple, on_ground: bool = False, rotor_w: tuple | None = None) -> None:
        """Place the vehicle. Rotors start at hover speed when airborne, stopped on the ground."""
        if len(state) != 12 or not all(math.isfinite(v) for v in state):
            raise ValueError("state must be 12 finite numbers")
        self.state = tuple(float(v) for v in state)
        self._on_ground = on_ground
        if rotor_w is None:
            w = 0.0 if on_ground else math.sqrt(self.airframe.hover_w_sq)
            rotor_w = (w, w, w, w)
        self.rotor_w = tuple(rotor_w)
        self.inputs = rotor_inputs(*self.rotor_w, self.constants)
        self._last_cmd = None
        self.crashed = False                   # a new vehicle, new propellers
        self.crash_reason = None
        self.revision += 1

    def set_motor_gain(self, gains: tuple) -> None:
        """Each rotor's thrust factor (motor faults); (1, 1, 1, 1) is healthy."""
        gains = tuple(float(g) for g in gains)
        if len(gains) != 4 or not all(0.0 <= g <= 1.0 for g in gains):
            raise ValueError("four motor gains in [0, 1]")
        if gains != self.motor_gain:
            if self._pending_s:
                self._integrate()      # the healthy motors flew until now
            self.motor_gain = HEALTHY if gains == HEALTHY else gains
            self._last_cmd = None
            self.revision += 1

    def crash_limits(self, speed_m_s: float, tilt_rad: float) -> None:
        """A touchdown faster than speed_m_s [m/s down] or tilted more than tilt_rad is a
        crash (inf / pi: never)."""
        self.crash_speed_m_s = float(speed_m_s)
        self.cos_crash_tilt = math.cos(tilt_rad) if tilt_rad < math.pi else -2.0
        self.revision += 1

    def crash(self, s: tuple, reason: str) -> None:
        """The vehicle hit the ground (state s at the contact): it lies on its side."""
        self.state = crashed_state(s)
        self._on_ground = True
        self.crashed = True
        self.crash_reason = reason
        self.rotor_w = (0.0, 0.0, 0.0, 0.0)
        self.inputs = rotor_inputs(*self.rotor_w, self.constants)
        self._last_cmd = None
        self.revision += 1

    def crash_reason_at(self, s: tuple) -> str | None:
        """Why touching the ground in state s is a crash, or None."""
        if -s[5] > self.crash_speed_m_s:
            return f"touchdown at {-s[5]:.1f} m/s"
        if math.cos(s[6]) * math.cos(s[7]) < self.cos_crash_tilt:
            return f"touchdown tilted {math.degrees(math.acos(max(-1.0, min(1.0, math.cos(s[6]) * math.cos(s[7]))))):.0f} deg"
        return None
    def assign(self, state: tuple, on_ground: bool, rotor_w: tuple) -> None:
        """The state a fleet's batch stepped this vehicle to (mavquad.sim.fleet_physics):
        not a reset (no revision bump, no checks); should this plant step alone next, it
        recomputes its rotor inputs from `rotor_w`."""
        self.state = state
        self._on_ground = on_ground
        self.rotor_w = rotor_w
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

    def step(self, cmd: MotorCommand, dt_s: float) -> None:
        """Advance by dt_s with the motor command held."""
        pending = self._pending_s
        if pending and cmd is self._last_cmd:
            # The common 1 kHz tick: the same command, in the air, a held interval open
            # (time is pending only while merging is allowed, airborne and not crashed;
            # whatever changes that integrates first and closes the interval).
            pending += dt_s
            self._pending_s = pending
            if pending >= MAX_MERGED_STEP_S - 1e-9:
                self._integrate()
            return
        if self.crashed:         # on its side, propellers broken: nothing moves
            return
        c = self.constants
        tau = self.airframe.motor_tau_s
        if cmd is not self._last_cmd or tau > 0.0:
            # Ideal motors reach a held command at once: recompute only when it changes
            # (the attitude loop runs at 400 Hz, the physics at 1 kHz).
            if self._pending_s:
                self._integrate()      # the held command's interval ends here
            lagged = tau > 0.0
            g = self.motor_gain
            flown = cmd if g is HEALTHY else tuple(q * k for q, k in zip(cmd, g))
            self.rotor_w = _rotor_speeds(flown, self.rotor_w, self.w_sq_max,
                                         math.exp(-dt_s / tau) if lagged else 0.0, lagged)
            self.inputs = rotor_inputs(*self.rotor_w, c)
            self._last_cmd = cmd
        u = self.inputs
        if self._on_ground:      # resting on the ground (nothing pending: set at an integration)
            if stays_put(u[0], c.mass_kg * c.g):
                return
            self._on_ground = False
        config = self.config
        if config.merge_held_steps and tau <= 0.0 and config.turbulence_sigma_m_s <= 0.0:
            pending = self._pending_s + dt_s
            self._pending_s = pending
            if pending >= MAX_MERGED_STEP_S - 1e-9:
                self._integrate()
            return
        self._advance(self._state, dt_s, self._wind(dt_s))

    def _integrate(self) -> None:
        """The pending held-input time as one RK4 step (constant wind: no turbulence)."""
        dt_s, self._pending_s = self._pending_s, 0.0
        self._advance(self._state, dt_s, self.config.wind_xyz_m_s)

    def _advance(self, state: tuple, dt_s: float, wind) -> None:
        s = rk4_step(self._deriv, state, dt_s, self.inputs, self.constants, wind, math)
        if s[2] <= 0.0:          # at or below the ground (else ground_contact changes nothing)
            reason = self.crash_reason_at(s)
            if reason is not None:
                self.crash(s, reason)
                return
            s, self._on_ground = _ground_contact(s)
        self._state = s

    def estimate(self) -> Estimate:
        """The true state as an Estimate (the sensors are ideal in this version)."""
        return Estimate(*self.state)

    @property
    def hover_w_rad_s(self) -> float:
        return math.sqrt(self.airframe.hover_w_sq)

    @property
    def weight_n(self) -> float:
        return self.airframe.mass_kg * GRAVITY_M_S2
