"""The flight controller's top level: what would run on the board.

`Firmware.update(sample, t_us)` is called on every physics tick with the sensor sample;
it runs the position group (POS_RATE_HZ) and the attitude group (ATT_RATE_HZ) when due and
returns the motor command (held between attitude runs, as an ESC holds its last command).
The setpoint source (a fixed step for `mavquad sim`, the commander for `mavquad run`)
is asked at the position rate what to track.

FlightController is what a host steps on the physics tick: a bare Firmware (with a
FixedSetpoint, `mavquad sim` and the paper's experiments) or the whole Autopilot
(autopilot.py: firmware + commander + MAVLink, `mavquad run`).
"""
from __future__ import annotations

from typing import Protocol

from firmware_sim.control.cascade import Cascade
from firmware_sim.estimator import Estimator, EstimatorStatus, PositionResets
from firmware_sim.params import ParamStore
from firmware_sim.rate_group import RateGroup
from firmware_sim.types import AttitudeSetpoint, MotorCommand, PositionSetpoint, SensorSample

MOTORS_OFF = MotorCommand(0.0, 0.0, 0.0, 0.0)


class SetpointSource(Protocol):
    def update(self, sample: SensorSample, t_us: int) -> PositionSetpoint | AttitudeSetpoint | None:
        """What to track now; None = disarmed (motors stopped, integrators reset)."""


class FlightController(Protocol):
    """What a host steps each physics tick (mavquad.sim.vehicle.Vehicle)."""

    @property
    def next_due_us(self) -> int:
        """The next vehicle time [us] at which update() has work (before it, update()
        would return the held command).  It moves only in update(), so a host may read it
        once after each call."""

    @property
    def motor_command(self) -> MotorCommand:
        """The command last returned (motors off before the first update)."""

    def update(self, sample: SensorSample, t_us: int) -> MotorCommand:
        """The sensor sample at t_us in, rotor speeds squared [(rad/s)^2] out."""


class FixedSetpoint:
    """A constant setpoint (the step experiment of `mavquad sim`)."""

    def __init__(self, setpoint: PositionSetpoint | AttitudeSetpoint):
        self.setpoint = setpoint

    def update(self, sample: SensorSample, t_us: int) -> PositionSetpoint | AttitudeSetpoint:
        return self.setpoint


class Firmware:
    def __init__(self, params: ParamStore, setpoint_source: SetpointSource | None = None,
                 origin: tuple[float, float, float] | None = None, gps_height_fallback: bool = True):
        """origin: the local frame's origin (the boot position) [deg, deg, m AMSL], which the
        estimator needs to place GPS fixes; only samples with raw sensors use it.
        gps_height_fallback: the estimator fuses the GPS height while the barometer has
        failed (PX4's EKF2; ArduPilot's EKF3 does not: estimator.py)."""
        self.params = params
        self.origin = origin
        self.gps_height_fallback = gps_height_fallback
        self.estimator: Estimator | None = None      # built at the first raw sample
        self.cascade = Cascade(params)
        self.setpoint_source = setpoint_source
        self.position_group = RateGroup(params["POS_RATE_HZ"])
        self.attitude_group = RateGroup(params["ATT_RATE_HZ"])
        self.position_setpoint: PositionSetpoint | None = None
        self.attitude_setpoint: AttitudeSetpoint | None = None
        self.motor_command: MotorCommand = MOTORS_OFF
        self.last_sample: SensorSample | None = None     # with the estimate, as the cascade saw it
        self._active = False

    # --- what the commander reads of the cascade (no reaching into it) ------------------
    @property
    def hover_thrust_n(self) -> float:
        """U1 that carries the weight, in the mixer's units [N]."""
        return self.cascade.hover_thrust_n

    @property
    def max_thrust_n(self) -> float:
        """U1 with every motor at its limit, in the mixer's units [N]."""
        return self.cascade.max_thrust_n

    @property
    def motor_w_sq_max(self) -> float:
        """The motor limit the firmware believes [rad^2/s^2]."""
        return self.cascade.w_sq_max

    def reset_cascade(self) -> None:
        """Clear every integrator and filter (arming, lift-off, touchdown)."""
        self.cascade.reset()

    def reset_horizontal_integrators(self) -> None:
        """Clear the x/y position integrators (ALT_HOLD: they would tilt the sticks' zero)."""
        self.cascade.position.x.reset()
        self.cascade.position.y.reset()

    @property
    def next_due_us(self) -> int:
        """The next vehicle time at which update() has work to do; before it, update()
        returns the held command, so a host may skip the call (and the sample)."""
        a, b = self.position_group.next_due_us, self.attitude_group.next_due_us
        return a if a < b else b

    def estimator_status(self, t_us: int) -> EstimatorStatus | None:
        """The estimator's status now; None while the host hands the true state (ideal
        sensors): then everything the estimate has is valid."""
        return self.estimator.status(t_us) if self.estimator is not None else None

    def estimator_resets(self) -> PositionResets | None:
        """The estimator's position resets (counts and the last jump); None while the host
        hands the true state (ideal sensors): nothing ever resets then."""
        return self.estimator.position_resets if self.estimator is not None else None

    def update(self, sample: SensorSample, t_us: int) -> MotorCommand:
        raw = sample.raw
        if raw is not None:
            # realistic sensors: the estimator's solution is what everything downstream reads
            est = self.estimator
            if est is None:
                if self.origin is None:
                    raise ValueError("raw sensor samples need the firmware's origin (Firmware(origin=...))")
                est = self.estimator = Estimator(self.params, self.origin, self.gps_height_fallback)
            sample = SensorSample(sample.t_us, est.update(raw, t_us), sample.on_ground,
                                  sample.battery_v, sample.battery_a, raw)
        self.last_sample = sample
        dt_pos = self.position_group.due(t_us)
        if dt_pos:
            sp = self.setpoint_source.update(sample, t_us) if self.setpoint_source else None
            if sp is None:
                if self._active:
                    self.cascade.reset()
                self._active = False
                self.position_setpoint = self.attitude_setpoint = None
                self.motor_command = MOTORS_OFF
            else:
                self._active = True
                if isinstance(sp, PositionSetpoint):
                    self.position_setpoint = sp
                    self.attitude_setpoint = self.cascade.position_step(sample.estimate, sp, dt_pos)
                else:
                    self.position_setpoint = None
                    self.attitude_setpoint = sp
        dt_att = self.attitude_group.due(t_us)
        if dt_att and self._active and self.attitude_setpoint is not None:
            self.motor_command = self.cascade.attitude_step(sample.estimate, self.attitude_setpoint, dt_att)
        return self.motor_command
