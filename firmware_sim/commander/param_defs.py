"""The commander's parameters: speeds, altitudes, delays, land detector, arming, battery.

Names follow ArduCopter 4.7, which renamed its navigation parameters to SI units
(WP_SPD in m/s replaced WPNAV_SPEED in cm/s, RTL_ALT_M replaced RTL_ALT in cm, and so on),
so the names clients look for come with the units we use inside.  Where ArduPilot has no
SI name the parameter has our own name, marked "(mavquad)" in its description.

Older clients look for the pre-4.7 names in centimetres (QGC reads PILOT_TKOFF_ALT and
RTL_ALT), and PX4 clients for MIS_TAKEOFF_ALT: `PROFILE_ALIASES` lists them as
(alias, our name, scale: alias value = ours * scale) for the MAVLink layer to expose per
profile if it wants to.  The commander reads only the names defined here.

A profile is a personality, so where the imitated autopilot's default differs from the one
here, `PROFILE_DEFAULTS` gives that profile its own (applied by `with_profile_defaults`
where the profile's store is built: host/session.py build_params, commander_tables); a
parameter file or --params still overrides it.
"""
from __future__ import annotations

import dataclasses

from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

COMMANDER_PARAMS: list[ParamDef] = [
    # --- navigation speeds (GUIDED targets, take-off, RTL, BRAKE) ----------------------
    ParamDef("WP_SPD", F, 5.0, "m/s", 0.1, 30.0,
             "horizontal speed of GUIDED position targets and reposition"),
    ParamDef("WP_SPD_UP", F, 2.5, "m/s", 0.1, 10.0, "climb speed of take-off and GUIDED targets"),
    ParamDef("WP_SPD_DN", F, 1.5, "m/s", 0.1, 10.0, "descent speed of GUIDED targets"),
    ParamDef("SPD_MAX_MS", F, 12.0, "m/s", 0.5, 30.0,
             "(mavquad) horizontal speed cap of every mode (PX4's MPC_XY_VEL_MAX)"),
    ParamDef("WP_ACC", F, 2.5, "m/s^2", 0.1, 10.0, "horizontal acceleration limit of the trajectory"),
    ParamDef("WP_ACC_Z", F, 2.5, "m/s^2", 0.1, 10.0, "vertical acceleration limit of the trajectory"),
    ParamDef("WP_RADIUS_M", F, 0.5, "m", 0.05, 100.0,
             "a target counts as reached when the vehicle is this close (RTL, take-off)"),
    ParamDef("NAV_YAW_RATE", F, 90.0, "deg/s", 5.0, 720.0,
             "(mavquad) slew rate of commanded headings"),
    ParamDef("GUID_TIMEOUT", F, 3.0, "s", 0.1, 60.0,
             "velocity, acceleration and attitude targets older than this are replaced by a stop"),
    # --- pilot (STABILIZE, ALT_HOLD, LOITER, POSHOLD) ----------------------------------
    ParamDef("PILOT_SPD_UP", F, 2.5, "m/s", 0.1, 10.0, "climb rate at full throttle stick"),
    ParamDef("PILOT_SPD_DN", F, 1.5, "m/s", 0.1, 10.0, "descent rate at zero throttle stick"),
    ParamDef("PILOT_ACC_Z", F, 2.5, "m/s^2", 0.1, 10.0, "vertical acceleration of stick climbs"),
    ParamDef("PILOT_TKO_ALT_M", F, 2.5, "m", 0.5, 500.0,
             "take-off altitude above home when NAV_TAKEOFF gives none"),
    ParamDef("PILOT_Y_RATE", F, 90.0, "deg/s", 5.0, 720.0, "yaw rate at full yaw stick"),
    ParamDef("PILOT_TILT_DEG", F, 30.0, "deg", 5.0, 70.0,
             "(mavquad) roll/pitch at full stick in STABILIZE and ALT_HOLD"),
    ParamDef("THR_DZ_FRAC", F, 0.05, "", 0.0, 0.3,
             "(mavquad) throttle dead zone about mid stick (climb-rate modes), fraction of travel"),
    ParamDef("LOIT_SPEED_MS", F, 5.0, "m/s", 0.1, 30.0, "LOITER/POSHOLD speed at full stick"),
    ParamDef("LOIT_ACC_MAX_M", F, 2.5, "m/s^2", 0.1, 10.0, "LOITER/POSHOLD acceleration limit"),
    ParamDef("MAN_TIMEOUT", F, 1.0, "s", 0.1, 30.0,
             "(mavquad) manual-control input older than this counts as lost (sticks centred, "
             "STABILIZE in flight switches to LAND)"),
    # --- CIRCLE (ArduCopter's circle mode; PX4's Orbit takes MAV_CMD_DO_ORBIT's values) --
    ParamDef("CIRCLE_RADIUS_M", F, 10.0, "m", 1.0, 2000.0,
             "CIRCLE entered as a mode: the radius; the centre is this far ahead"),
    ParamDef("CIRCLE_RATE", F, 20.0, "deg/s", -90.0, 90.0,
             "CIRCLE entered as a mode: the turn rate, positive clockwise"),
    # --- RTL and LAND ---------------------------------------------------------------
    ParamDef("RTL_ALT_M", F, 15.0, "m", 0.0, 500.0,
             "RTL return altitude above home (0: return at the current altitude)"),
    ParamDef("RTL_SPEED_MS", F, 0.0, "m/s", 0.0, 30.0, "RTL horizontal speed (0: WP_SPD)"),
    ParamDef("LAND_SPD_MS", F, 0.5, "m/s", 0.1, 5.0, "final descent rate below LAND_ALT_LOW_M"),
    ParamDef("LAND_SPD_HIGH_MS", F, 0.0, "m/s", 0.0, 10.0,
             "descent rate above LAND_ALT_LOW_M (0: WP_SPD_DN)"),
    ParamDef("LAND_ALT_LOW_M", F, 10.0, "m", 0.0, 100.0, "height above home where the final descent starts"),
    ParamDef("LAND_DISARM_S", F, 2.0, "s", 0.0, 60.0,
             "(mavquad) delay from touchdown in LAND / RTL to disarming"),
    ParamDef("DISARM_DELAY", I, 10, "s", 0, 127,
             "armed and landed without trying to fly for this long disarms (0: never)"),
    # --- land detector --------------------------------------------------------------
    ParamDef("LAND_DET_THR", F, 0.6, "", 0.05, 1.0,
             "(mavquad) land detector: thrust demand below this fraction of hover counts as low"),
    ParamDef("LAND_DET_VZ", F, 0.3, "m/s", 0.01, 2.0,
             "(mavquad) land detector: vertical speed below this counts as still"),
    ParamDef("LAND_DET_TIME", F, 1.0, "s", 0.0, 10.0,
             "(mavquad) land detector: low thrust and still for this long means landed"),
    # --- arming ---------------------------------------------------------------------
    ParamDef("ARMING_CHECK", I, 1, "", 0, 1, "1: run the pre-arm checks; 0: skip them (as forced)"),
    ParamDef("ARM_TILT_DEG", F, 25.0, "deg", 1.0, 90.0,
             "(mavquad) pre-arm: refuse when tilted more than this"),
    ParamDef("AUTO_OPTIONS", I, 0, "", 0, 255,
             "ArduCopter's AUTO options; bit 0 (1): arming in AUTO is allowed (ardupilot "
             "profile; PX4 always arms in Mission, px4 profile ignores it)"),
    ParamDef("MOT_SPIN_ARM", F, 0.1, "", 0.0, 0.5,
             "thrust while armed on the ground, fraction of hover thrust"),
    # --- battery (what the firmware believes about the pack) --------------------------
    ParamDef("BATT_CAPACITY", F, 5000.0, "mAh", 0.0, 1e6,
             "pack capacity for the remaining-charge estimate (0: unknown)"),
    ParamDef("BATT_ARM_VOLT", F, 14.4, "V", 0.0, 100.0, "pre-arm: refuse below this voltage (0: off)"),
    ParamDef("BATT_LOW_VOLT", F, 14.0, "V", 0.0, 100.0, "low-battery failsafe voltage (0: off)"),
    ParamDef("BATT_CRT_VOLT", F, 13.2, "V", 0.0, 100.0, "critical-battery failsafe voltage (0: off)"),
    ParamDef("BATT_LOW_TIMER", F, 10.0, "s", 0.0, 120.0,
             "the voltage must stay below a failsafe level this long"),
    ParamDef("BATT_FS_LOW_ACT", I, 2, "", 0, 2, "low-battery action: 0 none, 1 LAND, 2 RTL"),
    ParamDef("BATT_FS_CRT_ACT", I, 1, "", 0, 2, "critical-battery action: 0 none, 1 LAND, 2 RTL"),
    ParamDef("HOME_MAX_DIST", F, 50000.0, "m", 10.0, 100000.0,
             "(mavquad) DO_SET_HOME refuses a home farther than this from the local origin "
             "(ArduCopter: 50 km from the EKF origin, far_from_EKF_origin)"),
]

# (alias, our name, scale): alias value = our value * scale. For a profile's MAVLink layer.
PROFILE_ALIASES: dict[str, list[tuple[str, str, float]]] = {
    "ardupilot": [
        ("PILOT_TKOFF_ALT", "PILOT_TKO_ALT_M", 100.0),   # cm, ArduCopter <= 4.6
        ("RTL_ALT", "RTL_ALT_M", 100.0),                 # cm
        ("WPNAV_SPEED", "WP_SPD", 100.0),                # cm/s
        ("WPNAV_SPEED_UP", "WP_SPD_UP", 100.0),          # cm/s
        ("WPNAV_SPEED_DN", "WP_SPD_DN", 100.0),          # cm/s
        ("WPNAV_ACCEL", "WP_ACC", 100.0),                # cm/s^2
        ("WPNAV_ACCEL_Z", "WP_ACC_Z", 100.0),            # cm/s^2
        ("WPNAV_RADIUS", "WP_RADIUS_M", 100.0),          # cm
        ("LAND_SPEED", "LAND_SPD_MS", 100.0),            # cm/s
        ("LAND_SPEED_HIGH", "LAND_SPD_HIGH_MS", 100.0),  # cm/s
        ("LAND_ALT_LOW", "LAND_ALT_LOW_M", 100.0),       # cm
        ("RTL_SPEED", "RTL_SPEED_MS", 100.0),            # cm/s
        ("LOIT_SPEED", "LOIT_SPEED_MS", 100.0),          # cm/s
        ("PILOT_SPEED_UP", "PILOT_SPD_UP", 100.0),       # cm/s
        ("PILOT_SPEED_DN", "PILOT_SPD_DN", 100.0),       # cm/s
        ("PILOT_ACCEL_Z", "PILOT_ACC_Z", 100.0),         # cm/s^2
        ("ANGLE_MAX", "ANGLE_MAX_DEG", 100.0),           # cdeg (control/param_table.py)
    ],
    "px4": [
        ("MIS_TAKEOFF_ALT", "PILOT_TKO_ALT_M", 1.0),     # m
        ("RTL_RETURN_ALT", "RTL_ALT_M", 1.0),            # m
        ("MPC_XY_CRUISE", "WP_SPD", 1.0),                # m/s
        ("MPC_XY_VEL_MAX", "SPD_MAX_MS", 1.0),           # m/s (MAVSDK's set_maximum_speed)
        ("MPC_TILTMAX_AIR", "ANGLE_MAX_DEG", 1.0),       # deg
        ("MPC_Z_V_AUTO_UP", "WP_SPD_UP", 1.0),           # m/s
        ("MPC_Z_V_AUTO_DN", "WP_SPD_DN", 1.0),           # m/s
        ("MPC_ACC_HOR", "WP_ACC", 1.0),                  # m/s^2
        ("MPC_ACC_UP_MAX", "WP_ACC_Z", 1.0),             # m/s^2
        ("MPC_VEL_MANUAL", "LOIT_SPEED_MS", 1.0),        # m/s (Position mode, full stick)
        ("NAV_ACC_RAD", "WP_RADIUS_M", 1.0),             # m
        ("COM_DISARM_PRFLT", "DISARM_DELAY", 1.0),       # s
        ("MPC_LAND_SPEED", "LAND_SPD_MS", 1.0),          # m/s
        ("COM_DISARM_LAND", "LAND_DISARM_S", 1.0),       # s
        ("COM_DL_LOSS_T", "FS_GCS_TIMEOUT", 1.0),        # s, data-link loss (failsafes.py)
        ("GF_MAX_HOR_DIST", "FENCE_RADIUS", 1.0),        # m (geofence.py)
        ("GF_MAX_VER_DIST", "FENCE_ALT_MAX", 1.0),       # m
        # the simulated GPS (mavquad/sim/sensors): PX4's sensor_gps_sim parameters.yaml
        ("SIM_GPS_USED", "SIM_GPS_NUMSATS", 1.0),        # satellites used (a fix from 4)
        ("EKF2_GPS_DELAY", "EST_GPS_DELAY", 1.0),        # ms (EKF2's GPS measurement delay)
        ("EKF2_MAG_DECL", "EST_MAG_DEC", 1.0),           # deg
    ],
}


# Per-profile defaults of shared parameters (our name: value in our unit), where the imitated
# autopilot's default differs from the shared one above.  Sources (ArduCopter 4.5/4.6, PX4
# release/1.15): docs/BEHAVIOUR.md row 41.  Where mavquad keeps its own value on purpose
# (take-off and vertical acceptance on WP_RADIUS_M, no "0 means ..." rules, the sim-bound
# estimator parameters) see "Where mavquad must differ" there.
PROFILE_DEFAULTS: dict[str, dict[str, float]] = {
    "ardupilot": {
        "WP_SPD": 10.0,          # WPNAV_SPEED 1000 cm/s (AC_WPNav.cpp WPNAV_WP_SPEED)
        "WP_ACC_Z": 1.0,         # WPNAV_ACCEL_Z 100 cm/s^2 (AC_WPNav.cpp WPNAV_WP_ACCEL_Z_DEFAULT)
        "LOIT_SPEED_MS": 12.5,   # LOIT_SPEED 1250 cm/s (AC_Loiter.cpp LOITER_SPEED_DEFAULT)
        "ANGLE_MAX_DEG": 30.0,   # ANGLE_MAX 3000 cdeg (ArduCopter config.h DEFAULT_ANGLE_MAX)
    },
    "px4": {
        "RTL_ALT_M": 60.0,       # RTL_RETURN_ALT 60 m (navigator/rtl_params.c)
        "WP_SPD_UP": 3.0,        # MPC_Z_V_AUTO_UP 3 m/s (multicopter_autonomous_params.c)
        "WP_ACC": 3.0,           # MPC_ACC_HOR 3 m/s^2 (multicopter_autonomous_params.c)
        "WP_ACC_Z": 4.0,         # MPC_ACC_UP_MAX 4 m/s^2 (multicopter_altitude_mode_params.c)
        "LOIT_SPEED_MS": 10.0,   # MPC_VEL_MANUAL 10 m/s (multicopter_position_mode_params.c)
        "LAND_SPD_MS": 0.7,      # MPC_LAND_SPEED 0.7 m/s (multicopter_takeoff_land_params.c)
        "FS_GCS_TIMEOUT": 10.0,  # COM_DL_LOSS_T 10 s (commander/commander_params.c)
        "ANGLE_MAX_DEG": 45.0,   # MPC_TILTMAX_AIR 45 deg (multicopter_position_control_limits_params.c)
    },
}


def with_profile_defaults(defs, profile: str) -> list[ParamDef]:
    """`defs` with the profile's PROFILE_DEFAULTS in place of the shared defaults (the
    ParamDefs are immutable: replaced copies; the rest as they are)."""
    own = PROFILE_DEFAULTS.get(profile, {})
    return [dataclasses.replace(d, default=own[d.name]) if d.name in own else d for d in defs]
