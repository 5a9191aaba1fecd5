"""The paper's cascade as one object: position loop (eq. 44-45) -> attitude loop
(eq. 46-47) -> mixer (eq. 41), configured from the parameter table.

A parameter change reconfigures it at once (gains keep their integrators); the loop-rate
parameters are read by the firmware's scheduler at start.
"""
from __future__ import annotations

import math

from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.control.attitude_control import AttitudeController
from firmware_sim.control.mixer import mix
from firmware_sim.params import ParamStore
from firmware_sim.control.pid import PID
from firmware_sim.control.position_control import PositionController
from firmware_sim.types import (NO_SATURATION, AttitudeSetpoint, Estimate, MotorCommand, PositionSetpoint,
                    Saturation, VirtualInputs)

MIN_VERTICAL_ACCEL_FRACTION = 0.2   # keep at least 0.2 g of thrust: never command free fall


class Cascade:
    def __init__(self, params: ParamStore):
        self.params = params
        self._pids = {axis: PID(0.0, 0.0, 0.0) for axis in ("X", "Y", "Z", "RLL", "PIT", "YAW")}
        self.position = PositionController(self._pids["X"], self._pids["Y"], self._pids["Z"],
                                           mass_kg=1.0, g=GRAVITY_M_S2, max_thrust_n=1.0,
                                           tilt_max_rad=0.5, min_az_m_s2=1.0)
        self.attitude = AttitudeController(self._pids["RLL"], self._pids["PIT"], self._pids["YAW"],
                                           ixx=1.0, iyy=1.0, izz=1.0)
        self.saturation: Saturation = NO_SATURATION
        self.last_inputs = VirtualInputs(0.0, 0.0, 0.0, 0.0)
        self.configure()
        params.subscribe(lambda _name, _value: self.configure())

    def configure(self) -> None:
        """(Re)read every parameter the cascade uses."""
        p = self.params
        pos_prefix = {"X": "PSC", "Y": "PSC", "Z": "PSC", "RLL": "ATC", "PIT": "ATC", "YAW": "ATC"}
        for axis, pid in self._pids.items():
            pre = f"{pos_prefix[axis]}_{axis}_"
            pid.set_gains(p[pre + "P"], p[pre + "I"], p[pre + "D"])
        for axis in ("X", "Y"):
            self._pids[axis].i_limit = p["PSC_XY_IMAX"]
            self._pids[axis].d_cutoff_hz = p["PSC_D_FLT_HZ"]
        for axis in ("X", "Y", "Z"):
            self._pids[axis].i_zone = p["PSC_I_ZONE"]
        self._pids["Z"].i_limit = p["PSC_Z_IMAX"]
        self._pids["Z"].d_cutoff_hz = p["PSC_D_FLT_HZ"]
        for axis in ("RLL", "PIT", "YAW"):
            self._pids[axis].i_limit = p["ATC_IMAX"]
            self._pids[axis].d_cutoff_hz = p["ATC_D_FLT_HZ"]
            self._pids[axis].i_zone = p["ATC_I_ZONE"]
        mass = p["FRAME_MASS"]
        if p["CTRL_MIX_UNITY"]:       # eq. 49: pseudo units, l = b = d = 1
            self.mix_b = self.mix_l = self.mix_d = 1.0
        else:
            self.mix_b, self.mix_l, self.mix_d = p["FRAME_B"], p["FRAME_L"], p["FRAME_D"]
        # Motor limit from the thrust-to-weight ratio the firmware believes (real units).
        self.w_sq_max = p["MOT_TW_RATIO"] * mass * GRAVITY_M_S2 / (4.0 * p["FRAME_B"])
        self.max_thrust_n = 4.0 * self.mix_b * self.w_sq_max      # in the mixer's units
        self.hover_thrust_n = self.max_thrust_n / p["MOT_TW_RATIO"]
        pc = self.position
        pc.mass_kg, pc.max_thrust_n = mass, self.max_thrust_n
        pc.tilt_max_rad = math.radians(p["ANGLE_MAX_DEG"])
        pc.min_az_m_s2 = MIN_VERTICAL_ACCEL_FRACTION * GRAVITY_M_S2
        self.attitude.ixx, self.attitude.iyy, self.attitude.izz = (
            p["FRAME_IXX"], p["FRAME_IYY"], p["FRAME_IZZ"])

    def reset(self) -> None:
        """Clear integrators and filters (disarmed, landed, mode change to a manual mode)."""
        self.position.reset()
        self.attitude.reset()
        self.saturation = NO_SATURATION

    def position_step(self, est: Estimate, sp: PositionSetpoint, dt_s: float) -> AttitudeSetpoint:
        """eq. 45 then eq. 44, at the position-loop rate."""
        return self.position.update(est, sp, dt_s, self.saturation)

    def attitude_step(self, est: Estimate, sp: AttitudeSetpoint, dt_s: float) -> MotorCommand:
        """eq. 46-47 then eq. 41, at the attitude-loop rate."""
        u = self.attitude.update(est, sp, dt_s, self.saturation)
        self.last_inputs = u
        cmd, self.saturation = mix(u, self.mix_b, self.mix_l, self.mix_d, self.w_sq_max)
        return cmd
