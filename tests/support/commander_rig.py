"""The Commander and the firmware fed with scripted sensor samples, no physics (paper frame):
the rig of the commander's logic tests."""
from firmware_sim.commander.commander import Commander
from firmware_sim.control.param_table import CASCADE_PARAMS
from firmware_sim.firmware import Firmware
from firmware_sim.params import ParamStore
from firmware_sim.types import Estimate, SensorSample

HOME = (47.397742, 8.545594, 488.0)


STEP_US = 20_000


class Rig:
    """Firmware + commander fed with scripted samples (paper frame)."""

    def __init__(self, **kw):
        self.params = ParamStore(CASCADE_PARAMS)
        self.fw = Firmware(self.params)
        self.reboots = 0
        self.c = Commander(self.params, *HOME, firmware=self.fw, on_reboot=self._reboot, **kw)
        self.t_us = 0
        self.state = dict(x_m=0.0, y_m=0.0, z_m=0.0, vx_m_s=0.0, vy_m_s=0.0, vz_m_s=0.0,
                          phi_rad=0.0, theta_rad=0.0, psi_rad=0.0, wx_rad_s=0.0, wy_rad_s=0.0,
                          wz_rad_s=0.0)
        self.on_ground = True
        self.battery_v, self.battery_a = 16.8, 0.3

    def _reboot(self):
        self.reboots += 1

    def run(self, seconds: float = STEP_US / 1e6):
        for _ in range(max(1, int(round(seconds * 1e6 / STEP_US)))):
            s = SensorSample(self.t_us, Estimate(**self.state), self.on_ground, self.battery_v, self.battery_a)
            self.fw.update(s, self.t_us)
            self.t_us += STEP_US
        return self.fw.position_setpoint or self.fw.attitude_setpoint

    def fly_at(self, z_m: float):
        self.state["z_m"] = z_m
        self.on_ground = False
