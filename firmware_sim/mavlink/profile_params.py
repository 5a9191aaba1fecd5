"""Parameters under the imitated autopilot's names, for the clients that read or set them.

Two kinds, per profile:
- aliases (commander/param_defs.py PROFILE_ALIASES): the autopilot's name as a scaled view
  of a parameter mavquad flies with (ArduCopter's WPNAV_RADIUS [cm] is WP_RADIUS_M [m]
  x 100; PX4's MPC_TILTMAX_AIR [deg] is ANGLE_MAX_DEG).  Setting either sets both.
- inert parameters (below): the autopilot has them and clients read, check or set them
  (QGC's setup pages, MAVSDK, MAVProxy, DroneKit's own test suite), but the concept does
  not exist in mavquad (no RC receiver, no ESC range, no EKF options, no airframe database).
  They are stored, range-checked, saved in the parameter file and answered, and they change
  nothing; each description says so.  The defaults are the autopilot's own (ArduCopter
  4.5/4.6 Parameters.cpp and the libraries' var_info tables; PX4 1.15's module params.c /
  module.yaml files), so a client that checks a value finds what it expects.

`mavquad params` prints every parameter of a profile (docs/PARAMS.md is its --markdown).
"""
from __future__ import annotations

from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

INERT = " (accepted, no effect in mavquad)"


def _inert(name: str, kind: str, default: float, unit: str, lo: float, hi: float, what: str) -> ParamDef:
    return ParamDef(name, kind, default, unit, lo, hi, what + INERT)


ARDUPILOT_INERT: list[ParamDef] = [
    # motors (libraries/AP_Motors/AP_MotorsMulticopter.cpp): the plant has no ESC range
    _inert("MOT_SPIN_MIN", F, 0.15, "", 0.0, 0.3, "throttle fraction that keeps the motors turning in flight"),
    _inert("MOT_SPIN_MAX", F, 0.95, "", 0.9, 1.0, "throttle fraction of full motor speed"),
    _inert("MOT_THST_HOVER", F, 0.35, "", 0.125, 0.6875, "learned hover throttle"),
    _inert("MOT_THST_EXPO", F, 0.65, "", -1.0, 1.0, "thrust curve expo"),
    _inert("MOT_PWM_MIN", I, 1000, "PWM", 0, 2000, "ESC PWM at zero throttle"),
    _inert("MOT_PWM_MAX", I, 2000, "PWM", 0, 2000, "ESC PWM at full throttle"),
    # the frame (ArduCopter/Parameters.cpp FRAME_CLASS, AP_Motors FRAME_TYPE): the paper's '+' quad
    _inert("FRAME_CLASS", I, 1, "", 0, 20, "frame class: 1 quad"),
    _inert("FRAME_TYPE", I, 0, "", 0, 19, "frame type: 0 plus (the paper's '+' frame)"),
    # GUIDED (ArduCopter/Parameters.cpp GUID_OPTIONS): bit 3 reads SET_ATTITUDE_TARGET's
    # thrust as thrust, not as a climb rate (mavlink/setpoints.py); bound, not inert
    ParamDef("GUID_OPTIONS", I, 0, "", 0, 4095,
             "GUIDED options; bit 3 (8): an attitude target's thrust is thrust, not a climb rate"),
    # ids (GCS_MAVLink): the vehicle's id is --sysid
    _inert("SYSID_MYGCS", I, 255, "", 1, 255, "ground station id that owns the vehicle"),
    # failsafes mavquad has no input for
    _inert("FS_THR_ENABLE", I, 0, "", 0, 7, "RC throttle failsafe (mavquad has no receiver)"),
    _inert("FS_OPTIONS", I, 0, "", 0, 1023, "failsafe options bitmask"),
    # flight-mode switch (ArduCopter/Parameters.cpp FLTMODE1..6, FLTMODE_CH)
    *[_inert(f"FLTMODE{i}", I, 0, "", 0, 28, f"flight mode of switch position {i}") for i in range(1, 7)],
    _inert("FLTMODE_CH", I, 5, "", 0, 16, "RC channel of the flight-mode switch"),
    # estimator and sensors: the estimate is exact today
    _inert("AHRS_EKF_TYPE", I, 3, "", 0, 11, "EKF in use (3: EKF3)"),
    _inert("EK3_ENABLE", I, 1, "", 0, 1, "EKF3 enabled"),
    _inert("EK2_ENABLE", I, 0, "", 0, 1, "EKF2 enabled"),
    _inert("GPS_TYPE", I, 1, "", 0, 26, "GPS type (1: auto)"),
    _inert("COMPASS_USE", I, 1, "", 0, 1, "first compass used for yaw"),
    # the sensor setup QGC checks (APMSensorsComponent.cc: a compass with a DEV_ID and USE
    # needs calibrating while any of its offsets is 0; the accelerometer while all three
    # INS_ACCOFFS are 0): ArduPilot SITL's own boot values (Tools/autotest/default_params/
    # copter.parm; COMPASS_DEV_ID of SITL's compass), one compass as the simulator has
    _inert("COMPASS_DEV_ID", I, 97539, "", 0, 2 ** 31 - 1, "compass 1 device id"),
    *[_inert(f"COMPASS_DEV_ID{i}", I, 0, "", 0, 2 ** 31 - 1, f"compass {i} device id (none)")
      for i in (2, 3)],
    *[_inert(f"COMPASS_USE{i}", I, 0, "", 0, 1, f"compass {i} used for yaw") for i in (2, 3)],
    *[_inert(f"COMPASS_OFS{n}_{axis}", F, v, "mGauss", -400.0, 400.0,
             f"compass {n or 1} {axis} offset (the magnetometer calibration finds it again)")
      for n in ("", "2", "3") for axis, v in (("X", 5.0), ("Y", 13.0), ("Z", -18.0))],
    _inert("COMPASS_LEARN", I, 0, "", 0, 3, "learn compass offsets in flight"),
    *[_inert(f"INS_ACCOFFS_{axis}", F, 0.001, "m/s/s", -3.5, 3.5, f"accelerometer {axis} offset")
      for axis in "XYZ"],
    *[_inert(f"INS_ACCSCAL_{axis}", F, 1.001, "", 0.8, 1.2, f"accelerometer {axis} scale")
      for axis in "XYZ"],
    *[_inert(f"INS_GYROFFS_{axis}", F, 0.0, "rad/s", -0.2, 0.2, f"gyroscope {axis} offset")
      for axis in "XYZ"],
    _inert("BRD_SAFETY_DEFLT", I, 0, "", 0, 1, "safety switch at boot (0: off)"),
    _inert("LOG_BITMASK", I, 176126, "", 0, 2 ** 24, "onboard log bitmask (--log writes tlogs)"),
    _inert("LOG_DISARMED", I, 0, "", 0, 3, "log while disarmed"),
    _inert("SERIAL0_BAUD", I, 115, "", 1, 2000, "console baud rate / 1000"),
    _inert("SERIAL0_PROTOCOL", I, 2, "", -1, 50, "console protocol (2: MAVLink 2)"),
]

PX4_INERT: list[ParamDef] = [
    # system (src/modules/commander, src/modules/mavlink, ROMFS airframes)
    _inert("SYS_AUTOSTART", I, 4001, "", 0, 9999999, "airframe (4001: generic quadcopter)"),
    _inert("SYS_AUTOCONFIG", I, 0, "", 0, 2, "reset parameters at boot"),
    _inert("SYS_HITL", I, 0, "", -1, 2, "hardware in the loop"),
    _inert("MAV_TYPE", I, 2, "", 0, 40, "MAVLink vehicle type (2: quadrotor)"),
    _inert("COM_RC_IN_MODE", I, 1, "", 0, 4, "stick input source (1: MAVLink joystick)"),
    _inert("COM_ARM_WO_GPS", I, 1, "", 0, 2, "arming without GPS"),
    _inert("NAV_RCL_ACT", I, 2, "", 0, 6, "RC loss action (mavquad has no receiver)"),
    _inert("COM_RCL_EXCEPT", I, 0, "", 0, 31, "modes exempt from RC loss"),
    _inert("CBRK_SUPPLY_CHK", I, 894281, "", 0, 894281, "circuit breaker: power supply check"),
    _inert("CBRK_USB_CHK", I, 197848, "", 0, 197848, "circuit breaker: USB link check"),
    # sensor calibration ids: QGC shows a sensor uncalibrated while its id is 0
    _inert("CAL_ACC0_ID", I, 1310988, "", 0, 2 ** 31 - 1, "calibrated accelerometer id"),
    _inert("CAL_GYRO0_ID", I, 1310988, "", 0, 2 ** 31 - 1, "calibrated gyroscope id"),
    _inert("CAL_MAG0_ID", I, 197388, "", 0, 2 ** 31 - 1, "calibrated magnetometer id"),
    _inert("CAL_BARO0_ID", I, 6620172, "", 0, 2 ** 31 - 1, "calibrated barometer id"),
    _inert("SENS_BOARD_ROT", I, 0, "", 0, 40, "board rotation"),
    _inert("EKF2_HGT_REF", I, 1, "", 0, 3, "height reference (1: GPS)"),
    # the battery as the firmware believes it (the simulated pack is SIM_BATT_*)
    _inert("BAT1_N_CELLS", I, 4, "", 1, 16, "cells of battery 1"),
    _inert("BAT1_V_CHARGED", F, 4.05, "V", 3.0, 5.0, "cell voltage when full"),
    _inert("BAT1_V_EMPTY", F, 3.5, "V", 2.5, 4.5, "cell voltage when empty"),
]

# PX4's failure injection switch (src/modules/mavlink/mavlink_params.c SYS_FAILURE_EN;
# mavlink_receiver.cpp answers MAV_CMD_INJECT_FAILURE DENIED while it is 0): bound, not inert
PX4_LIVE: list[ParamDef] = [
    ParamDef("SYS_FAILURE_EN", I, 0, "", 0, 1,
             "(PX4) 1 enables MAV_CMD_INJECT_FAILURE (MAVSDK's Failure plugin); 0 answers it DENIED"),
]

PROFILE_PARAMS: dict[str, list[ParamDef]] = {"ardupilot": ARDUPILOT_INERT, "px4": PX4_INERT + PX4_LIVE}
