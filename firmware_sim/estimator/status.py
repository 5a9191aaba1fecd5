"""What the estimator says about itself, for the arming checks and the telemetry."""
from __future__ import annotations

from typing import NamedTuple


class EstimatorStatus(NamedTuple):
    aligned: bool               # attitude initialised from accelerometer and magnetometer
    attitude_ok: bool           # aligned and settled
    velocity_horiz_ok: bool
    velocity_vert_ok: bool
    pos_horiz_ok: bool          # fusing GPS (absolute horizontal position)
    pos_vert_ok: bool           # fusing a height (barometer or GPS)
    gps_checks_ok: bool         # the GPS passes the pre-use checks now (PRED_POS_HORIZ_ABS)
    const_pos_mode: bool        # no horizontal aiding: the position is held (fake fusion)
    vel_ratio: float            # innovation test ratios, sqrt(innov^2 / (gate^2 S)): < 1 passes
    pos_ratio: float
    hgt_ratio: float
    mag_ratio: float
    pos_horiz_accuracy_m: float # 1-sigma from the covariance
    pos_vert_accuracy_m: float
    gyro_ok: bool               # each sensor's data arrives (SYS_STATUS health)
    accel_ok: bool
    mag_ok: bool
    baro_ok: bool
    gps_ok: bool                # fresh 3D fix and used by the estimator
    gps_glitching: bool = False # using the GPS and its last fix rejected (EKF3's gps_glitching)
    baro_fault: str = ""        # "" healthy, "TIMEOUT" no new sample, "STALE" the same value
                                # over and over (PX4's DataValidator flags)
    hgt_source: str = "baro"    # what the height is fused from: "baro", "gps", "" nothing
    resets: int = 0             # position / height resets to a measurement so far
    mag_fault: str = ""         # as baro_fault, for the compass


class PositionResets(NamedTuple):
    """The estimator's position resets, as the EKFs report them (PX4 EKF2's
    vehicle_local_position xy_reset_counter / delta_xy and z_reset_counter / delta_z;
    ArduPilot EKF3's getLastPosNorthEastReset / getLastPosDownReset, the time of the last
    reset and its shift): how many so far and the jump of the last one in the position the
    cascade reads [m; paper ground frame: x north, y west, z up].  Replaced only when a
    reset happens (navigation.py's reset functions), so a reader compares the counts."""
    xy_count: int = 0
    dx_m: float = 0.0
    dy_m: float = 0.0
    z_count: int = 0
    dz_m: float = 0.0


NO_RESETS = PositionResets()

NOT_STARTED = EstimatorStatus(False, False, False, False, False, False, False, True,
                              0.0, 0.0, 0.0, 0.0, float("inf"), float("inf"),
                              False, False, False, False, False)
