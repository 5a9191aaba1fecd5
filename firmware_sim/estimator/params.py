"""The estimator's parameters.  The complementary filter's weights carry PX4's names
(attitude_estimator_q's ATT_W_ACC, ATT_W_MAG, ATT_W_GYRO_BIAS, same defaults); the rest are
mavquad's (EST_*), with the EKF parameter each stands for in the description.  The
defaults match the simulated sensors' defaults (mavquad/sim/sensors/params.py)."""
from __future__ import annotations

from firmware_sim.params import PARAM_TYPE_FLOAT as F, ParamDef

ESTIMATOR_PARAMS: list[ParamDef] = [
    ParamDef("ATT_W_ACC", F, 0.2, "1/s", 0.0, 1.0, "attitude: weight of the accelerometer (tilt) correction"),
    ParamDef("ATT_W_MAG", F, 0.1, "1/s", 0.0, 1.0, "attitude: weight of the magnetometer (heading) correction"),
    ParamDef("ATT_W_GYRO_BIAS", F, 0.1, "1/s", 0.0, 1.0, "attitude: gain of the gyro bias estimate"),
    ParamDef("EST_MAG_DEC", F, 3.5, "deg", -180.0, 180.0,
             "magnetic declination the estimator assumes (ArduPilot COMPASS_DEC, PX4 EKF2_MAG_DECL)"),
    ParamDef("EST_ACC_NSE", F, 0.1, "m/s/s", 0.01, 10.0,
             "process noise of the accelerometer in the velocity (EKF2_ACC_NOISE, EK3_ACC_P_NSE)"),
    ParamDef("EST_ABIAS_NSE", F, 0.01, "m/s^3", 0.0, 1.0,
             "process noise of the accelerometer bias (EKF2_ACC_B_NOISE, EK3_ABIAS_P_NSE)"),
    ParamDef("EST_GPS_P_NSE", F, 0.3, "m", 0.01, 50.0,
             "GPS horizontal position noise, 1-sigma; vertical 1.5x (EKF2_GPS_P_NOISE, EK3_POSNE_M_NSE)"),
    ParamDef("EST_GPS_V_NSE", F, 0.1, "m/s", 0.01, 10.0, "GPS velocity noise (EKF2_GPS_V_NOISE, EK3_VELNE_M_NSE)"),
    ParamDef("EST_GPS_DELAY", F, 100.0, "ms", 0.0, 500.0, "GPS measurement delay (EKF2_GPS_DELAY, GPS_DELAY_MS)"),
    ParamDef("EST_BARO_NSE", F, 0.2, "m", 0.01, 20.0, "barometer altitude noise (EKF2_BARO_NOISE, EK3_ALT_M_NSE)"),
    ParamDef("EST_NOAID_TOUT", F, 5.0, "s", 0.5, 60.0,
             "without GPS fusion for this long, position and velocity are invalid (EKF2_NOAID_TOUT)"),
    ParamDef("EST_GPS_CHECK", F, 1.0, "s", 0.0, 60.0,
             "the GPS passes its checks (3D fix, >= 6 satellites, HDOP <= 2.5) this long before "
             "it is used (EKF3 asks 10 s, calcGpsGoodToAlign)"),
]
