"""The simulated sensors (issue 11): IMU, GNSS, barometer, magnetometer and the battery
monitor's noise, each a small seeded model of what its hardware reports (params.py has
their SIM_* parameters, suite.py the object the host reads).  They see the plant's true
state and return firmware_sim.types readings; the firmware's estimator turns those into the
estimate the cascade flies on.  Imports firmware_sim and mavquad.sim only."""
from mavquad.sim.sensors.params import SENSOR_MODES, SENSOR_PARAMS, SensorConfig, sensor_config_from_params
from mavquad.sim.sensors.suite import SensorSuite

__all__ = ["SENSOR_MODES", "SENSOR_PARAMS", "SensorConfig", "SensorSuite", "sensor_config_from_params"]
