"""The headless step experiment behind `mavquad sim`: start at rest in hover, step the
setpoint at t = 0, fly for a while, log at 100 Hz and summarise each degree of freedom."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

from firmware_sim import frames
from firmware_sim.airframe import TABLE_3_1, Airframe
from firmware_sim.firmware import FixedSetpoint
from firmware_sim.types import PositionSetpoint

from mavquad.host.clock import LockstepClock, RealTimeClock, prepare_realtime
from mavquad.io.flight_log import FlightLog
from mavquad.experiments.metrics import StepMetrics, step_metrics
from mavquad.sim.fault_plan import AnyFault, FaultPlan, sensor_faults
from mavquad.sim.plant import PlantConfig, hover_state
from mavquad.host.scheduler import Scheduler
from mavquad.sim.batch import LOG_RATE_HZ      # 100 Hz: one log rate for one vehicle and a batch
from mavquad.sim.vehicle import build_vehicle

SETTLE_S = 3.0      # realistic sensors: hold the start point this long before the step
BOOT_S = 1.5        # ... of which held at rest (booting)
DIVERGENCE_CHECK_US = 10_000
DOFS = (("north", "north_m", False), ("east", "east_m", False), ("down", "down_m", False),
        ("roll", "roll_rad", True), ("pitch", "pitch_rad", True), ("yaw", "yaw_rad", True))


@dataclass
class StepResult:
    log: FlightLog
    metrics: dict[str, StepMetrics]
    peak_motor_fraction: float        # max rotor speed / limit over the run
    saturated_fraction: float         # share of samples with a rotor at its limit
    final_ned: tuple[float, float, float]
    diverged: bool
    overruns: int = 0
    lateness_us: list = field(default_factory=list)
    vehicle: object = None            # as the run left it (its sensors, its firmware's estimator)


def run_step(to_ned: tuple[float, float, float], to_yaw_rad: float = 0.0, *,
             from_ned: tuple[float, float, float] = (0.0, 0.0, -10.0), duration_s: float = 5.0,
             gains: str = "tuned", model: str = "full", speed: float | None = None, seed: int = 0,
             airframe: Airframe = TABLE_3_1, plant_config: PlantConfig | None = None,
             params_override: dict | None = None, faults: Sequence[AnyFault] = (),
             sensors: str = "ideal") -> StepResult:
    """Fly the step; speed None = as fast as possible, else paced at speed x real time.
    faults: motor and sensor faults at vehicle times from the step, the log's t = 0
    (mavquad/sim/fault_plan.py); sensor faults need realistic sensors (ValueError).
    sensors "realistic": the cascade flies on the estimator, which first boots and settles
    for SETTLE_S at the start point (settle(); the log's t = 0 is the step)."""
    if sensors != "realistic" and sensor_faults(faults):
        raise ValueError("sensor faults need realistic sensors: ideal ones have nothing to fail")
    x, y, z = frames.paper_from_ned(*to_ned)
    sp = PositionSetpoint(x_m=x, y_m=y, z_m=z, psi_rad=frames.paper_yaw_from_ned(to_yaw_rad))
    x0, y0, z0 = frames.paper_from_ned(*from_ned)
    source = FixedSetpoint(PositionSetpoint(x_m=x0, y_m=y0, z_m=z0, psi_rad=0.0)
                           if sensors == "realistic" else sp)
    vehicle = build_vehicle(source, preset=gains, model=model, airframe=airframe,
                            seed=seed, plant_config=plant_config, sensors=sensors)
    if params_override:
        vehicle.params.update(params_override)
    vehicle.plant.reset(hover_state(x0, y0, z0), on_ground=False)
    t0_us = 0
    if sensors == "realistic":
        settle(vehicle, hover_state(x0, y0, z0))
        t0_us = vehicle.t_us
        source.setpoint = sp
    clock = LockstepClock() if speed is None else RealTimeClock(speed, period_us=vehicle.period_us)
    if speed is not None:
        prepare_realtime()
    log = FlightLog()
    sched = Scheduler(vehicle, clock)
    sched.every(LOG_RATE_HZ, lambda t: log.record(t - t0_us, vehicle))
    if faults:                        # checked at 1 kHz: a fault lands on its physics tick
        plan = FaultPlan(faults, vehicle.plant, vehicle.sensors)
        sched.every(vehicle.physics_hz, lambda t: plan.due(t - t0_us))
    end_us = t0_us + int(round(duration_s * 1e6))
    diverged = False

    def blown_up() -> bool:     # stop a run whose state left any sane range
        nonlocal diverged
        if vehicle.t_us % DIVERGENCE_CHECK_US:    # at 100 Hz: reading the state every
            return False                          # tick would integrate every tick (plant.py)
        s = vehicle.plant.state
        diverged = not all(math.isfinite(v) for v in s) or abs(s[0] - x) > 1e4 or abs(s[1] - y) > 1e4
        return diverged

    sched.run_until(end_us, should_stop=blown_up)
    return _summarise(log, to_ned, to_yaw_rad, vehicle, diverged, clock, from_ned)


def settle(vehicle, state: tuple, boot_s: float = BOOT_S, settle_s: float = SETTLE_S) -> None:
    """Before a step on realistic sensors: the vehicle boots held at rest at `state` for
    boot_s (as a real one boots on the ground: the start-up gyro calibration needs it
    still, and the estimator aligns), then flies free holding the start point until
    settle_s (the GPS is used from about 1.1 s)."""
    while vehicle.t_us < boot_s * 1e6:
        vehicle.step()
        vehicle.plant.reset(state, on_ground=False)
    while vehicle.t_us < settle_s * 1e6:
        vehicle.step()


def _summarise(log, to_ned, to_yaw_rad, vehicle, diverged, clock, from_ned) -> StepResult:
    t = log.column("t_s")
    targets = {"north_m": to_ned[0], "east_m": to_ned[1], "down_m": to_ned[2],
               "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": to_yaw_rad}
    # measured from the commanded start (hover at from_ned, level, yaw 0), not the first
    # logged value: on realistic sensors that one is the hover noise's
    starts = {"north_m": from_ned[0], "east_m": from_ned[1], "down_m": from_ned[2],
              "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0}
    metrics = {name: step_metrics(t, log.column(col), targets[col], angle=angle, start=starts[col])
               for name, col, angle in DOFS}
    w_max = vehicle.plant.w_max
    peaks = [max(row[13:17]) / w_max for row in log.rows]
    s = vehicle.plant.state
    lateness = list(getattr(clock, "lateness_us", []))
    return StepResult(log, metrics, max(peaks), sum(p >= 0.999 for p in peaks) / len(peaks),
                      frames.ned_from_paper(s[0], s[1], s[2]), diverged,
                      getattr(clock, "overruns", 0), lateness, vehicle)


def format_summary(result: StepResult) -> str:
    lines = [f"{'dof':<6} {'step':>9} {'rise s':>7} {'settle s':>9} {'overshoot %':>12} "
             f"{'ss error':>10}"]
    for name, col, angle in DOFS:
        m = result.metrics[name]
        unit, k = ("deg", math.degrees(1.0)) if angle else ("m", 1.0)
        lines.append(f"{name:<6} {m.step * k:>7.3f}{unit:<2} {_f(m.rise_time_s):>7} "
                     f"{_f(m.settling_time_s, 'never'):>9} {_f(m.overshoot_pct, '-', 1):>12} "
                     f"{m.steady_state_error * k:>8.4f}{unit}")
    lines.append(f"peak motor speed {100 * result.peak_motor_fraction:.1f} % of limit; "
                 f"at the limit {100 * result.saturated_fraction:.1f} % of the time")
    if result.diverged:
        lines.append("DIVERGED: the run was stopped")
    return "\n".join(lines)


def _f(v: float, nan: str = "-", digits: int = 3) -> str:
    return nan if math.isnan(v) else f"{v:.{digits}f}"
