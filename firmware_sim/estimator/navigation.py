"""Position and velocity from the accelerometer, GPS and barometer: one linear Kalman
filter per ground axis with the state [position, velocity, accelerometer bias]:

    p' = v,   v' = a_meas - b + w_a,   b' = w_b          (paper ground frame, a_meas = R f - g)

The state is predicted at every IMU reading; the covariance only when a measurement
arrives, in one step over the time since its last prediction with the exact discrete
F(dt) and Q(dt) of this linear model (so the cost is per measurement, not per reading):

    F = [[1, dt, -dt^2/2], [0, 1, -dt], [0, 0, 1]]
    Q = qa [[dt^3/3, dt^2/2, 0], [dt^2/2, dt, 0], [0, 0, 0]]
      + qb [[dt^5/20, dt^4/8, -dt^3/6], [dt^4/8, dt^3/3, -dt^2/2], [-dt^3/6, -dt^2/2, dt]]

Measurements are scalar (position or velocity of one axis), fused one after the other.
North and west see the same measurements at the same times with the same noise, so they
share one covariance (and gain); up has its own.  A GPS fix is valid `delay` before it
arrives: its innovation is taken against the estimate of that time (a short history) and
the correction applied to the current state, as ArduPilot's pre-EKF AP_InertialNav did.
Each innovation is gated at 5 sigma and its test ratio innov^2 / (25 S) kept for the
status (EKF_STATUS_REPORT / ESTIMATOR_STATUS report the same ratios).

What the cascade reads (`output`) is the filter's state less the part of each correction
not yet spread out: a correction enters the output over OUTPUT_TAU_S (first order), as
the output predictors of EKF2 (EKF2_TAU_POS / EKF2_TAU_VEL, 0.25 s) and EKF3 do, so a
5 Hz GPS update is not a 5 Hz step in the position and velocity the position loop
differentiates (with steps the hover tilt jittered 6.7 deg RMS, seed 1).
"""
from __future__ import annotations

from collections import deque

from firmware_sim.estimator.status import NO_RESETS, PositionResets

GATE_SIGMA = 5.0
OUTPUT_TAU_S = 0.25
HISTORY = 400              # IMU readings kept for delayed fusion (1 s at 400 Hz)


class Covariance:
    """P of [p, v, b] for one axis (or two that share it)."""

    def __init__(self, p_var: float, v_var: float, b_var: float):
        self.P = [[p_var, 0.0, 0.0], [0.0, v_var, 0.0], [0.0, 0.0, b_var]]

    def predict(self, dt: float, qa: float, qb: float) -> None:
        """P = F P F^T + Q over dt, written out (F and Q in the module docstring)."""
        if dt <= 0.0:
            return
        (p00, p01, p02), (_, p11, p12), (_, _, p22) = self.P
        h = -0.5 * dt * dt
        # A = F P (rows of F: [1, dt, h], [0, 1, -dt], [0, 0, 1])
        a00 = p00 + dt * p01 + h * p02
        a01 = p01 + dt * p11 + h * p12
        a02 = p02 + dt * p12 + h * p22
        a11 = p11 - dt * p12
        a12 = p12 - dt * p22
        # N = A F^T, symmetric
        n00 = a00 + dt * a01 + h * a02
        n01 = a01 - dt * a02
        n02 = a02
        n11 = a11 - dt * a12
        n12 = a12
        d2 = dt * dt
        d3, d4, d5 = d2 * dt, d2 * d2, d2 * d2 * dt
        q01 = qa * d2 / 2 + qb * d4 / 8
        q02, q12 = -qb * d3 / 6, -qb * d2 / 2
        n00 += qa * d3 / 3 + qb * d5 / 20
        n01 += q01
        n02 += q02
        n11 += qa * dt + qb * d3 / 3
        n12 += q12
        n22 = p22 + qb * dt
        self.P = [[n00, n01, n02], [n01, n11, n12], [n02, n12, n22]]

    def innovation_var(self, i: int, r: float) -> float:
        return self.P[i][i] + r

    def update(self, i: int, r: float) -> tuple[float, float, float]:
        """Fuse a measurement of state i with noise variance r: the gain K (3)."""
        P = self.P
        s = P[i][i] + r
        K = (P[0][i] / s, P[1][i] / s, P[2][i] / s)
        row = list(P[i])
        self.P = [[P[a][b] - K[a] * row[b] for b in range(3)] for a in range(3)]
        return K


class Navigation:
    """The three axes: state lists x[axis] = [p, v, b] [m, m/s, m/s^2; paper ground frame]."""

    def __init__(self, pos, vel, p_var: float, v_var: float, b_var: float):
        self.x = [[pos[i], vel[i], 0.0] for i in range(3)]
        self.P_h = Covariance(p_var, v_var, b_var)
        self.P_v = Covariance(p_var, v_var, b_var)
        self.t_cov_us: int | None = None
        self.history: deque = deque(maxlen=HISTORY)
        self.lag = [[0.0, 0.0] for _ in range(3)]      # correction not yet in the output (p, v)
        self.S = [0.0, 0.0, 0.0]      # integral of the rotated specific force R f [m/s; ground]
        self.resets: PositionResets = NO_RESETS    # set by the reset functions only

    def predict(self, t_us: int, ax: float, ay: float, az: float, dt: float, g: float) -> None:
        """One IMU reading: (ax, ay, az) = R f - g [m/s^2; ground frame] over dt (written
        out per axis: the 400 Hz path)."""
        S = self.S
        S[0] += ax * dt
        S[1] += ay * dt
        S[2] += (az + g) * dt
        h = 0.5 * dt * dt
        keep = 1.0 - min(1.0, dt / OUTPUT_TAU_S)
        X, Y, Z = self.x
        a = ax - X[2]
        X[0] += X[1] * dt + a * h
        X[1] += a * dt
        a = ay - Y[2]
        Y[0] += Y[1] * dt + a * h
        Y[1] += a * dt
        a = az - Z[2]
        Z[0] += Z[1] * dt + a * h
        Z[1] += a * dt
        lx, ly, lz = self.lag
        lx[0] *= keep
        lx[1] *= keep
        ly[0] *= keep
        ly[1] *= keep
        lz[0] *= keep
        lz[1] *= keep
        self.history.append((t_us, X[0], Y[0], Z[0], X[1], Y[1], Z[1], S[0], S[1], S[2]))

    def output(self, i: int) -> tuple[float, float]:
        """(position, velocity) of axis i as the cascade reads them."""
        s, lag = self.x[i], self.lag[i]
        return s[0] - lag[0], s[1] - lag[1]

    def past(self, t_us: int) -> tuple:
        """(t, px, py, pz, vx, vy, vz, Sx, Sy, Sz) of the newest stored reading at or before
        t_us (the oldest kept if t_us is older still)."""
        h = self.history
        for k in range(len(h) - 1, -1, -1):
            if h[k][0] <= t_us:
                return h[k]
        return h[0] if h else (t_us, *(s[0] for s in self.x), *(s[1] for s in self.x), *self.S)

    def predict_covariance(self, t_us: int, qa: float, qb: float) -> None:
        if self.t_cov_us is not None:
            dt = (t_us - self.t_cov_us) * 1e-6
            self.P_h.predict(dt, qa, qb)
            self.P_v.predict(dt, qa, qb)
        self.t_cov_us = t_us

    def fuse(self, axes, i: int, innovations, r: float, cov: Covariance) -> float:
        """Fuse one kind of measurement (i: 0 position, 1 velocity) on `axes` (sharing
        `cov`) with their innovations; returns the largest test ratio (> 1: rejected, nothing
        fused)."""
        s = cov.innovation_var(i, r)
        gate = GATE_SIGMA * GATE_SIGMA * s
        ratio = max(inn * inn / gate for inn in innovations)
        if ratio > 1.0:
            return ratio
        K = cov.update(i, r)
        for axis, inn in zip(axes, innovations):
            st, lag = self.x[axis], self.lag[axis]
            st[0] += K[0] * inn
            st[1] += K[1] * inn
            st[2] += K[2] * inn
            lag[0] += K[0] * inn
            lag[1] += K[1] * inn
        return ratio

    def reset_vertical_position(self, z: float, p_var: float) -> None:
        """Jump the height to a measurement (one rejected for too long, as EKF3's
        ResetHeight after hgtRetryTime): the velocity and the bias are kept; the height's
        covariance starts again from the measurement's.  The jump of the output (what the
        cascade reads) is counted in `resets`, as EKF2's z_reset_counter / delta_z."""
        r = self.resets
        self.resets = r._replace(z_count=r.z_count + 1, dz_m=z - (self.x[2][0] - self.lag[2][0]))
        self.x[2][0] = z
        self.lag[2][0] = 0.0
        P = self.P_v.P
        self.P_v.P = [[p_var, 0.0, 0.0], [0.0, P[1][1], P[1][2]], [0.0, P[2][1], P[2][2]]]

    def reset_horizontal(self, pos_xy, vel_xy, p_var: float, v_var: float) -> None:
        """Jump to a measurement (the first fix, or one after a long loss): the covariance
        starts again from the measurement's; the accelerometer bias is kept.  The jump of
        the output is counted in `resets`, as EKF2's xy_reset_counter / delta_xy (the first
        fix's reset counts too, as there)."""
        r = self.resets
        self.resets = r._replace(xy_count=r.xy_count + 1,
                                 dx_m=pos_xy[0] - (self.x[0][0] - self.lag[0][0]),
                                 dy_m=pos_xy[1] - (self.x[1][0] - self.lag[1][0]))
        for i in (0, 1):
            self.x[i][0], self.x[i][1] = pos_xy[i], vel_xy[i]
            self.lag[i] = [0.0, 0.0]
        b_var = self.P_h.P[2][2]
        self.P_h = Covariance(p_var, v_var, b_var)
        self.history.clear()
