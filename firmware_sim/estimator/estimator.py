"""The navigation solution the cascade flies on, from the raw sensors (realistic mode).

`Estimator(params, origin).update(raw, t_us)` is called by the Firmware at every control
tick (400 Hz) with that tick's RawSensors and returns the Estimate; `status(t_us)` says
what is usable (EKF_STATUS_REPORT / ESTIMATOR_STATUS flags, the arming checks, SYS_STATUS
health).  Two parts (attitude.py, navigation.py), the way PX4 flew before EKF2
(attitude_estimator_q + local_position_estimator) and ArduPilot before EKF (DCM +
AP_InertialNav): a complementary attitude filter, and per-axis Kalman filters for position
and velocity driven by the accelerometer rotated with that attitude.  README "Sensors and
estimator" has the figures (error against truth, cost) that chose it over a full EKF.

Life cycle, in vehicle time:
- align at the first IMU and magnetometer readings (roll, pitch from gravity, yaw from the
  field); the attitude is usable ALIGN_S later; the horizontal position is held (a fake
  position measurement, PX4's fuseFakePosition) until the GPS is used;
- the GPS is used once it has passed its checks (3D fix, >= 6 satellites, HDOP <= 2.5:
  EKF3's calcGpsGoodToAlign, PX4's EKF2_GPS_CHECK) for EST_GPS_CHECK seconds: the first
  use resets the horizontal position and velocity to it;
- without an accepted GPS fusion for EST_NOAID_TOUT (a GPS loss), position and velocity
  are no longer valid and the position is held again; the next usable fix resets it.
- the barometer is fused whenever it reports (the height reference, as EK3_SRC1_POSZ = 1).

What it does about a failing sensor (issue 11 part 3: mavquad/sim/sensors/faults.py makes
them fail):
- every innovation is gated at 5 sigma (navigation.py): a GPS or barometer jump is
  rejected, its test ratio shows (EKF_STATUS_REPORT / ESTIMATOR_STATUS), and while the
  GPS is used with its last fix rejected the status says `gps_glitching` (EKF3's flag of
  that name, which ArduCopter announces: firmware_sim/commander/failsafes.py);
- a fix that does not follow from the one before (moved more than max(GPS_JUMP_M, 10
  h_acc) beyond what their velocities explain) fails the GPS checks: the GPS is not used
  again until its fixes agree for EST_GPS_CHECK s (garbage never does);
- a measurement rejected for RESET_S while the rest agrees, and agreeing with itself
  (each rejected innovation within 5 sigma of the one before: consistently wrong, or the
  estimate drifting off a good measurement, not garbage),
  is believed: the horizontal
  position (velocity still fused) or the height is reset to it (EKF2's reset_timeout_max,
  7 s; EKF3 waits 10 s, gpsRetryTimeNoTAS_ms / hgtRetryTimeMode0_ms), so a GPS that is
  consistently wrong moves the estimate after 7 s, as on the real ones;
- the barometer is failed after STALE_US without a new sample (TIMEOUT) or after
  STALE_COUNT samples of exactly the same pressure (STALE: a real sensor's noise never
  repeats; PX4's DataValidator, VALUE_EQUAL_COUNT_DEFAULT 100).  With
  `gps_height_fallback` (the px4 profile: EKF2_HGT_REF is GNSS by default, and EKF2 keeps
  the GNSS height when the baro fails) the GPS height is fused while the baro is failed;
  without (the ardupilot profile: EKF3 with EK3_SRC1_POSZ = 1 falls back *to* the baro,
  never from it, AP_NavEKF3_PosVelFusion.cpp selectHeightForFusion) the height is dead
  reckoned on the accelerometer and the GPS vertical velocity, and a stuck baro is fused.
  The compass the same way: with the STALE check (px4) a compass that repeats itself
  STALE_COUNT times is no longer fused (the heading rides on the gyro).
"""
from __future__ import annotations

import math
from collections import deque

from firmware_sim import atmosphere, frames
from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.estimator.attitude import AttitudeFilter, euler_of_rotation
from firmware_sim.estimator.navigation import Navigation
from firmware_sim.estimator.params import ESTIMATOR_PARAMS
from firmware_sim.estimator.status import NO_RESETS, NOT_STARTED, EstimatorStatus, PositionResets
from firmware_sim.types import Estimate, RawSensors

NAN = math.nan
ALIGN_S = 1.0                  # attitude settling time after alignment
FAKE_POS_PERIOD_US = 200_000   # PX4 fuses its fake position at the GPS rate
FAKE_POS_NOISE_M = 0.5         # PX4 EKF2 fake position noise
STALE_US = 500_000             # a slow sensor silent this long is unhealthy
GPS_STALE_US = 1_000_000
MIN_SATS, MAX_HDOP = 6, 2.5    # EKF3 calcGpsGoodToAlign
TILT_BASELINE_FIXES = 5        # GPS tilt reference: velocity change over 5 fixes (1 s at 5 Hz)
STILL_RAD_S = 0.05             # gyro calibration: every reading within this of zero (3 deg/s)
GPS_JUMP_M = 5.0               # a fix this far (or 10 h_acc) from where the last one said
GPS_JUMP_MAX_GAP_US = 2_000_000  # fixes further apart are not compared
RESET_S = 7.0                  # a measurement rejected this long is believed (EKF2 reset_timeout_max)
STALE_COUNT = 100              # identical readings in a row: STALE (PX4 DataValidator)
_NAN_ESTIMATE = Estimate(*([NAN] * 12))


class Estimator:
    def __init__(self, params, origin: tuple[float, float, float], gps_height_fallback: bool = True):
        """params: a store with ESTIMATOR_PARAMS (added if missing); origin: the local
        frame's origin (the boot position) [deg, deg, m AMSL]; gps_height_fallback: fuse
        the GPS height while the barometer has failed (PX4 EKF2; ArduPilot EKF3 does not)."""
        self.gps_height_fallback = gps_height_fallback
        # PX4's sensors module (DataValidator) also fails a baro or compass that repeats
        # itself (STALE); ArduPilot has no such check: the same flag, the px4 profile's
        self.stale_checks = gps_height_fallback
        missing = [d for d in ESTIMATOR_PARAMS if d.name not in params]
        if missing:
            params.add(missing)
        self.params = params
        self.origin = (float(origin[0]), float(origin[1]), float(origin[2]))
        self.att = AttitudeFilter()
        self.nav: Navigation | None = None
        self.t_align_us: int | None = None
        self.estimate = _NAN_ESTIMATE
        self._last_t_us: int | None = None
        self._imu_ok = (False, False)
        self._mag_seq = self._baro_seq = self._gps_seq = -1
        self._mag_rx_us = self._baro_rx_us = self._gps_rx_us = -10 ** 12
        self._gps_3d = False
        self._gps_good_since: int | None = None
        self._fusing = False
        self._gps_fused_us = -10 ** 12
        self._baro_fused_us = -10 ** 12
        self._fake_due_us = 0
        self._held_xy = (0.0, 0.0)
        self.vel_ratio = self.pos_ratio = self.hgt_ratio = 0.0
        self._tilt_corr = None            # ground-frame tilt correction from the GPS [rad/s]
        self._tilt_corr_us = -10 ** 12
        self._gps_track: deque = deque(maxlen=TILT_BASELINE_FIXES + 1)
        self._gyro_sum = [0.0, 0.0, 0.0, 0]     # boot gyro calibration: sums, count
        self._gps_prev = None                   # (t_us, pos, vel) of the last fix, for the jump check
        self._gps_glitching = False
        self._pos_rejected_since: int | None = None
        self._hgt_rejected_since: int | None = None
        self._pos_inn0 = (0.0, 0.0)
        self._hgt_inn0 = 0.0
        self._baro_last_pa = self._mag_last_x = math.nan
        self._baro_same = self._mag_same = 0
        self.resets = 0
        self._weights = ()
        self._status_key = None
        self._status = NOT_STARTED
        self._read_params()
        params.subscribe(lambda name, _v: self._read_params()
                         if name.startswith(("ATT_W_", "EST_")) else None)
        self.gyro_calibrated: bool | None = None   # None: in progress; False: the vehicle moved

    # --- one control tick --------------------------------------------------------------
    def update(self, raw: RawSensors, t_us: int) -> Estimate:
        imu = raw.imu
        if imu is None:
            gyro_ok = accel_ok = False
        else:
            gx, gy, gz, fx, fy, fz, dt, _ = imu        # unpacked once: the 400 Hz path
            gyro_ok = math.isfinite(gx + gy + gz)
            accel_ok = math.isfinite(fx + fy + fz)
        self._imu_ok = (gyro_ok, accel_ok)
        mag = raw.mag
        new_mag = None
        if mag is not None and mag.seq != self._mag_seq:
            self._mag_seq, self._mag_rx_us = mag.seq, t_us
            new_mag = (mag.x_gauss, mag.y_gauss, mag.z_gauss)
            if new_mag[0] == self._mag_last_x:             # 100 Hz: the STALE check
                self._mag_same += 1
                if self._mag_same >= STALE_COUNT and self.stale_checks:
                    new_mag = None                         # failed: the heading on the gyro alone
            else:
                self._mag_last_x, self._mag_same = new_mag[0], 0
        if not (gyro_ok and accel_ok):
            b = raw.baro                 # nothing to propagate with: the last solution stands;
            if b is not None and b.seq != self._baro_seq:
                self._baro_rx_us = t_us  # the barometer still reports (it has not failed)
            return self.estimate
        if not self.att.aligned:
            self._align(raw, new_mag, t_us)
        if self.gyro_calibrated is None:
            self._calibrate_gyro(imu, t_us)
        att = self.att
        tilt = self._tilt_corr if t_us - self._tilt_corr_us < GPS_STALE_US else None
        w = self._weights
        att.update(gx, gy, gz, fx, fy, fz, new_mag, tilt, dt, w[0], w[1], w[2], w[3])
        R = att.R
        nav = self.nav
        nav.predict(t_us, R[0] * fx + R[1] * fy + R[2] * fz, R[3] * fx + R[4] * fy + R[5] * fz,
                    R[6] * fx + R[7] * fy + R[8] * fz - GRAVITY_M_S2, dt, GRAVITY_M_S2)
        baro, gps = raw.baro, raw.gps
        if baro is not None and baro.seq != self._baro_seq:
            self._fuse_baro(raw, t_us)
        if gps is not None and gps.seq != self._gps_seq:
            self._fuse_gps(raw, t_us)
        if self._fusing and t_us - self._gps_fused_us > w[4]:
            self._fusing = False                       # GPS lost: dead reckoning has ended
            self._held_xy = (nav.x[0][0], nav.x[1][0])
        if not self._fusing and t_us >= self._fake_due_us:
            self._fake_due_us = t_us + FAKE_POS_PERIOD_US
            self._fuse_fake_position(t_us)
        (X, Y, Z), (lx, ly, lz) = nav.x, nav.lag       # nav.output(i), written out
        phi, theta, psi = euler_of_rotation(R)
        wx, wy, wz = att.rates
        self.estimate = Estimate(X[0] - lx[0], Y[0] - ly[0], Z[0] - lz[0],
                                 X[1] - lx[1], Y[1] - ly[1], Z[1] - lz[1],
                                 phi, theta, psi, wx, wy, wz)
        self._last_t_us = t_us
        return self.estimate

    def _read_params(self) -> None:
        """The parameters the 400 Hz path reads, as floats (a store lookup costs more than
        the arithmetic); refreshed on every change."""
        p = self.params
        self._weights = (p["ATT_W_ACC"], p["ATT_W_MAG"], p["ATT_W_GYRO_BIAS"],
                         math.radians(p["EST_MAG_DEC"]), p["EST_NOAID_TOUT"] * 1e6)

    def _align(self, raw: RawSensors, mag, t_us: int) -> None:
        imu = raw.imu
        self.att.align(imu.ax_m_s2, imu.ay_m_s2, imu.az_m_s2, mag, math.radians(self.params["EST_MAG_DEC"]))
        z0 = 0.0
        if raw.baro is not None:
            z0 = atmosphere.altitude_m(raw.baro.pressure_pa) - self.origin[2]
        self.nav = Navigation((0.0, 0.0, z0), (0.0, 0.0, 0.0), 100.0, 1.0, 0.01)
        self.t_align_us = t_us

    def _calibrate_gyro(self, imu, t_us: int) -> None:
        """The start-up gyro calibration (ArduPilot INS_GYR_CAL = 1, AP_InertialSensor
        init_gyro): the mean rate over ALIGN_S is the bias, if the vehicle kept still
        (every reading within STILL_RAD_S); else the filter learns the bias in flight."""
        g = (imu.gx_rad_s, imu.gy_rad_s, imu.gz_rad_s)
        if max(abs(v) for v in g) > STILL_RAD_S:
            self.gyro_calibrated = False
            return
        acc = self._gyro_sum
        for i in range(3):
            acc[i] += g[i]
        acc[3] += 1
        if t_us - self.t_align_us >= ALIGN_S * 1e6:
            self.att.bias = [acc[i] / acc[3] for i in range(3)]
            self.gyro_calibrated = True

    def _q(self) -> tuple[float, float]:
        p = self.params
        return p["EST_ACC_NSE"] ** 2, p["EST_ABIAS_NSE"] ** 2

    def _fuse_baro(self, raw: RawSensors, t_us: int) -> None:
        b = raw.baro
        if b is None or b.seq == self._baro_seq:
            return
        self._baro_seq, self._baro_rx_us = b.seq, t_us
        pa = b.pressure_pa
        if pa == self._baro_last_pa:
            self._baro_same += 1
        else:
            self._baro_last_pa, self._baro_same = pa, 0
        if self._baro_same >= STALE_COUNT and self.stale_checks:
            return                              # failed STALE: the GPS height stands in
        if not 1.0 <= pa <= 1.2e6:
            return                              # not a pressure (below any sensor's range)
        z = atmosphere.altitude_m(pa) - self.origin[2]
        nav = self.nav
        nav.predict_covariance(t_us, *self._q())
        r = self.params["EST_BARO_NSE"] ** 2
        ratio = nav.fuse((2,), 0, (z - nav.x[2][0],), r, nav.P_v)
        self.hgt_ratio = math.sqrt(ratio)
        inn = z - nav.x[2][0]
        if ratio <= 1.0:
            self._baro_fused_us = t_us
            self._hgt_rejected_since = None
        elif self._hgt_rejected_since is None or not self._consistent(inn, self._hgt_inn0, r):
            self._hgt_rejected_since, self._hgt_inn0 = t_us, inn     # (again): garbage never agrees
        elif t_us - self._hgt_rejected_since < RESET_S * 1e6:
            self._hgt_inn0 = inn
        else:
            nav.reset_vertical_position(z, r)   # believed at last (EKF3 ResetHeight)
            self._hgt_rejected_since = None
            self._baro_fused_us = t_us
            self.resets += 1

    @staticmethod
    def _consistent(inn: float, inn0: float, r: float) -> bool:
        """A rejected measurement agrees with the one rejected before it (within 5 sigma of
        the measurement noise): consistently wrong (or the estimate drifting away from a
        good one), which the filters reset to, not garbage."""
        return (inn - inn0) ** 2 <= 50.0 * r      # 5 sigma of a difference of two

    def baro_fault(self, t_us: int) -> str:
        """"" while the barometer is healthy, "TIMEOUT" (no new sample for STALE_US) or
        "STALE" (STALE_COUNT identical pressures in a row)."""
        if t_us - self._baro_rx_us > STALE_US:
            return "TIMEOUT"
        return "STALE" if self.stale_checks and self._baro_same >= STALE_COUNT else ""

    def _gps_height(self, t_us: int) -> bool:
        """The GPS height is fused: the fallback is on and the barometer failed."""
        return self.gps_height_fallback and self.baro_fault(t_us) != ""

    def _fuse_gps(self, raw: RawSensors, t_us: int) -> None:
        fix = raw.gps
        if fix is None or fix.seq == self._gps_seq:
            return
        self._gps_seq, self._gps_rx_us = fix.seq, t_us
        p = self.params
        self._gps_3d = fix.fix_type >= 3 and math.isfinite(fix.lat_deg)
        good = self._gps_3d and fix.satellites >= MIN_SATS and fix.hdop <= MAX_HDOP
        if good:
            n, e, d = frames.ned_from_global(fix.lat_deg, fix.lon_deg, fix.alt_m, *self.origin)
            pos = frames.paper_from_ned(n, e, d)
            vel = frames.paper_from_ned(fix.vn_m_s, fix.ve_m_s, fix.vd_m_s)
            prev, self._gps_prev = self._gps_prev, (t_us, pos, vel)
            if prev is not None and t_us - prev[0] <= GPS_JUMP_MAX_GAP_US:
                # the jump check: where the last fix and the two velocities put this one
                h = 0.5 * (t_us - prev[0]) * 1e-6
                p0, v0 = prev[1], prev[2]
                ex, ey, ez = (pos[i] - p0[i] - h * (vel[i] + v0[i]) for i in range(3))
                limit = max(GPS_JUMP_M, 10.0 * fix.h_acc_m) if math.isfinite(fix.h_acc_m) else GPS_JUMP_M
                good = ex * ex + ey * ey + ez * ez <= limit * limit
        if not good:
            self._gps_good_since = None
            self._gps_track.clear()
            if self._fusing:
                self._gps_glitching = True
            return
        if self._gps_good_since is None:
            self._gps_good_since = t_us
        nav = self.nav
        delay_s = p["EST_GPS_DELAY"] * 1e-3
        past = nav.past(t_us - int(delay_s * 1e6))
        self._track_tilt(t_us, vel, past, p["ATT_W_ACC"])
        if t_us - self._gps_good_since < p["EST_GPS_CHECK"] * 1e6:
            return
        sp, sv = p["EST_GPS_P_NSE"], p["EST_GPS_V_NSE"]
        if not self._fusing:
            # first use, or after a loss: jump to the fix, moved on by its delay
            nav.reset_horizontal((pos[0] + vel[0] * delay_s, pos[1] + vel[1] * delay_s),
                                 (vel[0], vel[1]), sp * sp, sv * sv)
            self._fusing = True
            self._gps_fused_us = t_us
            self._gps_glitching = False
            self._pos_rejected_since = None
            return
        nav.predict_covariance(t_us, *self._q())
        r_p, r_v = sp * sp, sv * sv
        rp = nav.fuse((0, 1), 0, (pos[0] - past[1], pos[1] - past[2]), r_p, nav.P_h)
        rv = nav.fuse((0, 1), 1, (vel[0] - past[4], vel[1] - past[5]), r_v, nav.P_h)
        rvz = nav.fuse((2,), 1, (vel[2] - past[6],), r_v, nav.P_v)
        if self._gps_height(t_us):   # the GPS stands in for a failed barometer (EKF2)
            rz = nav.fuse((2,), 0, (pos[2] - past[3],), (1.5 * sp) ** 2, nav.P_v)
            self.hgt_ratio = math.sqrt(rz)
            if rz <= 1.0:
                self._baro_fused_us = t_us
            elif t_us - self._baro_fused_us >= RESET_S * 1e6:
                nav.reset_vertical_position(pos[2] + vel[2] * delay_s, (1.5 * sp) ** 2)
                self._baro_fused_us = t_us
                self.resets += 1
        self.pos_ratio = math.sqrt(rp)
        self.vel_ratio = math.sqrt(max(rv, rvz))
        self._gps_glitching = rp > 1.0 or rv > 1.0
        if rp <= 1.0 or rv <= 1.0:
            self._gps_fused_us = t_us
        inn = (pos[0] - past[1], pos[1] - past[2])
        if rp <= 1.0:
            self._pos_rejected_since = None
        elif (self._pos_rejected_since is None or not self._consistent(inn[0], self._pos_inn0[0], r_p)
              or not self._consistent(inn[1], self._pos_inn0[1], r_p)):
            self._pos_rejected_since, self._pos_inn0 = t_us, inn
        elif t_us - self._pos_rejected_since < RESET_S * 1e6 or rv > 1.0:
            self._pos_inn0 = inn
        else:
            # the velocity agrees, the position has not for RESET_S: believe it (EKF2's
            # resetHorizontalPositionToGnss, EKF3's ResetPosition after gpsRetryTime)
            nav.reset_horizontal((pos[0] + vel[0] * delay_s, pos[1] + vel[1] * delay_s),
                                 (nav.x[0][1], nav.x[1][1]), r_p, nav.P_h.P[1][1])
            self._pos_rejected_since = None
            self._gps_glitching = False
            self.resets += 1

    def _track_tilt(self, t_us: int, vel, past, w_acc: float) -> None:
        """The tilt reference in flight (ArduPilot AP_AHRS_DCM drift_correction's GPS
        acceleration): over the last TILT_BASELINE_FIXES fixes, the GPS velocity change
        plus gravity is what the rotated specific force should have integrated to, S over
        the same (delayed) interval; the angle between them is the tilt error, and the
        attitude filter turns at w_acc times it until the next fix.  A multirotor's
        accelerometer alone cannot tell tilt in accelerated flight (without drag it reads
        the thrust only, along the body z axis)."""
        track = self._gps_track
        track.append((past[0], vel, (past[7], past[8], past[9])))
        if len(track) <= TILT_BASELINE_FIXES:
            return
        t0, v0, s0 = track[0]
        dt = (past[0] - t0) * 1e-6
        if dt <= 0.0:
            return
        ex, ey, ez = vel[0] - v0[0], vel[1] - v0[1], vel[2] - v0[2] + GRAVITY_M_S2 * dt
        mx, my, mz = past[7] - s0[0], past[8] - s0[1], past[9] - s0[2]
        n = math.sqrt((ex * ex + ey * ey + ez * ez) * (mx * mx + my * my + mz * mz))
        if n <= 0.0:
            return
        k = w_acc / n
        self._tilt_corr = (k * (my * ez - mz * ey), k * (mz * ex - mx * ez), k * (mx * ey - my * ex))
        self._tilt_corr_us = t_us

    def _fuse_fake_position(self, t_us: int) -> None:
        nav = self.nav
        nav.predict_covariance(t_us, *self._q())
        hx, hy = self._held_xy
        r = FAKE_POS_NOISE_M ** 2
        nav.fuse((0, 1), 0, (hx - nav.x[0][0], hy - nav.x[1][0]), r, nav.P_h)

    # --- what it says about itself -------------------------------------------------------
    @property
    def position_resets(self) -> PositionResets:
        """The position resets so far and the last one's jump [m; paper ground frame]
        (navigation.py sets them in its reset functions only, nothing per tick): the modes
        compare the counts once per position step and move their setpoints by the jump as
        the autopilots do (firmware_sim/modes/base.py Mode.estimator_reset)."""
        nav = self.nav
        return nav.resets if nav is not None else NO_RESETS

    def status(self, t_us: int) -> EstimatorStatus:
        """The status now (kept until the next update or a later time: the telemetry and
        the arming checks ask several times per tick)."""
        key = (t_us, self._last_t_us)
        if key == self._status_key:
            return self._status
        self._status_key = key
        self._status = self._compute_status(t_us)
        return self._status

    def _compute_status(self, t_us: int) -> EstimatorStatus:
        if self.nav is None:
            return NOT_STARTED._replace(gyro_ok=self._imu_ok[0], accel_ok=self._imu_ok[1],
                                        mag_ok=t_us - self._mag_rx_us <= STALE_US,
                                        baro_ok=t_us - self._baro_rx_us <= STALE_US)
        gyro_ok, accel_ok = self._imu_ok
        attitude_ok = (self.att.aligned and gyro_ok and accel_ok
                       and t_us - self.t_align_us >= ALIGN_S * 1e6)
        fusing = self._fusing
        height = t_us - self._baro_fused_us <= 1_000_000 or fusing
        gps_fresh = t_us - self._gps_rx_us <= GPS_STALE_US and self._gps_3d
        checks = gps_fresh and self._gps_good_since is not None
        nav = self.nav
        dt = (t_us - nav.t_cov_us) * 1e-6 if nav.t_cov_us is not None else 0.0
        qa, qb = self._q()
        # the covariance now, from its last prediction (the accuracy grows while unaided)
        grow = qa * dt ** 3 / 3.0 + 2.0 * dt * nav.P_h.P[0][1] + dt * dt * nav.P_h.P[1][1]
        h_acc = math.sqrt(max(0.0, nav.P_h.P[0][0] + grow))
        v_acc = math.sqrt(max(0.0, nav.P_v.P[0][0]))
        mag_fault = ("TIMEOUT" if t_us - self._mag_rx_us > STALE_US else
                     ("STALE" if self._mag_same >= STALE_COUNT and self.stale_checks else ""))
        baro_ok = t_us - self._baro_rx_us <= STALE_US          # baro_fault(), written out
        if baro_ok and (self._baro_same < STALE_COUNT or not self.stale_checks):
            baro_fault, hgt_source = "", "baro"
        else:
            baro_fault = "STALE" if baro_ok else "TIMEOUT"
            hgt_source = "gps" if self.gps_height_fallback and fusing else ""
        a_fusing = attitude_ok and fusing
        a_height = attitude_ok and height
        # positional, in the field order (a 23-field keyword call costs a third more)
        return EstimatorStatus(
            self.att.aligned, attitude_ok, a_fusing, a_height, a_fusing, a_height,
            attitude_ok and (fusing or checks), not fusing,
            self.vel_ratio, self.pos_ratio, self.hgt_ratio, min(self.att.mag_ratio, 10.0),
            h_acc, v_acc, gyro_ok, accel_ok, mag_fault == "", baro_fault == "",
            gps_fresh and fusing, fusing and self._gps_glitching, baro_fault, hgt_source, self.resets,
            mag_fault)
