"""The sensors' SIM_* parameters and the configuration they make.

Names are ArduPilot SITL's where it has the concept (libraries/SITL/SITL.cpp var_ins,
var_gps, var_mag; SIM_Baro.cpp), with mavquad's meaning where the two differ (the
description says so); PX4 SITL's sensor simulators (src/modules/simulation/sensor_gps_sim,
sensor_baro_sim, sensor_mag_sim) have fixed noise and no table, so the px4 profile uses the
same names.  Units are the ones the name implies in ArduPilot (deg/s for the gyro, m/s^2,
m, ms, mGauss).

Noise levels are white-noise standard deviations *per sample at the physics rate*
(1 kHz): the IMU model turns them into a noise density (value / sqrt(rate)) and a sample
read at another rate gets the noise of the mean over its interval (sensors/imu.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

SENSOR_MODES = ("ideal", "realistic")

# Zurich (PX4 SITL's home) in 2026 from the WMM: declination +3.5 deg (east), inclination
# 63.6 deg (down), 0.48 gauss.  Fixed: mavquad carries no world magnetic model, so a far
# --home keeps Zurich's field unless SIM_MAG_DEC/INC/INT are set (and EST_MAG_DEC with it).
ZURICH_DEC_DEG, ZURICH_INC_DEG, ZURICH_INT_GAUSS = 3.5, 63.6, 0.48

SENSOR_PARAMS: list[ParamDef] = [
    ParamDef("SIM_SENSORS", I, 0, "", 0, 1,
             "sensors: 0 ideal (the cascade flies on the true state), 1 realistic (the sensor "
             "models below and the firmware's estimator); read at start and at reboot. "
             "`mavquad run` sets it: --sensors if given, else the --params file's value, "
             "else 1 (the table's 0 is the default of sim, paper, tune)"),
    # IMU (SITL.cpp var_ins)
    ParamDef("SIM_GYR1_RND", F, 0.1, "deg/s", 0.0, 10.0,
             "gyro white noise per sample at the physics rate (ArduPilot scales it by throttle; "
             "mavquad does not)"),
    ParamDef("SIM_GYR_BIAS_SD", F, 0.2, "deg/s", 0.0, 10.0,
             "gyro turn-on bias: standard deviation per axis, drawn from the seed"),
    ParamDef("SIM_GYR_BIAS_RW", F, 0.002, "deg/s/s^0.5", 0.0, 1.0, "gyro bias random walk"),
    ParamDef("SIM_GYR1_SCALE", F, 0.0, "", -0.2, 0.2, "gyro scale factor error (reading = (1 + s) rate)"),
    ParamDef("SIM_GYR_MAX", F, 2000.0, "deg/s", 50.0, 5000.0, "gyro range (saturation)"),
    ParamDef("SIM_GYR1_BIAS_X", F, 0.0, "rad/s", -1.0, 1.0,
             "fixed gyro bias, forward (ArduPilot SITL's SIM_GYR1_BIAS, in rad/s as there)"),
    ParamDef("SIM_GYR1_BIAS_Y", F, 0.0, "rad/s", -1.0, 1.0, "fixed gyro bias, right"),
    ParamDef("SIM_GYR1_BIAS_Z", F, 0.0, "rad/s", -1.0, 1.0, "fixed gyro bias, down"),
    ParamDef("SIM_ACC1_RND", F, 0.05, "m/s/s", 0.0, 10.0,
             "accelerometer white noise per sample at the physics rate"),
    ParamDef("SIM_ACC1_BIAS_X", F, 0.0, "m/s/s", -5.0, 5.0, "accelerometer bias, forward"),
    ParamDef("SIM_ACC1_BIAS_Y", F, 0.0, "m/s/s", -5.0, 5.0, "accelerometer bias, right"),
    ParamDef("SIM_ACC1_BIAS_Z", F, 0.0, "m/s/s", -5.0, 5.0, "accelerometer bias, down"),
    ParamDef("SIM_ACC_BIAS_SD", F, 0.02, "m/s/s", 0.0, 2.0,
             "accelerometer turn-on bias: standard deviation per axis, drawn from the seed"),
    ParamDef("SIM_ACC_BIAS_RW", F, 0.0005, "m/s/s/s^0.5", 0.0, 1.0, "accelerometer bias random walk"),
    ParamDef("SIM_ACC1_SCAL", F, 0.0, "", -0.2, 0.2, "accelerometer scale factor error"),
    ParamDef("SIM_ACC_MAX", F, 156.9, "m/s/s", 20.0, 2000.0, "accelerometer range (16 g)"),
    # GPS (SITL.cpp var_gps: SIM_GPS_*; ArduPilot's defaults)
    ParamDef("SIM_GPS_DISABLE", I, 0, "", 0, 1, "1: the GPS sends nothing (the sensor's fault 'off')"),
    ParamDef("SIM_GPS_HZ", I, 5, "Hz", 1, 20, "GPS update rate"),
    ParamDef("SIM_GPS_LAG_MS", I, 100, "ms", 0, 500, "GPS latency: a fix arrives this long after it is valid"),
    ParamDef("SIM_GPS_NUMSATS", I, 10, "", 0, 40, "satellites used (HDOP = 12 / satellites; < 4: no fix)"),
    ParamDef("SIM_GPS_LOCKTIME", F, 0.0, "s", 0.0, 600.0, "time from boot to the first 3D fix"),
    ParamDef("SIM_GPS_NOISE", F, 0.3, "m", 0.0, 50.0,
             "position noise per axis, 1-sigma horizontal (vertical 1.5x); ArduPilot's moves "
             "the altitude only"),
    ParamDef("SIM_GPS_VEL_RND", F, 0.1, "m/s", 0.0, 10.0, "velocity noise per axis, 1-sigma"),
    ParamDef("SIM_GPS_GLITCH_X", F, 0.0, "deg", -1.0, 1.0,
             "added to the fix's latitude (ArduPilot SITL's; 0.0001 deg is 11 m north)"),
    ParamDef("SIM_GPS_GLITCH_Y", F, 0.0, "deg", -1.0, 1.0, "added to the fix's longitude"),
    ParamDef("SIM_GPS_GLITCH_Z", F, 0.0, "m", -1000.0, 1000.0, "added to the fix's altitude"),
    # barometer (SIM_Baro.cpp: SIM_BARO_RND, SIM_BARO_DRIFT, SIM_BARO_DISABLE)
    ParamDef("SIM_BARO_DISABLE", I, 0, "", 0, 1, "1: the barometer sends nothing (the sensor's fault 'off')"),
    ParamDef("SIM_BARO_RND", F, 0.2, "m", 0.0, 20.0, "barometer altitude noise, 1-sigma per sample (50 Hz)"),
    ParamDef("SIM_BARO_DRIFT", F, 0.0, "m/s", -1.0, 1.0, "barometer altitude drift rate"),
    ParamDef("SIM_BARO_GLITCH", F, 0.0, "m", -1000.0, 1000.0,
             "added to the barometer's altitude (ArduPilot SITL's SIM_Baro.cpp)"),
    # magnetometer (SITL.cpp var_mag)
    ParamDef("SIM_MAG_RND", F, 3.0, "mGauss", 0.0, 500.0, "magnetometer noise, 1-sigma per axis per sample (100 Hz)"),
    ParamDef("SIM_MAG1_OFS_X", F, 0.0, "mGauss", -500.0, 500.0, "magnetometer offset, forward (not compensated)"),
    ParamDef("SIM_MAG1_OFS_Y", F, 0.0, "mGauss", -500.0, 500.0, "magnetometer offset, right"),
    ParamDef("SIM_MAG1_OFS_Z", F, 0.0, "mGauss", -500.0, 500.0, "magnetometer offset, down"),
    ParamDef("SIM_MAG1_FAIL", I, 0, "", 0, 1, "1: the compass sends nothing (ArduPilot SITL's; the fault 'off')"),
    ParamDef("SIM_MAG_DEC", F, ZURICH_DEC_DEG, "deg", -180.0, 180.0, "Earth field declination at home (east +)"),
    ParamDef("SIM_MAG_INC", F, ZURICH_INC_DEG, "deg", -90.0, 90.0, "Earth field inclination at home (down +)"),
    ParamDef("SIM_MAG_INT", F, ZURICH_INT_GAUSS, "gauss", 0.1, 1.0, "Earth field intensity at home"),
    # battery monitor noise (mavquad's own: ArduPilot SITL's battery reads exact)
    ParamDef("SIM_BATT_V_RND", F, 0.02, "V", 0.0, 5.0, "battery voltage reading noise, 1-sigma"),
    ParamDef("SIM_BATT_A_RND", F, 0.1, "A", 0.0, 50.0, "battery current reading noise, 1-sigma"),
]


@dataclass(frozen=True)
class SensorConfig:
    """The sensor models' configuration [SI inside: rad, m, s, gauss]."""
    physics_hz: float = 1000.0
    gyro_rnd_rad_s: float = math.radians(0.1)
    gyro_bias_sd_rad_s: float = math.radians(0.2)
    gyro_bias_rw: float = math.radians(0.002)      # rad/s per sqrt(s)
    gyro_scale: float = 0.0
    gyro_max_rad_s: float = math.radians(2000.0)
    gyro_bias_frd_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    acc_rnd_m_s2: float = 0.05
    acc_bias_frd_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    acc_bias_sd_m_s2: float = 0.02
    acc_bias_rw: float = 0.0005
    acc_scale: float = 0.0
    acc_max_m_s2: float = 156.9
    gps_disable: bool = False
    gps_hz: float = 5.0
    gps_lag_s: float = 0.1
    gps_numsats: int = 10
    gps_lock_time_s: float = 0.0
    gps_noise_m: float = 0.3
    gps_vel_noise_m_s: float = 0.1
    gps_glitch: tuple[float, float, float] = (0.0, 0.0, 0.0)     # deg lat, deg lon, m
    baro_disable: bool = False
    baro_rnd_m: float = 0.2
    baro_drift_m_s: float = 0.0
    baro_glitch_m: float = 0.0
    mag_fail: bool = False
    mag_rnd_gauss: float = 0.003
    mag_ofs_frd_gauss: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mag_dec_rad: float = math.radians(ZURICH_DEC_DEG)
    mag_inc_rad: float = math.radians(ZURICH_INC_DEG)
    mag_int_gauss: float = ZURICH_INT_GAUSS
    batt_v_rnd: float = 0.02
    batt_a_rnd: float = 0.1

    @property
    def gyro_density(self) -> float:
        """Gyro noise density [rad/s/sqrt(Hz)]: the per-sample noise at the physics rate
        is density * sqrt(rate)."""
        return self.gyro_rnd_rad_s / math.sqrt(self.physics_hz)

    @property
    def acc_density(self) -> float:
        """Accelerometer noise density [m/s^2/sqrt(Hz)]."""
        return self.acc_rnd_m_s2 / math.sqrt(self.physics_hz)


def sensor_config_from_params(p, physics_hz: float = 1000.0) -> SensorConfig:
    """SensorConfig from a ParamStore holding SENSOR_PARAMS."""
    r = math.radians
    return SensorConfig(
        physics_hz=physics_hz,
        gyro_rnd_rad_s=r(p["SIM_GYR1_RND"]), gyro_bias_sd_rad_s=r(p["SIM_GYR_BIAS_SD"]),
        gyro_bias_rw=r(p["SIM_GYR_BIAS_RW"]), gyro_scale=p["SIM_GYR1_SCALE"],
        gyro_max_rad_s=r(p["SIM_GYR_MAX"]),
        gyro_bias_frd_rad_s=(p["SIM_GYR1_BIAS_X"], p["SIM_GYR1_BIAS_Y"], p["SIM_GYR1_BIAS_Z"]),
        acc_rnd_m_s2=p["SIM_ACC1_RND"],
        acc_bias_frd_m_s2=(p["SIM_ACC1_BIAS_X"], p["SIM_ACC1_BIAS_Y"], p["SIM_ACC1_BIAS_Z"]),
        acc_bias_sd_m_s2=p["SIM_ACC_BIAS_SD"], acc_bias_rw=p["SIM_ACC_BIAS_RW"],
        acc_scale=p["SIM_ACC1_SCAL"], acc_max_m_s2=p["SIM_ACC_MAX"],
        gps_disable=bool(p["SIM_GPS_DISABLE"]), gps_hz=float(p["SIM_GPS_HZ"]),
        gps_lag_s=p["SIM_GPS_LAG_MS"] / 1000.0, gps_numsats=int(p["SIM_GPS_NUMSATS"]),
        gps_lock_time_s=p["SIM_GPS_LOCKTIME"], gps_noise_m=p["SIM_GPS_NOISE"],
        gps_vel_noise_m_s=p["SIM_GPS_VEL_RND"],
        gps_glitch=(p["SIM_GPS_GLITCH_X"], p["SIM_GPS_GLITCH_Y"], p["SIM_GPS_GLITCH_Z"]),
        baro_disable=bool(p["SIM_BARO_DISABLE"]), baro_rnd_m=p["SIM_BARO_RND"],
        baro_drift_m_s=p["SIM_BARO_DRIFT"], baro_glitch_m=p["SIM_BARO_GLITCH"],
        mag_fail=bool(p["SIM_MAG1_FAIL"]),
        mag_rnd_gauss=p["SIM_MAG_RND"] / 1000.0,
        mag_ofs_frd_gauss=(p["SIM_MAG1_OFS_X"] / 1000.0, p["SIM_MAG1_OFS_Y"] / 1000.0,
                           p["SIM_MAG1_OFS_Z"] / 1000.0),
        mag_dec_rad=r(p["SIM_MAG_DEC"]), mag_inc_rad=r(p["SIM_MAG_INC"]),
        mag_int_gauss=p["SIM_MAG_INT"],
        batt_v_rnd=p["SIM_BATT_V_RND"], batt_a_rnd=p["SIM_BATT_A_RND"])
