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
"""
from __future__ import annotations

import math
from collections import deque

from firmware_sim import atmosphere, frames
from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.estimator.attitude import AttitudeFilter, euler_of_rotation
from firmware_sim.estimator.navigation import Navigation
from firmware_sim.estimator.params import ESTIMATOR_PARAMS
from firmware_sim.estimator.status import NOT_STARTED, EstimatorStatus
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
_NAN_ESTIMATE = Estimate(*([NAN] * 12))


class Estimator:
    def __init__(self, params, origin: tuple[float, float, float]):
        """params: a store with ESTIMATOR_PARAMS (added if missing); origin: the local
        frame's origin (the boot position) [deg, deg, m AMSL]."""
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
        if not (gyro_ok and accel_ok):
            return self.estimate         # nothing to propagate with: the last solution stands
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
        z = atmosphere.altitude_m(b.pressure_pa) - self.origin[2]
        nav = self.nav
        nav.predict_covariance(t_us, *self._q())
        r = self.params["EST_BARO_NSE"] ** 2
        ratio = nav.fuse((2,), 0, (z - nav.x[2][0],), r, nav.P_v)
        self.hgt_ratio = math.sqrt(ratio)
        if ratio <= 1.0:
            self._baro_fused_us = t_us

    def _fuse_gps(self, raw: RawSensors, t_us: int) -> None:
        fix = raw.gps
        if fix is None or fix.seq == self._gps_seq:
            return
        self._gps_seq, self._gps_rx_us = fix.seq, t_us
        p = self.params
        self._gps_3d = fix.fix_type >= 3 and math.isfinite(fix.lat_deg)
        good = self._gps_3d and fix.satellites >= MIN_SATS and fix.hdop <= MAX_HDOP
        if not good:
            self._gps_good_since = None
            self._gps_track.clear()
            return
        if self._gps_good_since is None:
            self._gps_good_since = t_us
        n, e, d = frames.ned_from_global(fix.lat_deg, fix.lon_deg, fix.alt_m, *self.origin)
        pos = frames.paper_from_ned(n, e, d)
        vel = frames.paper_from_ned(fix.vn_m_s, fix.ve_m_s, fix.vd_m_s)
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
            return
        nav.predict_covariance(t_us, *self._q())
        r_p, r_v = sp * sp, sv * sv
        rp = nav.fuse((0, 1), 0, (pos[0] - past[1], pos[1] - past[2]), r_p, nav.P_h)
        rv = nav.fuse((0, 1), 1, (vel[0] - past[4], vel[1] - past[5]), r_v, nav.P_h)
        rvz = nav.fuse((2,), 1, (vel[2] - past[6],), r_v, nav.P_v)
        if raw.baro is None:         # the GPS is the height reference only without a baro
            rz = nav.fuse((2,), 0, (pos[2] - past[3],), (1.5 * sp) ** 2, nav.P_v)
            self.hgt_ratio = math.sqrt(rz)
            if rz <= 1.0:
                self._baro_fused_us = t_us
        self.pos_ratio = math.sqrt(rp)
        self.vel_ratio = math.sqrt(max(rv, rvz))
        if rp <= 1.0 or rv <= 1.0:
            self._gps_fused_us = t_us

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
        return EstimatorStatus(
            aligned=self.att.aligned, attitude_ok=attitude_ok,
            velocity_horiz_ok=attitude_ok and fusing, velocity_vert_ok=attitude_ok and height,
            pos_horiz_ok=attitude_ok and fusing, pos_vert_ok=attitude_ok and height,
            gps_checks_ok=attitude_ok and (fusing or checks), const_pos_mode=not fusing,
            vel_ratio=self.vel_ratio, pos_ratio=self.pos_ratio, hgt_ratio=self.hgt_ratio,
            mag_ratio=min(self.att.mag_ratio, 10.0),
            pos_horiz_accuracy_m=h_acc, pos_vert_accuracy_m=v_acc,
            gyro_ok=gyro_ok, accel_ok=accel_ok,
            mag_ok=t_us - self._mag_rx_us <= STALE_US, baro_ok=t_us - self._baro_rx_us <= STALE_US,
            gps_ok=gps_fresh and fusing)
