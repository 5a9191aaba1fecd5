"""One vehicle: the plant and a flight controller, stepped together on the physics tick.

Data flow of one tick (README, Design): sensor sample at t -> controller.update(sample, t)
-> motor command -> plant.step(command, dt) -> t + dt.  Nothing else crosses the seam.
The controller is anything with `update(sample, t_us)` and `next_due_us`
(firmware_sim.firmware.FlightController): the Autopilot `mavquad run` builds
(`controller=`), or, by default, a bare Firmware on a setpoint source (`mavquad sim`, the
paper's experiments, most tests), which is then also `vehicle.firmware`.
"""
from __future__ import annotations

import math

import numpy as np

from firmware_sim.airframe import TABLE_3_1, Airframe
from firmware_sim.firmware import Firmware, FlightController, SetpointSource
from firmware_sim.control.gains import PRESETS
from firmware_sim.commander.param_defs import with_profile_defaults
from firmware_sim.control.param_table import CASCADE_PARAMS
from firmware_sim.params import ParamStore
from firmware_sim.rate_group import period_us, validate_rates
from firmware_sim.types import SensorSample

from mavquad.sim.plant import Plant, PlantConfig
from mavquad.sim.sensors import SENSOR_MODES, SensorSuite, sensor_config_from_params
from mavquad.sim.sensors.params import SENSOR_PARAMS

DEFAULT_PHYSICS_HZ = 1000
# where a vehicle built without a home is (PX4 SITL's Zurich home; mavquad run's default):
# the GPS and the barometer need a place on Earth
DEFAULT_ORIGIN = (47.397742, 8.545594, 488.0)
BATTERY_PERIOD_US = 10_000   # the battery's state changes over minutes: update at 100 Hz


class Vehicle:
    def __init__(self, params: ParamStore, plant: Plant, setpoint_source: SetpointSource | None = None,
                 physics_hz: int = DEFAULT_PHYSICS_HZ, battery=None, *,
                 controller: FlightController | None = None, sensors: SensorSuite | None = None):
        """Without `controller`, a Firmware on `setpoint_source` is built (`firmware`);
        with one (e.g. firmware_sim.autopilot.Autopilot), it is stepped as it is and
        `firmware` is None (reach the cascade through the controller).
        sensors: None for ideal sensors (the sample carries the true state), else the
        suite whose readings the sample carries (the firmware's estimator flies on them)."""
        validate_rates(physics_hz, params["ATT_RATE_HZ"], params["POS_RATE_HZ"])
        self.params = params
        self.plant = plant
        self.sensors = sensors
        if controller is None:
            origin = sensors.origin if sensors is not None else None
            self.firmware: Firmware | None = Firmware(params, setpoint_source, origin=origin)
            controller = self.firmware
        elif setpoint_source is not None:
            raise ValueError("give a setpoint source or a controller, not both")
        else:
            self.firmware = None
        self.controller: FlightController = controller
        self.physics_hz = physics_hz
        self.period_us = period_us(physics_hz)
        self.dt_s = self.period_us / 1e6
        self.battery = battery
        self._battery_due_us = 0
        self.t_us = 0
        self.motor_command = controller.motor_command
        self._due_us = controller.next_due_us     # moves only in update(): read after it

    def sample(self) -> SensorSample:
        if self.battery is not None:
            volts, amps = self.battery.voltage_v, self.battery.current_a
        else:
            volts = amps = math.nan
        sensors = self.sensors
        if sensors is not None:
            volts, amps = sensors.battery(volts, amps)
            return SensorSample(self.t_us, None, self.plant.on_ground, volts, amps,
                                sensors.read(self.t_us, self.plant))
        return SensorSample(self.t_us, self.plant.estimate(), self.plant.on_ground, volts, amps)

    def control(self) -> None:
        """First half of a tick: the controller reads the sample at t and commands the
        motors (skipped while none of its rate groups is due: the ESCs hold the last command)."""
        if self.t_us >= self._due_us:
            controller = self.controller
            self.motor_command = controller.update(self.sample(), self.t_us)
            self._due_us = controller.next_due_us

    def advance(self) -> None:
        """Second half: the plant flies the command for one period; t moves on."""
        self.plant.step(self.motor_command, self.dt_s)
        self.after_physics()

    def after_physics(self) -> None:
        """The end of a tick once the plant has stepped (here, or with a fleet's batch,
        mavquad.sim.fleet_physics): the battery drains, t moves on."""
        if self.battery is not None and self.t_us >= self._battery_due_us:
            # drained at 100 Hz for the 10 ms ahead at this tick's rotor speeds (the
            # power follows the 400 Hz motor commands; over 10 ms the difference is far
            # below the pack model's accuracy)
            self._battery_due_us = self.t_us + BATTERY_PERIOD_US
            self.battery.step(self.plant.rotor_w, BATTERY_PERIOD_US / 1e6)
        self.t_us += self.period_us

    def step(self) -> None:
        """One physics tick: control(), then advance() (written out: the 1 kHz path)."""
        if self.t_us >= self._due_us:
            self.control()
        self.plant.step(self.motor_command, self.dt_s)
        if self.battery is not None and self.t_us >= self._battery_due_us:
            self.after_physics()
        else:
            self.t_us += self.period_us


def cascade_params(preset: str = "tuned", profile: str | None = None) -> ParamStore:
    """A parameter store with the cascade's table and a gain preset applied; `profile`: at
    that profile's defaults (commander/param_defs.py PROFILE_DEFAULTS, e.g. the tilt limit)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown gain set {preset!r}; choose from {', '.join(PRESETS)}")
    store = ParamStore(with_profile_defaults(CASCADE_PARAMS, profile) if profile else CASCADE_PARAMS)
    store.update(PRESETS[preset])
    return store


def build_vehicle(setpoint_source: SetpointSource | None, *, preset: str = "tuned",
                  model: str = "full", airframe: Airframe = TABLE_3_1, seed: int = 0,
                  physics_hz: int = DEFAULT_PHYSICS_HZ, plant_config: PlantConfig | None = None,
                  params: ParamStore | None = None, sensors: str = "ideal",
                  origin: tuple[float, float, float] = DEFAULT_ORIGIN) -> Vehicle:
    """Firmware + plant; the plant's airframe may differ from the firmware's belief.
    sensors: "ideal" (the cascade flies on the true state) or "realistic" (the sensor
    models at their SIM_* defaults or `params`' values, seeded by `seed`, and the firmware's
    estimator)."""
    params = params if params is not None else cascade_params(preset)
    config = plant_config if plant_config is not None else PlantConfig(model=model)
    plant = Plant(airframe, config, np.random.default_rng(seed))
    suite = build_sensors(params, sensors, seed, origin, physics_hz)
    return Vehicle(params, plant, setpoint_source, physics_hz, sensors=suite)


def build_sensors(params: ParamStore, mode: str, seed: int, origin, physics_hz: int = DEFAULT_PHYSICS_HZ
                  ) -> SensorSuite | None:
    """The sensor suite of a mode ("ideal": None), its SIM_* parameters added to `params`
    if missing and bound (a change applies at once)."""
    if mode not in SENSOR_MODES:
        raise ValueError(f"sensors must be one of {', '.join(SENSOR_MODES)}, got {mode!r}")
    if "SIM_SENSORS" not in params:
        params.add(SENSOR_PARAMS)
    if mode == "ideal":
        return None
    suite = SensorSuite(sensor_config_from_params(params, physics_hz), seed, origin)
    params.subscribe(lambda name, _v: suite.configure(sensor_config_from_params(params, physics_hz))
                     if name.startswith("SIM_") else None)
    return suite
