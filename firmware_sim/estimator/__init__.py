"""The estimator (issue 11): attitude, velocity and position from the raw sensors, what the
cascade flies on in realistic mode (estimator.py; attitude.py the complementary attitude
filter, navigation.py the per-axis Kalman filters, params.py their parameters, status.py
what they say about themselves).  Flight-controller code: imports firmware_sim's top-level
modules only, never mavquad."""
from firmware_sim.estimator.estimator import Estimator
from firmware_sim.estimator.params import ESTIMATOR_PARAMS
from firmware_sim.estimator.status import NO_RESETS, NOT_STARTED, EstimatorStatus, PositionResets

__all__ = ["ESTIMATOR_PARAMS", "Estimator", "EstimatorStatus", "NO_RESETS", "NOT_STARTED", "PositionResets"]
