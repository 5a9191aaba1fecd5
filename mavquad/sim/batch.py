"""The batch simulator: N vehicles at once in numpy (the public API for Monte Carlo runs and
the gain tuner).

The single vehicle's own functions, written once against an array namespace and called
here with numpy arrays (every state element an array over vehicles): the model
(mavquad.sim.model), the plant's rotor and ground rules (mavquad.sim.plant) and the
cascade (firmware_sim.control.batch_cascade); on the same schedule as
mavquad.sim.vehicle.Vehicle: physics every tick, the attitude and position groups of
firmware_sim.rate_group on vehicle time, the 100 Hz log taken between control and physics
like mavquad.sim's scheduler.  A batch vehicle follows its single-vehicle twin to the bit
(tests/test_batch.py asserts 1e-9 relative over 10 s).

Per vehicle: airframe (the plant's truth), every cascade parameter (gains, limits, the
airframe the firmware believes), setpoint and start.  Common to the batch: the model
(eq. 36 or eq. 39), the loop rates and the wind (constant; no turbulence in the batch).
A vehicle whose state leaves any sane range is flagged `diverged`; it keeps flying (NaN in
one element never touches another), and its log past that point is meaningless.

The step experiment for N vehicles (run_steps, its metrics) is
mavquad/experiments/batch_steps.py:
    afs = [TABLE_3_1.scaled(mass=m) for m in rng.uniform(0.8, 1.2, 500)]
    r = run_steps((1, 1, -11), math.radians(30), airframes=afs, duration_s=5)
    r.metrics()["north"].settling_time_s     # one figure per vehicle
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from firmware_sim.airframe import TABLE_3_1, Airframe
from firmware_sim.control.batch_cascade import BatchCascade, wrap_pi
from firmware_sim.control.gains import PRESETS
from firmware_sim.control.param_table import CASCADE_PARAMS
from firmware_sim.params import ParamError, ParamStore
from firmware_sim.rate_group import RateGroup, period_us, validate_rates
from firmware_sim.xp import NUMPY

from mavquad.sim.model import MODELS, ModelConstants, rotor_inputs
from mavquad.sim.plant import crashes, ground_contact, hover_state, rotor_speeds, stays_put

DIVERGED_DISTANCE_M = 1e4       # as mavquad.sim: a run this far off is stopped


LOG_RATE_HZ = 100            # the default log rate, as `mavquad sim`'s flight log


def batch_params(n: int, preset: str = "tuned", overrides: Mapping[str, object] | None = None
                 ) -> dict[str, np.ndarray]:
    """Every cascade parameter as an array of n values: the table's defaults, the gain
    preset, then `overrides` (a scalar for all vehicles or n values each), range-checked
    against the parameter table."""
    if preset not in PRESETS:
        raise ValueError(f"unknown gain set {preset!r}; choose from {', '.join(PRESETS)}")
    store = ParamStore(CASCADE_PARAMS)
    store.update(PRESETS[preset])
    out = {name: np.full(n, v) for name, v in store.as_dict().items()}
    for name, value in (overrides or {}).items():
        if name not in store:
            raise ParamError(f"unknown parameter {name!r}")
        arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
        d = store.definition(name)
        for v in np.unique(arr):
            reason = d.check(float(v))
            if reason is not None:
                raise ParamError(reason)
        out[name] = arr
    return out


def _constants(afs: Sequence[Airframe]) -> ModelConstants:
    """Per-vehicle constants; a constant shared by the whole batch stays a Python float
    (the same IEEE operations, fewer array operations: (I_y - I_z) is then one float)."""
    def col(attr):
        values = [float(getattr(a, attr)) for a in afs]
        return values[0] if len(set(values)) == 1 else np.array(values)
    return ModelConstants(col("mass_kg"), col("b_n_s2"), col("d_nm_s2"), col("arm_m"),
                          col("ixx_kg_m2"), col("iyy_kg_m2"), col("izz_kg_m2"),
                          col("rotor_inertia_kg_m2"), col("kd_x_n_s_m"), col("kd_y_n_s_m"),
                          col("kd_z_n_s_m"))


class BatchPlant:
    """mavquad.sim.plant.Plant for N vehicles (rotors clipped, optional lag, ground, wind): the
    plant's own rotor_speeds, stays_put and ground_contact with xp=numpy."""

    def __init__(self, airframes: Sequence[Airframe], model: str = "full",
                 wind_xyz_m_s=(0.0, 0.0, 0.0), dt_s: float = 1e-3, rotor_limits: bool = True):
        if model not in MODELS:
            raise ValueError(f"model must be one of {sorted(MODELS)}, got {model!r}")
        self.n = len(airframes)
        self.airframes = list(airframes)
        self.c = _constants(self.airframes)
        self.deriv = MODELS[model]
        self.wind = tuple(wind_xyz_m_s)
        self.dt_s = dt_s
        # rotor_limits False: the idealised plant of the Simulink reading (docs/PAPER.md),
        # eq. 38 fed the commanded w^2 as it is -- negative (a rotor pushing down) or beyond
        # the motor limit -- with no lag; rotor_w then logs sign(w^2) sqrt(|w^2|).
        self.rotor_limits = rotor_limits
        self.hover_w_sq = np.array([a.hover_w_sq for a in self.airframes])
        self.w_sq_max = np.array([a.max_w_sq for a in self.airframes])
        self.w_max = np.sqrt(self.w_sq_max)
        tau = np.array([a.motor_tau_s for a in self.airframes])
        self.lagged = tau > 0.0
        self.any_lag = bool(self.lagged.any())
        # math.exp, as the scalar plant computes it each step (dt is fixed here)
        self.lag_a = np.array([math.exp(-dt_s / t) if t > 0.0 else 0.0 for t in tau])
        self.weight_n = np.broadcast_to(self.c.mass_kg * self.c.g, (self.n,))
        # crash detection (a fleet's plants: mavquad.sim.fleet_physics); None = off (the
        # experiments' batch simulator): per vehicle, the limits of Plant.crash_limits
        self.crash_speed_m_s = None
        self.cos_crash_tilt = None
        self.crashed_now = None            # after a step: who touched down in a crash

    def reset(self, state, on_ground=None) -> None:
        """state: 12 rows (arrays over vehicles) [paper frame]; rotors at hover (airborne)
        or stopped (on the ground), as Plant.reset."""
        self.state = np.array([np.broadcast_to(np.asarray(v, dtype=float), (self.n,))
                               for v in state])
        self.on_ground = (np.zeros(self.n, dtype=bool) if on_ground is None
                          else np.broadcast_to(np.asarray(on_ground, dtype=bool), (self.n,)).copy())
        w = np.where(self.on_ground, 0.0, np.sqrt(self.hover_w_sq))
        self.rotor_w = (w, w, w, w)
        self.peak_w = w.copy()            # the unlimited plant's peak |rotor speed| [rad/s]
        self._cmd = None
        self._new_command = False
        self.inputs = rotor_inputs(*self.rotor_w, self.c)

    def set_command(self, cmd) -> None:
        """The motor command (w1..w4 squared, arrays over vehicles), held until the next."""
        self._cmd = tuple(cmd)
        self._new_command = True

    def step(self) -> None:
        """Plant.step for every vehicle (the same rotor and ground functions, xp=numpy)."""
        if self._cmd is not None and not self.rotor_limits and self._new_command:
            q = [np.where(np.isnan(v), 0.0, v) for v in self._cmd]        # NaN: stopped
            self.rotor_w = tuple(np.sign(v) * np.sqrt(np.abs(v)) for v in q)
            self.inputs = rotor_inputs_sq(*q, self.c)
            # every command counts (a derivative kick lasts milliseconds, under the log's 10)
            self.peak_w = np.maximum(self.peak_w, np.max(np.abs(self.rotor_w), axis=0))
        elif self._cmd is not None and (self.any_lag or self._new_command):
            # ideal rotors: speeds, hence inputs, change with the command only
            self.rotor_w = rotor_speeds(self._cmd, self.rotor_w, self.w_sq_max, self.lag_a,
                                        self.lagged, NUMPY)
            self.inputs = rotor_inputs(*self.rotor_w, self.c)
        self._new_command = False
        self.crashed_now = None
        u, s = self.inputs, self.state
        grounded = None
        if self.on_ground.any():
            grounded = self.on_ground & stays_put(u[0], self.weight_n)   # resting: stays put
            self.on_ground = grounded
            if grounded.all():     # every vehicle rests (a landed fleet): nothing moves
                return
        new = rk4_stacked(self.deriv, s, self.dt_s, u, self.c, self.wind, np)
        if (new[2] <= 0.0).any():      # else ground_contact changes nothing
            if self.crash_speed_m_s is not None:
                hit = (new[2] <= 0.0) & ~self.on_ground
                if grounded is not None:
                    hit &= ~grounded
                crash = hit & crashes(new[5], np.cos(new[6]) * np.cos(new[7]),
                                      self.crash_speed_m_s, self.cos_crash_tilt)
                if crash.any():        # the fleet puts these on their sides (Plant.crash)
                    self.crashed_now = (crash, new[:, crash].copy())
            rows, touch = ground_contact(new, NUMPY)
            new = np.array(rows)
            self.on_ground = self.on_ground | touch
        if grounded is not None:
            new[:, grounded] = s[:, grounded]
        self.state = new


def rotor_inputs_sq(q1, q2, q3, q4, c: ModelConstants):
    """eq. 38 (and 29) from signed w^2 [rad^2/s^2]: the unlimited plant's rotor_inputs."""
    w = [np.sign(q) * np.sqrt(np.abs(q)) for q in (q1, q2, q3, q4)]
    return (c.b * (q1 + q2 + q3 + q4), c.arm_m * c.b * (q4 - q2), c.arm_m * c.b * (q3 - q1),
            c.d * (-q1 + q2 - q3 + q4), -w[0] + w[1] - w[2] + w[3])


def rk4_stacked(f, s, dt, *args):
    """mavquad.sim.model.rk4_step on a stacked (12, N) state: the same operations element by
    element, with the same derivative function f, on whole (9, N) blocks: as rk4_step, the
    stages carry the start position (the derivative does not depend on it) and the
    position's derivative is the stage's velocity, so only rows 3-11 are stepped per stage
    (3 numpy calls a stage)."""
    h2 = 0.5 * dt
    p0, p1, p2 = s[0], s[1], s[2]
    v = s[3:]                                   # velocity, attitude, rates: (9, N)
    a = np.array(f(s, *args)[3:])
    sb = v + h2 * a
    b = np.array(f((p0, p1, p2, *sb), *args)[3:])
    sc = v + h2 * b
    c = np.array(f((p0, p1, p2, *sc), *args)[3:])
    sd = v + dt * c
    d = np.array(f((p0, p1, p2, *sd), *args)[3:])
    h6 = dt / 6.0
    out = np.empty_like(s)
    # in place, in the order the expressions below would evaluate (the same bits, fewer
    # temporaries): out[3:] = v + h6 * (a + 2 (b + c) + d)
    b += c
    b *= 2.0
    b += a
    b += d
    b *= h6
    np.add(v, b, out=out[3:])
    # position: its derivative at the four stages is the velocity of the stage's state:
    # out[:3] = s[:3] + h6 * (v[:3] + 2 (sb[:3] + sc[:3]) + sd[:3])
    p = sb[:3]
    p += sc[:3]
    p *= 2.0
    p += v[:3]
    p += sd[:3]
    p *= h6
    np.add(s[:3], p, out=out[:3])
    return out


@dataclass
class BatchLog:
    """Samples at the log rate: t_s (T,), state (T, 12, N) [paper frame], rotor_w (T, 4, N),
    setpoint (4, N) [paper frame x, y, z, psi], attitude setpoint (T, 2, N) (phi, theta)."""
    t_s: np.ndarray
    state: np.ndarray
    rotor_w: np.ndarray
    attitude_sp: np.ndarray
    setpoint: np.ndarray

    def column(self, name: str) -> np.ndarray:
        """A mavquad.flight_log column (NED/FRD names) as a (T, N) array."""
        s = self.state
        paper = {"north_m": s[:, 0], "east_m": -s[:, 1], "down_m": -s[:, 2],
                 "vn_m_s": s[:, 3], "ve_m_s": -s[:, 4], "vd_m_s": -s[:, 5],
                 "roll_rad": s[:, 6], "pitch_rad": -s[:, 7], "yaw_rad": wrap_pi(-s[:, 8]),
                 "p_rad_s": s[:, 9], "q_rad_s": -s[:, 10], "r_rad_s": -s[:, 11],
                 "roll_sp_rad": self.attitude_sp[:, 0], "pitch_sp_rad": -self.attitude_sp[:, 1]}
        if name in paper:
            return paper[name]
        if name.startswith("w") and name.endswith("_rad_s"):
            return self.rotor_w[:, int(name[1]) - 1]
        if name == "t_s":
            return np.repeat(self.t_s[:, None], s.shape[2], axis=1)
        raise KeyError(name)


class BatchSim:
    """N vehicles: plant + cascade on the Vehicle's schedule, holding position setpoints."""

    def __init__(self, airframes: Sequence[Airframe] | Airframe, params: Mapping[str, object],
                 *, n: int | None = None, model: str = "full", physics_hz: int = 1000,
                 wind_xyz_m_s=(0.0, 0.0, 0.0), rotor_limits: bool = True):
        if isinstance(airframes, Airframe):
            if n is None:
                raise ValueError("give n with a single airframe")
            airframes = [airframes] * n
        self.n = len(airframes)
        att_hz, pos_hz = _common_rate(params, "ATT_RATE_HZ"), _common_rate(params, "POS_RATE_HZ")
        validate_rates(physics_hz, att_hz, pos_hz)
        self.period_us = period_us(physics_hz)
        self.plant = BatchPlant(airframes, model, wind_xyz_m_s, self.period_us / 1e6,
                                rotor_limits)
        self.cascade = BatchCascade(params, self.n)
        self.position_group = RateGroup(pos_hz)
        self.attitude_group = RateGroup(att_hz)
        self.t_us = 0
        self.setpoint = None
        self.diverged = np.zeros(self.n, dtype=bool)

    def start(self, state, setpoint) -> None:
        """state: 12 rows [paper frame]; setpoint (x, y, z, psi) rows, finite [paper frame]."""
        sp = tuple(np.broadcast_to(np.asarray(v, dtype=float), (self.n,)).copy() for v in setpoint)
        if len(sp) != 4 or not all(np.isfinite(v).all() for v in sp):
            raise ValueError("the batch tracks finite position and heading setpoints (x, y, z, psi)")
        self.setpoint = sp
        self.plant.reset(state)
        self.cascade.reset()

    def tick(self) -> bool:
        """One physics tick; True when the attitude loop ran (the motor command changed)."""
        t, state = self.t_us, self.plant.state
        dt_pos = self.position_group.due(t)
        if dt_pos:
            self.cascade.position_step(state, self.setpoint, dt_pos)
        dt_att = self.attitude_group.due(t)
        ran = bool(dt_att)
        if ran:
            self.plant.set_command(self.cascade.attitude_step(state, dt_att))
        return ran

    def run(self, duration_s: float, log_hz: int | None = LOG_RATE_HZ) -> BatchLog | None:
        end_us = self.t_us + int(round(duration_s * 1e6))
        log_group = RateGroup(log_hz, self.t_us) if log_hz else None
        n_log = -(-(end_us - self.t_us) // period_us(log_hz)) if log_hz else 0
        states = np.empty((n_log, 12, self.n))
        rotors = np.empty((n_log, 4, self.n))
        att_sp = np.empty((n_log, 2, self.n))
        times = np.empty(n_log)
        k = 0
        plant = self.plant
        with np.errstate(all="ignore"):
            while self.t_us < end_us:
                self.tick()
                if log_group is not None and log_group.due(self.t_us):
                    times[k] = self.t_us / 1e6
                    states[k] = plant.state
                    rotors[k] = plant.rotor_w
                    att_sp[k] = self.cascade.attitude_sp[:2]
                    self._check_divergence(plant.state)
                    k += 1
                plant.step()
                self.t_us += self.period_us
            self._check_divergence(plant.state)
        if log_group is None:
            return None
        return BatchLog(times[:k], states[:k], rotors[:k], att_sp[:k], np.array(self.setpoint[:4]))

    def _check_divergence(self, s) -> None:
        x, y = s[0], s[1]
        ok = np.ones(self.n, dtype=bool)
        for v in s:
            ok &= np.isfinite(v)
        ok &= (np.abs(x - self.setpoint[0]) <= DIVERGED_DISTANCE_M)
        ok &= (np.abs(y - self.setpoint[1]) <= DIVERGED_DISTANCE_M)
        self.diverged |= ~ok


def _common_rate(params: Mapping[str, object], name: str) -> int:
    values = np.unique(np.asarray(params[name], dtype=float))
    if len(values) != 1:
        raise ValueError(f"{name} must be the same for every vehicle of a batch")
    return int(values[0])


def benchmark(n_vehicles: int = 1000, seconds: float = 2.0, model: str = "full") -> float:
    """Vehicle-steps (physics ticks x vehicles) per wall second of the batch flying the
    standard step with the tuned gains for `seconds` of vehicle time, 100 Hz log included."""
    sim = BatchSim(TABLE_3_1, batch_params(n_vehicles), n=n_vehicles, model=model)
    sim.start(hover_state(0.0, 0.0, 10.0), (1.0, -1.0, 11.0, math.radians(-30.0)))
    t0 = time.perf_counter()
    sim.run(seconds)
    wall = time.perf_counter() - t0
    ticks = int(round(seconds * 1e6)) // sim.period_us
    return ticks * n_vehicles / wall
