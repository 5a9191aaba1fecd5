"""The commander's telemetry snapshot: VehicleStatus in NED/FRD (api.py), from the last
sensor sample, the firmware's last setpoints and motor command, home, the battery and the
acceleration estimates (kept here too)."""
from __future__ import annotations

import math

from firmware_sim import frames
from firmware_sim.commander.api import VehicleStatus
from firmware_sim.types import NAN, Estimate, SensorSample

_NAN3 = (NAN, NAN, NAN)


class AccelEstimate:
    """Acceleration [m/s^2; paper frame]: the differentiated velocity, low-passed 50 ms."""

    def __init__(self) -> None:
        self.acc = [0.0, 0.0, 0.0]
        self._prev_vel: tuple[float, float, float] | None = None

    def track(self, est: Estimate, dt: float) -> None:
        v = (est.vx_m_s, est.vy_m_s, est.vz_m_s)
        if self._prev_vel is not None and dt > 0.0:
            k = dt / (0.05 + dt)
            for i in range(3):
                a = (v[i] - self._prev_vel[i]) / dt
                if math.isfinite(a):
                    self.acc[i] += k * (a - self.acc[i])
        self._prev_vel = v


class BatteryEstimate:
    """Charge used [mAh], integrated from the measured current."""

    def __init__(self) -> None:
        self.consumed_mah = 0.0

    def track(self, sample: SensorSample, dt: float) -> None:
        if math.isfinite(sample.battery_a):
            self.consumed_mah += max(0.0, sample.battery_a) * dt / 3.6

    def remaining_pct(self, capacity_mah: float, sample: SensorSample | None) -> int:
        """0..100 of BATT_CAPACITY, -1 when unknown."""
        if capacity_mah <= 0.0 or sample is None or not math.isfinite(sample.battery_a):
            return -1
        return int(round(max(0.0, min(100.0, 100.0 * (1.0 - self.consumed_mah / capacity_mah)))))


def vehicle_status(c) -> VehicleStatus:
    """The status of Commander `c` (commander.py), from its public state."""
    ctx = c.ctx
    s = ctx.sample
    fw = c.firmware
    if s is not None:
        e = s.estimate
        pos = frames.ned_from_paper(e.x_m, e.y_m, e.z_m)
        vel = frames.ned_from_paper(e.vx_m_s, e.vy_m_s, e.vz_m_s)
        rpy = frames.ned_euler_from_paper(e.phi_rad, e.theta_rad, e.psi_rad)
        rates = frames.frd_rates_from_paper(e.wx_rad_s, e.wy_rad_s, e.wz_rad_s)
        bv, ba = s.battery_v, s.battery_a
    else:
        pos = vel = rates = (0.0, 0.0, 0.0)
        rpy = (0.0, 0.0, 0.0)
        bv = ba = NAN
    acc = frames.ned_from_paper(*c.accel.acc)
    armed = ctx.armed
    w_sq_max = fw.motor_w_sq_max if fw is not None else 0.0
    cmd = fw.motor_command if (armed and fw is not None) else None
    motors = tuple(math.sqrt(max(0.0, q)) for q in cmd) if cmd is not None else (0.0,) * 4
    thrust_frac = (sum(cmd) / (4.0 * w_sq_max)) if (cmd is not None and w_sq_max > 0) else 0.0
    psp = fw.position_setpoint if (armed and fw is not None) else None
    asp = fw.attitude_setpoint if (armed and fw is not None) else None
    if psp is not None:
        pos_sp = frames.ned_from_paper(psp.x_m, psp.y_m, psp.z_m)
        vel_sp = frames.ned_from_paper(psp.vx_m_s, psp.vy_m_s, psp.vz_m_s)
        yaw_sp = frames.ned_yaw_from_paper(psp.psi_rad)
    else:
        pos_sp = vel_sp = _NAN3
        yaw_sp = frames.ned_yaw_from_paper(asp.psi_rad) if asp is not None else NAN
    if asp is not None:
        att_sp = frames.ned_euler_from_paper(asp.phi_rad, asp.theta_rad, asp.psi_rad)
        thr_sp = asp.thrust_n / ctx.max_n()
    else:
        att_sp, thr_sp = _NAN3, 0.0
    mode = c.arbiter.active
    flight = ctx.flight
    in_landing = armed and flight.flying and mode.in_landing(ctx)
    return VehicleStatus(
        t_us=ctx.t_us, armed=armed, mode=mode.name, landed=c.land_detector.landed,
        in_takeoff=armed and flight.takeoff_z is not None, in_landing=in_landing,
        pos_ned_m=pos, vel_ned_m_s=vel, acc_ned_m_s2=acc,
        roll_rad=rpy[0], pitch_rad=rpy[1], yaw_rad=rpy[2], rate_frd_rad_s=rates,
        motor_w_rad_s=motors, motor_max_rad_s=math.sqrt(w_sq_max),
        thrust_fraction=min(1.0, max(0.0, thrust_frac)),
        pos_sp_ned_m=pos_sp, vel_sp_ned_m_s=vel_sp, yaw_sp_rad=yaw_sp,
        att_sp_rpy_rad=att_sp, thrust_sp_fraction=min(1.0, max(0.0, thr_sp)),
        home_lat_deg=ctx.home[0], home_lon_deg=ctx.home[1], home_alt_m=ctx.home[2],
        battery_v=bv, battery_a=ba,
        battery_remaining_pct=c.battery.remaining_pct(c.params["BATT_CAPACITY"], s),
        battery_consumed_mah=c.battery.consumed_mah,
        origin_lat_deg=c.origin[0], origin_lon_deg=c.origin[1], origin_alt_m=c.origin[2],
        home_ned_m=frames.ned_from_paper(*ctx.home_pos),
        guided_commanded=(mode.name == "GUIDED" and c.modes["GUIDED"].commanded(ctx)),
        estimator=fw.estimator_status(ctx.t_us) if fw is not None else None,
        sensors=s.raw if s is not None else None,
        **c.fence_monitor.telemetry())
