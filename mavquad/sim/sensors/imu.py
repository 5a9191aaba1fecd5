"""The IMU: gyro and accelerometer [paper body frame FLU].

A reading is what an IMU driver hands the autopilot: the mean of the sensor's samples over
the interval since the previous reading (PX4's sensor_imu integrates delta angles and
delta velocities the same way).  Per axis, for an interval dt:

    gyro  = (1 + scale) w_true + b_g + n,   n ~ N(0, (N_g^2 / dt)),   b_g += q_g sqrt(dt) N(0, 1)
    accel = (1 + scale) f_true + b_a + n,   n ~ N(0, (N_a^2 / dt)),   b_a += q_a sqrt(dt) N(0, 1)

clipped to the range.  N is the noise density (SIM_GYR1_RND / sqrt(physics rate): read at
every physics tick the noise is SIM_GYR1_RND itself; read at 400 Hz it is the noise of the
mean of 2.5 samples), q the bias random walk; the bias starts at a seeded turn-on value
plus the fixed SIM_ACC1_BIAS.  This is exact in distribution for white noise and a random
walk, and costs one set of draws per reading rather than per physics tick.

True rates are the plant's body rates at the reading; the true specific force is the mean
acceleration over the interval (the velocity difference, as a delta-velocity IMU measures
it) minus gravity, rotated into the body at the reading's attitude.
"""
from __future__ import annotations

import math

from firmware_sim import frames
from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.types import ImuReading

from mavquad.sim.sensors.noise import FaultField, NormalStream, body_from_ground
from mavquad.sim.sensors.params import SensorConfig

NAN = math.nan
IMU_TEMPERATURE_C = 25.0          # SIM_TEMP_START's default; no thermal model


class Imu:
    gyro_fault = FaultField()
    accel_fault = FaultField()

    def __init__(self, config: SensorConfig, normal: NormalStream):
        self.config = config
        self._n = normal
        self.gyro_fault = "ok"
        self.accel_fault = "ok"
        n = normal.next
        sd = config.gyro_bias_sd_rad_s
        self.gyro_bias = [sd * n(), sd * n(), sd * n()]
        sd = config.acc_bias_sd_m_s2
        self._acc_turn_on = [sd * n(), sd * n(), sd * n()]
        self.acc_bias = list(self._acc_turn_on)
        self._fixed_frd = self._fixed_flu = None
        self._const = None
        self._t_prev_us: int | None = None
        self._v_prev = None
        self.last: ImuReading | None = None

    @property
    def accel_bias_flu(self) -> tuple[float, float, float]:
        """The accelerometer's bias now, fixed part included [m/s^2; FLU]."""
        fixed = self.config.acc_bias_frd_m_s2
        if fixed != self._fixed_frd:
            self._fixed_frd, self._fixed_flu = fixed, frames.paper_body_from_frd(*fixed)
        fx, fy, fz = self._fixed_flu
        b = self.acc_bias
        return (b[0] + fx, b[1] + fy, b[2] + fz)

    def _constants(self, c: SensorConfig) -> tuple:
        """What read() needs of the configuration, computed once per configuration."""
        fixed = frames.paper_body_from_frd(*c.acc_bias_frd_m_s2)
        self._const = (c, c.gyro_bias_rw, c.acc_bias_rw, c.gyro_density, c.acc_density,
                       1.0 + c.gyro_scale, c.gyro_max_rad_s, 1.0 + c.acc_scale, c.acc_max_m_s2,
                       fixed, 1.0 / c.physics_hz)
        return self._const

    def read(self, t_us: int, state) -> ImuReading | None:
        """The reading at t_us from the plant state (12 elements, paper frame).  The hot
        path of realistic sensors (400 Hz): written out in floats, one block of draws."""
        k = self._const
        if k is None or k[0] is not self.config:
            k = self._constants(self.config)
        _, rw_g, rw_a, dens_g, dens_a, gs, gmax, s, amax, (ox, oy, oz), dt0 = k
        vx, vy, vz = state[3], state[4], state[5]
        if self._t_prev_us is None:
            dt = dt0
            ax = ay = az = 0.0
        else:
            dt = (t_us - self._t_prev_us) * 1e-6
            if dt <= 0.0:
                return self.last
            v0 = self._v_prev
            ax, ay, az = (vx - v0[0]) / dt, (vy - v0[1]) / dt, (vz - v0[2]) / dt
        self._t_prev_us, self._v_prev = t_us, (vx, vy, vz)
        n0, n1, n2, n3, n4, n5, n6, n7, n8, n9, n10, n11 = self._n.take(12)
        sqdt = math.sqrt(dt)
        # bias random walks over the interval
        kg, ka = rw_g * sqdt, rw_a * sqdt
        bg, ba = self.gyro_bias, self.acc_bias
        bg[0] += kg * n0
        bg[1] += kg * n1
        bg[2] += kg * n2
        ba[0] += ka * n3
        ba[1] += ka * n4
        ba[2] += ka * n5
        sg, sa = dens_g / sqdt, dens_a / sqdt
        if self.gyro_fault == "off":
            gx = gy = gz = NAN
        else:
            gx = gs * state[9] + bg[0] + sg * n6
            gy = gs * state[10] + bg[1] + sg * n7
            gz = gs * state[11] + bg[2] + sg * n8
            if not (-gmax <= gx <= gmax and -gmax <= gy <= gmax and -gmax <= gz <= gmax):
                gx, gy, gz = _clip(gx, gmax), _clip(gy, gmax), _clip(gz, gmax)
        if self.accel_fault == "off":
            fx = fy = fz = NAN
        else:
            fx, fy, fz = body_from_ground(state[6], state[7], state[8], (ax, ay, az + GRAVITY_M_S2))
            fx = s * fx + ba[0] + ox + sa * n9
            fy = s * fy + ba[1] + oy + sa * n10
            fz = s * fz + ba[2] + oz + sa * n11
            if not (-amax <= fx <= amax and -amax <= fy <= amax and -amax <= fz <= amax):
                fx, fy, fz = _clip(fx, amax), _clip(fy, amax), _clip(fz, amax)
        self.last = ImuReading(gx, gy, gz, fx, fy, fz, dt, IMU_TEMPERATURE_C)
        return self.last


def _clip(v: float, limit: float) -> float:
    return limit if v > limit else (-limit if v < -limit else v)
