"""Telemetry messages built from one VehicleStatus snapshot.

This is the only place where SI values become MAVLink's scaled integers (degE7, mm, cm/s,
cdeg, mV, cA).  NED <-> WGS-84 goes through firmware_sim.frames; the NED -> FRD rotation of
HIGHRES_IMU uses pymavlink's rotmat (a rotation between two MAVLink frames, no sign
convention changes).

Each builder returns a message or None when the snapshot has nothing sensible to say
(e.g. no attitude target while disarmed).
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink
from pymavlink.rotmat import Matrix3, Vector3

from typing import NamedTuple

from firmware_sim import atmosphere, frames
from firmware_sim.commander.api import VehicleStatus

GRAVITY_M_S2 = 9.80665
UINT16_MAX = 0xFFFF
INT16_MAX = 0x7FFF
# A plausible mid-latitude Earth field [gauss; NED] for HIGHRES_IMU's magnetometer: the
# plant models no magnetometer, but clients expect one.
EARTH_FIELD_NED_GAUSS = (0.21, 0.01, 0.42)
GPS_SATELLITES = 12
GPS_HDOP_X100 = 80

SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
           | mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
           | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
           | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
           | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
           | mavlink.MAV_SYS_STATUS_AHRS | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY)
PREARM = mavlink.MAV_SYS_STATUS_PREARM_CHECK
# The geofence bit as ArduPilot sets it: present when a fence type is selected, enabled
# when FENCE_ENABLE and an action other than report-only, healthy unless breached (health
# means "not failed", so an absent fence is healthy): MAVProxy says "fence breach" when
# the health bit is clear.
GEOFENCE = mavlink.MAV_SYS_STATUS_GEOFENCE


FLOAT32_MAX = 3.4028234663852886e38


_NOT_FLOAT = {"t_us", "armed", "mode", "landed", "in_takeoff", "in_landing", "battery_remaining_pct",
              "fence_present", "fence_enabled", "fence_report_only", "fence_breaches",
              "fence_breach_count", "fence_breach_time_us", "guided_commanded", "estimator", "sensors"}
_VECTORS = {"pos_ned_m", "vel_ned_m_s", "acc_ned_m_s2", "rate_frd_rad_s", "motor_w_rad_s",
            "pos_sp_ned_m", "vel_sp_ned_m_s", "att_sp_rpy_rad", "home_ned_m"}
_FLOAT_FIELDS = tuple(i for i, f in enumerate(VehicleStatus._fields) if f not in _NOT_FLOAT | _VECTORS)
_TUPLE_FIELDS = tuple(i for i, f in enumerate(VehicleStatus._fields) if f in _VECTORS)
_FLOATS = frozenset(_FLOAT_FIELDS)


def _f32(v):
    if isinstance(v, float) and not abs(v) <= FLOAT32_MAX and math.isfinite(v):
        return math.copysign(math.inf, v)
    return v


def sanitized(s: VehicleStatus) -> VehicleStatus:
    """The snapshot with every float representable in float32: finite values beyond its
    range become inf (packing a too-large finite float raises, and a diverged estimate
    must not stop the link). Returns `s` itself in the usual case, cheaply: one C-level
    sum over the floats (NaN or inf there only sends it down the slow path)."""
    flat = [s[i] for i in _FLOAT_FIELDS]
    for i in _TUPLE_FIELDS:
        flat.extend(s[i])
    if sum(map(abs, flat)) <= FLOAT32_MAX:
        return s
    tuples = set(_TUPLE_FIELDS)
    return VehicleStatus(*(tuple(_f32(x) for x in v) if i in tuples else (_f32(v) if i in _FLOATS else v)
                           for i, v in enumerate(s)))


def boot_ms(t_us: int) -> int:
    """time_boot_ms: vehicle time [ms], wrapped to uint32 as the field is."""
    return (t_us // 1000) & 0xFFFFFFFF


def _int(value: float, lo: int, hi: int, unknown: int) -> int:
    """Round and clamp to the field's range; `unknown` for NaN/inf."""
    if not math.isfinite(value):
        return unknown
    return max(lo, min(hi, int(round(value))))


def _i32(value: float) -> int:
    return _int(value, -0x80000000, 0x7FFFFFFF, 0)


def _i16(value: float) -> int:
    return _int(value, -0x8000, 0x7FFF, 0)


def _cdeg_heading(yaw_rad: float) -> int:
    """Heading 0..35999 [cdeg] from a NED yaw."""
    if not math.isfinite(yaw_rad):
        return UINT16_MAX
    return int(round(math.degrees(yaw_rad) * 100.0)) % 36000


def origin_of(s: VehicleStatus) -> tuple[float, float, float]:
    """Geodetic origin of the local frame pos_ned_m is in (the boot position) [deg, deg, m]."""
    return s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m


def global_position(s: VehicleStatus) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m AMSL) of the vehicle."""
    return frames.global_from_ned(*s.pos_ned_m, *origin_of(s))


def ned_to_frd(vec_ned, roll: float, pitch: float, yaw: float) -> tuple[float, float, float]:
    m = Matrix3()
    m.from_euler(roll, pitch, yaw)                  # body FRD -> NED
    v = m.transposed() * Vector3(*vec_ned)
    return v.x, v.y, v.z


def isa_pressure_hpa(alt_m: float) -> float:
    """ISA static pressure at an altitude AMSL [hPa] (troposphere)."""
    return 1013.25 * (1.0 - 2.25577e-5 * alt_m) ** 5.25588


# --- builders --------------------------------------------------------------------------

def sensor_health(s: VehicleStatus) -> int:
    """SYS_STATUS health bits of the sensors and the AHRS: each one's data arrives (and
    the GPS is used: a client that arms on the bit, as MAVSDK's health does, is then not
    refused), from the estimator's status; all healthy with ideal sensors."""
    e = s.estimator
    if e is None:
        return SENSORS
    failed = 0
    for ok, bit in ((e.gyro_ok, mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO),
                    (e.accel_ok, mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL),
                    (e.mag_ok, mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG),
                    (e.baro_ok, mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE),
                    (e.gps_ok, mavlink.MAV_SYS_STATUS_SENSOR_GPS),
                    (e.attitude_ok, mavlink.MAV_SYS_STATUS_AHRS)):
        if not ok:
            failed |= bit
    return SENSORS & ~failed


def sys_status(s: VehicleStatus, prearm_ok: bool, drop_rate_cpct: int, errors_comm: int):
    present = GEOFENCE if s.fence_present else 0
    enabled = present if (s.fence_enabled and not s.fence_report_only) else 0
    fence_ok = 0 if (present and s.fence_enabled and s.fence_breaches) else GEOFENCE
    health = sensor_health(s) | fence_ok | (PREARM if prearm_ok else 0)
    return mavlink.MAVLink_sys_status_message(
        SENSORS | PREARM | present, SENSORS | PREARM | enabled, health, 0,
        _int(s.battery_v * 1000.0, 0, UINT16_MAX - 1, UINT16_MAX),
        _int(s.battery_a * 100.0, -1, INT16_MAX, -1),
        _int(s.battery_remaining_pct, -1, 100, -1),
        # errors_comm counts modulo 2**16, as ArduPilot's (GCS_Common.cpp send_sys_status:
        # the channel's uint16 packet_rx_drop_count): a client that takes differences keeps
        # seeing new errors, where a count held at 65535 would hide them
        max(0, min(10000, drop_rate_cpct)), errors_comm & UINT16_MAX, 0, 0, 0, 0)


def attitude(s: VehicleStatus):
    p, q, r = s.rate_frd_rad_s
    return mavlink.MAVLink_attitude_message(boot_ms(s.t_us), s.roll_rad, s.pitch_rad, s.yaw_rad, p, q, r)


def attitude_quaternion(s: VehicleStatus):
    w, x, y, z = frames.quaternion_from_ned_euler(s.roll_rad, s.pitch_rad, s.yaw_rad)
    p, q, r = s.rate_frd_rad_s
    return mavlink.MAVLink_attitude_quaternion_message(boot_ms(s.t_us), w, x, y, z, p, q, r)


def local_position_ned(s: VehicleStatus):
    return mavlink.MAVLink_local_position_ned_message(boot_ms(s.t_us), *s.pos_ned_m, *s.vel_ned_m_s)


def global_position_int(s: VehicleStatus):
    lat, lon, alt = global_position(s)
    vn, ve, vd = s.vel_ned_m_s
    return mavlink.MAVLink_global_position_int_message(
        boot_ms(s.t_us), _i32(lat * 1e7), _i32(lon * 1e7), _i32(alt * 1000.0),
        _i32((alt - s.home_alt_m) * 1000.0), _i16(vn * 100.0), _i16(ve * 100.0), _i16(vd * 100.0),
        _cdeg_heading(s.yaw_rad))


def gps_raw_int(s: VehicleStatus):
    """The receiver's own solution with realistic sensors (fix type, satellites, DOPs and
    accuracies as it reports them: NO_GPS while it sends nothing); with ideal ones a 3D
    fix at the true position."""
    if s.sensors is not None:
        return _gps_raw_from_fix(s.t_us, s.sensors.gps)
    lat, lon, alt = global_position(s)
    vn, ve, _ = s.vel_ned_m_s
    speed = math.hypot(vn, ve)
    cog = _cdeg_heading(math.atan2(ve, vn)) if speed > 0.2 else UINT16_MAX
    return mavlink.MAVLink_gps_raw_int_message(
        s.t_us, mavlink.GPS_FIX_TYPE_3D_FIX, _i32(lat * 1e7), _i32(lon * 1e7), _i32(alt * 1000.0),
        GPS_HDOP_X100, GPS_HDOP_X100, _int(speed * 100.0, 0, UINT16_MAX - 1, UINT16_MAX), cog,
        GPS_SATELLITES)


def _gps_raw_from_fix(t_us: int, fix):
    if fix is None:
        return mavlink.MAVLink_gps_raw_int_message(t_us, mavlink.GPS_FIX_TYPE_NO_GPS, 0, 0, 0,
                                                   UINT16_MAX, UINT16_MAX, UINT16_MAX, UINT16_MAX, 0)
    speed = math.hypot(fix.vn_m_s, fix.ve_m_s)
    cog = _cdeg_heading(math.atan2(fix.ve_m_s, fix.vn_m_s)) if speed > 0.2 else UINT16_MAX
    u32 = 0xFFFFFFFF
    return mavlink.MAVLink_gps_raw_int_message(
        t_us, fix.fix_type, _i32(fix.lat_deg * 1e7), _i32(fix.lon_deg * 1e7), _i32(fix.alt_m * 1000.0),
        _int(fix.hdop * 100.0, 0, UINT16_MAX - 1, UINT16_MAX), _int(fix.vdop * 100.0, 0, UINT16_MAX - 1, UINT16_MAX),
        _int(speed * 100.0, 0, UINT16_MAX - 1, UINT16_MAX), cog, min(255, fix.satellites), 0,
        _int(fix.h_acc_m * 1000.0, 0, u32, 0), _int(fix.v_acc_m * 1000.0, 0, u32, 0),
        _int(fix.s_acc_m_s * 1000.0, 0, u32, 0), 0, 0)


def vfr_hud(s: VehicleStatus):
    _, _, alt = global_position(s)
    vn, ve, vd = s.vel_ned_m_s
    speed = math.hypot(vn, ve)
    heading = _cdeg_heading(s.yaw_rad)
    heading_deg = heading // 100 if heading != UINT16_MAX else 0
    # no airspeed sensor and no wind estimate: airspeed reads the ground speed
    return mavlink.MAVLink_vfr_hud_message(speed, speed, heading_deg,
                                           _int(s.thrust_fraction * 100.0, 0, 100, 0), alt, -vd)


def extended_sys_state(s: VehicleStatus):
    if s.in_takeoff:
        landed = mavlink.MAV_LANDED_STATE_TAKEOFF
    elif s.landed:
        landed = mavlink.MAV_LANDED_STATE_ON_GROUND
    elif s.in_landing:
        landed = mavlink.MAV_LANDED_STATE_LANDING
    else:
        landed = mavlink.MAV_LANDED_STATE_IN_AIR
    return mavlink.MAVLink_extended_sys_state_message(mavlink.MAV_VTOL_STATE_UNDEFINED, landed)


def home_position(s: VehicleStatus):
    x, y, z = s.home_ned_m
    return mavlink.MAVLink_home_position_message(
        _i32(s.home_lat_deg * 1e7), _i32(s.home_lon_deg * 1e7), _i32(s.home_alt_m * 1000.0),
        x, y, z, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, s.t_us)


def battery_status(s: VehicleStatus):
    voltages = [_int(s.battery_v * 1000.0, 0, UINT16_MAX - 1, UINT16_MAX)] + [UINT16_MAX] * 9
    return mavlink.MAVLink_battery_status_message(
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, INT16_MAX, voltages,
        _int(s.battery_a * 100.0, -1, INT16_MAX, -1),
        _int(s.battery_consumed_mah, -1, 0x7FFFFFFF, -1), -1,
        _int(s.battery_remaining_pct, -1, 100, -1))


def servo_output_raw(s: VehicleStatus):
    """Rotor speeds as PWM: 1000 us stopped .. 2000 us at motor_max_rad_s."""
    top = s.motor_max_rad_s if s.motor_max_rad_s > 0 else 1.0
    pwm = [_int(1000.0 + 1000.0 * w / top, 1000, 2000, 1000) for w in s.motor_w_rad_s]
    return mavlink.MAVLink_servo_output_raw_message(s.t_us & 0xFFFFFFFF, 0, *pwm, 0, 0, 0, 0)


def attitude_target(s: VehicleStatus):
    roll, pitch, yaw = s.att_sp_rpy_rad
    if not (math.isfinite(roll) and math.isfinite(pitch) and math.isfinite(yaw)):
        return None
    q = frames.quaternion_from_ned_euler(roll, pitch, yaw)
    mask = (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
            | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
            | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
    thrust = s.thrust_sp_fraction if math.isfinite(s.thrust_sp_fraction) else 0.0
    return mavlink.MAVLink_attitude_target_message(boot_ms(s.t_us), mask, list(q), 0.0, 0.0, 0.0, thrust)


_POS_BITS = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE,
             mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)
_VEL_BITS = (mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE,
             mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE)
_ACC_IGNORE = (mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
               | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE)


def position_target_local_ned(s: VehicleStatus):
    values = list(s.pos_sp_ned_m) + list(s.vel_sp_ned_m_s)
    if not any(math.isfinite(v) for v in values):
        return None
    mask = _ACC_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    for bit, v in zip(_POS_BITS + _VEL_BITS, values):
        if not math.isfinite(v):
            mask |= bit
    if not math.isfinite(s.yaw_sp_rad):
        mask |= mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    nan = math.nan
    return mavlink.MAVLink_position_target_local_ned_message(
        boot_ms(s.t_us), mavlink.MAV_FRAME_LOCAL_NED, mask, *values, nan, nan, nan, s.yaw_sp_rad, nan)


class ImuView(NamedTuple):
    """What the IMU messages say [FRD; m/s^2, rad/s, gauss, hPa, deg C, m AMSL]; None: no data."""
    acc: tuple | None
    gyro: tuple | None
    mag: tuple | None
    pressure_hpa: float | None
    temperature_c: float
    pressure_alt_m: float | None


def imu_view(s: VehicleStatus) -> ImuView:
    """With realistic sensors the last readings (a new IMU sample at every control tick,
    so every message carries a fresh one); with ideal sensors what a perfect IMU would read
    of the estimate: specific force and rates in FRD, the field of EARTH_FIELD_NED_GAUSS."""
    raw = s.sensors
    if raw is None:
        an, ae, ad = s.acc_ned_m_s2
        acc = ned_to_frd((an, ae, ad - GRAVITY_M_S2), s.roll_rad, s.pitch_rad, s.yaw_rad)
        mag = ned_to_frd(EARTH_FIELD_NED_GAUSS, s.roll_rad, s.pitch_rad, s.yaw_rad)
        _, _, alt = global_position(s)
        return ImuView(acc, s.rate_frd_rad_s, mag, isa_pressure_hpa(alt), 20.0, alt)
    imu, baro, mag = raw.imu, raw.baro, raw.mag
    acc = gyro = None
    temp = 20.0
    if imu is not None:
        temp = imu.temperature_c
        if math.isfinite(imu.ax_m_s2):
            acc = frames.frd_from_paper_body(imu.ax_m_s2, imu.ay_m_s2, imu.az_m_s2)
        if math.isfinite(imu.gx_rad_s):
            gyro = frames.frd_from_paper_body(imu.gx_rad_s, imu.gy_rad_s, imu.gz_rad_s)
    field = frames.frd_from_paper_body(mag.x_gauss, mag.y_gauss, mag.z_gauss) if mag is not None else None
    if baro is not None:
        return ImuView(acc, gyro, field, baro.pressure_pa / 100.0, temp, atmosphere.altitude_m(baro.pressure_pa))
    return ImuView(acc, gyro, field, None, temp, None)


_ZERO3 = (0.0, 0.0, 0.0)


def highres_imu(s: VehicleStatus):
    """IMU as a flight controller reads it: specific force and rates in FRD, the field,
    the static pressure; fields_updated has a bit for each part that has data."""
    v = imu_view(s)
    bits = (0x7 if v.acc else 0) | (0x38 if v.gyro else 0) | (0x1C0 if v.mag else 0)
    bits |= (0x200 | 0x800) if v.pressure_hpa is not None else 0
    bits |= 0x1000
    return mavlink.MAVLink_highres_imu_message(
        s.t_us, *(v.acc or _ZERO3), *(v.gyro or _ZERO3), *(v.mag or _ZERO3),
        v.pressure_hpa or 0.0, 0.0, v.pressure_alt_m if v.pressure_alt_m is not None else 0.0,
        v.temperature_c, bits)


def _milli(vec, scale: float) -> list[int]:
    return [_i16(x * scale) for x in (vec or _ZERO3)]


def raw_imu(s: VehicleStatus):
    """ArduPilot's RAW_IMU (GCS_Common.cpp send_raw_imu): accelerations in mG, rates in
    mrad/s, field in mGauss, temperature in cdegC."""
    v = imu_view(s)
    return mavlink.MAVLink_raw_imu_message(
        s.t_us, *_milli(v.acc, 1000.0 / GRAVITY_M_S2), *_milli(v.gyro, 1000.0), *_milli(v.mag, 1000.0),
        0, _i16(v.temperature_c * 100.0))


def scaled_imu(s: VehicleStatus):
    """SCALED_IMU: as RAW_IMU, with time_boot_ms."""
    v = imu_view(s)
    return mavlink.MAVLink_scaled_imu_message(
        boot_ms(s.t_us), *_milli(v.acc, 1000.0 / GRAVITY_M_S2), *_milli(v.gyro, 1000.0),
        *_milli(v.mag, 1000.0), _i16(v.temperature_c * 100.0))


def scaled_pressure(s: VehicleStatus):
    """SCALED_PRESSURE from the barometer (None while it sends nothing)."""
    v = imu_view(s)
    if v.pressure_hpa is None:
        return None
    return mavlink.MAVLink_scaled_pressure_message(boot_ms(s.t_us), v.pressure_hpa, 0.0,
                                                   _i16(v.temperature_c * 100.0), 0)


def fence_status(s: VehicleStatus):
    """FENCE_STATUS while the fence is enabled (as ArduPilot sends it), else None.
    breach_type names one breach: the boundary (circle, item fences) before the altitude."""
    if not s.fence_enabled:
        return None
    bits = s.fence_breaches
    if bits & 6:
        kind = mavlink.FENCE_BREACH_BOUNDARY
    elif bits & 1:
        kind = mavlink.FENCE_BREACH_MAXALT
    else:
        kind = mavlink.FENCE_BREACH_NONE
    return mavlink.MAVLink_fence_status_message(
        1 if bits else 0, min(s.fence_breach_count, UINT16_MAX), kind,
        boot_ms(s.fence_breach_time_us), mavlink.FENCE_MITIGATE_NONE)


# --- the estimator's health (EKF_STATUS_REPORT, ESTIMATOR_STATUS) --------------------------
# The flags of a healthy EKF3 on ArduPilot SITL: attitude, horizontal and vertical velocity,
# relative and absolute horizontal position, absolute vertical position, and the predicted
# positions (AP_NavEKF3_Outputs.cpp getFilterStatus -> GCS send_ekf_status_report).
# ESTIMATOR_STATUS_FLAGS has the same bits up to 512 (PX4's estimator_status; estimator_status()).
ESTIMATE_ATTITUDE = mavlink.EKF_ATTITUDE
ESTIMATE_VELOCITY = mavlink.EKF_VELOCITY_HORIZ | mavlink.EKF_VELOCITY_VERT
ESTIMATE_POSITION = (mavlink.EKF_POS_HORIZ_REL | mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_POS_VERT_ABS
                     | mavlink.EKF_PRED_POS_HORIZ_REL | mavlink.EKF_PRED_POS_HORIZ_ABS)
# what the variances read while the estimate is usable: the estimate is the truth today
# (the sensors issue makes it an estimate), so small constants, well below the 0.8
# failsafe threshold (FS_EKF_THRESH) that DroneKit and MAVProxy colour by
USABLE_VARIANCE = 0.02


def estimate_flags(s: VehicleStatus) -> int:
    """Which parts of the vehicle's estimate are usable: a part counts when it is finite."""
    flags = 0
    if all(math.isfinite(v) for v in (s.roll_rad, s.pitch_rad, s.yaw_rad)):
        flags |= ESTIMATE_ATTITUDE
    if all(math.isfinite(v) for v in s.vel_ned_m_s):
        flags |= ESTIMATE_VELOCITY
    if all(math.isfinite(v) for v in s.pos_ned_m):
        flags |= ESTIMATE_POSITION
    return flags


def estimator_flags(e) -> int:
    """EKF_STATUS_FLAGS of an EstimatorStatus (the estimator's own account): what is
    usable now; CONST_POS_MODE while the horizontal position is held without GPS and
    UNINITIALIZED before the alignment, as EKF3 reports them (AP_NavEKF3_Outputs.cpp
    getFilterStatus)."""
    if not e.aligned:
        return mavlink.EKF_UNINITIALIZED
    flags = ESTIMATE_ATTITUDE if e.attitude_ok else 0
    if e.velocity_horiz_ok:
        flags |= mavlink.EKF_VELOCITY_HORIZ
    if e.velocity_vert_ok:
        flags |= mavlink.EKF_VELOCITY_VERT
    if e.pos_horiz_ok:
        flags |= mavlink.EKF_POS_HORIZ_REL | mavlink.EKF_POS_HORIZ_ABS
    if e.pos_vert_ok:
        flags |= mavlink.EKF_POS_VERT_ABS
    if e.gps_checks_ok:
        flags |= mavlink.EKF_PRED_POS_HORIZ_REL | mavlink.EKF_PRED_POS_HORIZ_ABS
    if e.const_pos_mode:
        flags |= mavlink.EKF_CONST_POS_MODE
    if e.gps_glitching:             # EKF3 sets it from gps_glitching; PX4 ESTIMATOR_GPS_GLITCH, same bit
        flags |= mavlink.EKF_GPS_GLITCHING
    return flags


def ekf_status_report(s: VehicleStatus):
    """ArduPilot's EKF_STATUS_REPORT: DroneKit's is_armable needs PRED_POS_HORIZ_ABS.  The
    variances are the square roots of the innovation test ratios, as EKF3 sends them
    (below 0.5 good, FS_EKF_THRESH 0.8)."""
    e = s.estimator
    if e is not None:
        return mavlink.MAVLink_ekf_status_report_message(
            estimator_flags(e), e.vel_ratio, e.pos_ratio, e.hgt_ratio, e.mag_ratio, 0.0, 0.0)
    flags = estimate_flags(s)
    var = USABLE_VARIANCE if flags else 1.0
    return mavlink.MAVLink_ekf_status_report_message(flags, var, var, var, var, 0.0, 0.0)


def estimator_status(s: VehicleStatus):
    """PX4's ESTIMATOR_STATUS (test ratios below 1 when usable)."""
    e = s.estimator
    if e is not None:
        # ESTIMATOR_STATUS_FLAGS share EKF_STATUS_FLAGS' bits up to 512; above they differ:
        # 1024 is ESTIMATOR_GPS_GLITCH (EKF_UNINITIALIZED there), and there is no
        # uninitialised bit (an unaligned estimator reports no flags)
        ekf = estimator_flags(e)
        flags = (ekf & 0x3FF) | (mavlink.ESTIMATOR_GPS_GLITCH if ekf & mavlink.EKF_GPS_GLITCHING else 0)
        return mavlink.MAVLink_estimator_status_message(
            s.t_us & 0xFFFFFFFFFFFFFFFF, flags, e.vel_ratio ** 2, e.pos_ratio ** 2,
            e.hgt_ratio ** 2, e.mag_ratio ** 2, 0.0, 0.0,
            min(e.pos_horiz_accuracy_m, 1e6), min(e.pos_vert_accuracy_m, 1e6))
    flags = estimate_flags(s)
    ratio = USABLE_VARIANCE if flags else 1.0
    return mavlink.MAVLink_estimator_status_message(
        s.t_us & 0xFFFFFFFFFFFFFFFF, flags, ratio, ratio, ratio, ratio, ratio, 0.0, 0.5, 0.5)
