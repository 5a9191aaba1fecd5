"""The commander's telemetry snapshot: VehicleStatus in NED/FRD (commander_api.py), from
the last sensor sample, the firmware's last setpoints and motor command, home and battery."""
from __future__ import annotations

import math

from firmware_sim import frames
from firmware_sim.commander.api import VehicleStatus
from firmware_sim.types import NAN

_NAN3 = (NAN, NAN, NAN)


def vehicle_status(self) -> VehicleStatus:
    """The status of Commander `self`."""
    s = self._sample
    fw = self.firmware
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
    acc = frames.ned_from_paper(*self._acc)
    cascade = getattr(fw, "cascade", None)
    w_sq_max = getattr(cascade, "w_sq_max", 0.0) or 0.0
    cmd = getattr(fw, "motor_command", None) if self.armed else None
    motors = tuple(math.sqrt(max(0.0, q)) for q in cmd) if cmd is not None else (0.0,) * 4
    thrust_frac = (sum(cmd) / (4.0 * w_sq_max)) if (cmd is not None and w_sq_max > 0) else 0.0
    psp = getattr(fw, "position_setpoint", None) if self.armed else None
    asp = getattr(fw, "attitude_setpoint", None) if self.armed else None
    if psp is not None:
        pos_sp = frames.ned_from_paper(psp.x_m, psp.y_m, psp.z_m)
        vel_sp = frames.ned_from_paper(psp.vx_m_s, psp.vy_m_s, psp.vz_m_s)
        yaw_sp = frames.ned_yaw_from_paper(psp.psi_rad)
    else:
        pos_sp = vel_sp = _NAN3
        yaw_sp = frames.ned_yaw_from_paper(asp.psi_rad) if asp is not None else NAN
    if asp is not None:
        att_sp = frames.ned_euler_from_paper(asp.phi_rad, asp.theta_rad, asp.psi_rad)
        thr_sp = asp.thrust_n / self._max_n()
    else:
        att_sp, thr_sp = _NAN3, 0.0
    in_landing = self.armed and self.flying and (
        self.mode == "LAND" or (self.mode == "RTL" and self.rtl_phase == "land")
        or self._auto_in_landing())
    fence = self._fence_telemetry()
    return VehicleStatus(
        t_us=self._t_us, armed=self.armed, mode=self.mode, landed=self.land_detector.landed,
        in_takeoff=self.armed and self.takeoff_z is not None, in_landing=in_landing,
        pos_ned_m=pos, vel_ned_m_s=vel, acc_ned_m_s2=acc,
        roll_rad=rpy[0], pitch_rad=rpy[1], yaw_rad=rpy[2], rate_frd_rad_s=rates,
        motor_w_rad_s=motors, motor_max_rad_s=math.sqrt(w_sq_max),
        thrust_fraction=min(1.0, max(0.0, thrust_frac)),
        pos_sp_ned_m=pos_sp, vel_sp_ned_m_s=vel_sp, yaw_sp_rad=yaw_sp,
        att_sp_rpy_rad=att_sp, thrust_sp_fraction=min(1.0, max(0.0, thr_sp)),
        home_lat_deg=self.home[0], home_lon_deg=self.home[1], home_alt_m=self.home[2],
        battery_v=bv, battery_a=ba, battery_remaining_pct=self._remaining_pct(),
        battery_consumed_mah=self._consumed_mah,
        origin_lat_deg=self.origin[0], origin_lon_deg=self.origin[1], origin_alt_m=self.origin[2],
        home_ned_m=frames.ned_from_paper(*self.home_pos),
        guided_commanded=(self.mode == "GUIDED" and self.takeoff_z is None
                          and self.guided.kind == "pos" and not self.guided.streamed),
        **fence)
