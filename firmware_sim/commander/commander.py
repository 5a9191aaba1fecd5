"""The commander: arming, modes, failsafes, home and the battery estimate; the firmware's
setpoint source.  It implements CommanderAPI (commander_api.py) for the MAVLink layer, which
speaks NED/FRD; everything is converted to the paper frame here, through frames.py, and
the mode logic (flight_modes.py, guided.py) works in the paper frame; the telemetry
snapshot is built in commander_status.py.

Wiring:  fw = Firmware(params);  cmd = Commander(params, lat, lon, alt, firmware=fw)
(which sets fw.setpoint_source = cmd).  Firmware.update() calls cmd.update(sample, t_us)
at the position-loop rate; the answer is a PositionSetpoint (full cascade), an
AttitudeSetpoint (attitude loop alone) or None (disarmed).  API calls between updates act
on the next update; every delay counts in the vehicle time of the samples.
"""
from __future__ import annotations

import math
from typing import Callable

from firmware_sim import frames
from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.modes.auto_mode import AutoMode
from firmware_sim.commander.api import MODES, VehicleStatus
from firmware_sim.commander.param_defs import COMMANDER_PARAMS
from firmware_sim.commander.status import vehicle_status
from firmware_sim.commander.failsafes import FAILSAFE_PARAMS, Failsafes
from firmware_sim.commander.fence_monitor import FenceMode
from firmware_sim.modes.flight_modes import FlightModes
from firmware_sim.control.gains import gain_inconsistency
from firmware_sim.nav.geofence import FENCE_PARAMS
from firmware_sim.modes.guided import GuidedMode, GuidedTarget
from firmware_sim.commander.land_detector import LandDetector
from firmware_sim.nav.mission import MissionStore
from firmware_sim.nav.rally import RALLY_PARAMS
from firmware_sim.params import ParamStore
from firmware_sim.nav.trajectory import Trajectory, YawSlew
from firmware_sim.types import AttitudeSetpoint, PositionSetpoint, SensorSample

# MAVLink severities, for pop_messages()
SEV_CRITICAL, SEV_WARNING, SEV_NOTICE, SEV_INFO = 2, 4, 5, 6
NOT_ARMABLE = ("RTL", "LAND")
MAX_TAKEOFF_ALT_M = 1000.0
MAX_MESSAGES = 32

# Every parameter table of the commander and its mixins; the Commander adds what a store
# lacks, and a host that reads a parameter file first builds its store with all of them.
COMMANDER_TABLES = COMMANDER_PARAMS + FAILSAFE_PARAMS + FENCE_PARAMS + RALLY_PARAMS


class Commander(GuidedMode, FlightModes, AutoMode, Failsafes, FenceMode):
    def __init__(self, params: ParamStore, home_lat_deg: float, home_lon_deg: float, home_alt_m: float,
                 firmware=None, on_reboot: Callable[[], None] | None = None,
                 initial_mode: str = "STABILIZE", guided_is_offboard: bool = False):
        """params: the firmware's store (COMMANDER_TABLES are added if missing).
        home_*: the boot position, also the origin of the local NED frame [deg, deg, m AMSL].
        firmware: the Firmware whose cascade this commands (hover/max thrust, telemetry).
        on_reboot: called by reboot() for the host to reset the physics.
        guided_is_offboard: GUIDED behaves as PX4's OFFBOARD (the px4 profile): it needs a
        setpoint stream to enter, and losing the stream is a failsafe (failsafes.py)."""
        missing = [d for d in COMMANDER_TABLES if d.name not in params]
        if missing:
            params.add(missing)
        if initial_mode not in MODES:
            raise ValueError(f"unknown mode {initial_mode}")
        self.params = params
        self.origin = (float(home_lat_deg), float(home_lon_deg), float(home_alt_m))
        self.on_reboot = on_reboot
        self.initial_mode = initial_mode
        self.guided_is_offboard = bool(guided_is_offboard)
        self.firmware = None
        self._prearm_hooks: list[Callable[[], str | None]] = []
        self.land_detector = LandDetector()
        self.traj = Trajectory()
        self.yaw = YawSlew()
        self.guided = GuidedTarget()
        self._messages: list[tuple[int, str]] = []
        self.mission = MissionStore()            # kept across reboots (as the parameters)
        self._configure_land_detector()
        params.subscribe(lambda name, _v: name.startswith("LAND_DET") and self._configure_land_detector())
        self._boot()
        if firmware is not None:
            self.attach(firmware)

    def attach(self, firmware) -> None:
        """Command this Firmware (and become its setpoint source)."""
        self.firmware = firmware
        firmware.setpoint_source = self

    def add_prearm_check(self, check: Callable[[], str | None]) -> None:
        """An extra pre-arm check (returns the refusal reason or None), e.g. gain sanity."""
        self._prearm_hooks.append(check)

    def _boot(self) -> None:
        self.mode = self.initial_mode
        self.armed = False
        self.flying = False
        self.home = self.origin
        self.home_locked = False
        self.home_pos = (0.0, 0.0, 0.0)         # home in the local paper frame
        self._t_us = 0
        self._last_t_us: int | None = None
        self._sample: SensorSample | None = None
        self._sticks = None                      # (x, y, z, r, t_us)
        self._speed_h = self._speed_v = None     # DO_CHANGE_SPEED overrides
        self.takeoff_z = None
        self.takeoff_xy = (0.0, 0.0)
        self.land_xy = (0.0, 0.0)
        self.rtl_phase = "climb"
        self.rtl_xy = (0.0, 0.0)
        self.rtl_z = 0.0
        self._liftoff_us = 0
        self._left_ground = False
        self._landed_since_us = None
        self._touchdown_us = 0
        self._idle_since_us = None
        self._arm_us = 0
        self._pending_guided = None
        self._acc = [0.0, 0.0, 0.0]
        self._prev_vel = None
        self._consumed_mah = 0.0
        self._failsafes_reset()
        self.guided.clear_to_hold()
        self.guided.t_us = -(1 << 62)
        self.land_detector.reset(landed=True)
        self._auto_reset()

    def _configure_land_detector(self) -> None:
        p = self.params
        self.land_detector.configure(p["LAND_DET_THR"], p["LAND_DET_VZ"], p["LAND_DET_TIME"])

    # --- the cascade's scale --------------------------------------------------------
    def _hover_n(self) -> float:
        c = getattr(self.firmware, "cascade", None)
        return c.hover_thrust_n if c is not None else self.params["FRAME_MASS"] * GRAVITY_M_S2

    def _max_n(self) -> float:
        c = getattr(self.firmware, "cascade", None)
        return c.max_thrust_n if c is not None else 2.0 * self._hover_n()

    def _g(self) -> float:
        return GRAVITY_M_S2

    def _reset_cascade(self) -> None:
        c = getattr(self.firmware, "cascade", None)
        if c is not None:
            c.reset()

    def message(self, severity: int, text: str) -> None:
        """Queue a STATUSTEXT for the MAVLink layer (pop_messages)."""
        if len(self._messages) < MAX_MESSAGES:
            self._messages.append((severity, text))

    def pop_messages(self) -> list[tuple[int, str]]:
        """Messages since the last call: (MAV_SEVERITY, text)."""
        out, self._messages = self._messages, []
        return out

    # --- the setpoint source ---------------------------------------------------------
    def update(self, sample: SensorSample, t_us: int) -> PositionSetpoint | AttitudeSetpoint | None:
        if self._last_t_us is None or t_us <= self._last_t_us:
            dt = 1.0 / self.params["POS_RATE_HZ"] if "POS_RATE_HZ" in self.params else 0.02
        else:
            dt = min(0.1, (t_us - self._last_t_us) / 1e6)
        self._last_t_us = self._t_us = t_us
        self._sample = sample
        est = sample.estimate
        self._track_accel(est, dt)
        self._track_battery(sample, dt)
        fw_att = getattr(self.firmware, "attitude_setpoint", None)
        demand = fw_att.thrust_n if (self.armed and fw_att is not None) else 0.0
        self.land_detector.update(t_us, sample.on_ground, est.vz_m_s, demand, self._hover_n())
        if self.flying and not self.land_detector.landed:
            self._left_ground = True
        if not self.armed:
            return None
        self._failsafes()
        self._fence_update(est)
        if self._auto_disarm():
            return None
        return getattr(self, _RUNNERS[self.mode])(est, dt)

    def _track_accel(self, est, dt: float) -> None:
        v = (est.vx_m_s, est.vy_m_s, est.vz_m_s)
        if self._prev_vel is not None and dt > 0.0:
            k = dt / (0.05 + dt)           # 50 ms low-pass on the differentiated velocity
            for i in range(3):
                a = (v[i] - self._prev_vel[i]) / dt
                if math.isfinite(a):
                    self._acc[i] += k * (a - self._acc[i])
        self._prev_vel = v

    def _track_battery(self, sample: SensorSample, dt: float) -> None:
        if math.isfinite(sample.battery_a):
            self._consumed_mah += max(0.0, sample.battery_a) * dt / 3.6

    def _remaining_pct(self) -> int:
        cap = self.params["BATT_CAPACITY"]
        if cap <= 0.0 or self._sample is None or not math.isfinite(self._sample.battery_a):
            return -1
        return int(round(max(0.0, min(100.0, 100.0 * (1.0 - self._consumed_mah / cap)))))

    def _auto_disarm(self) -> bool:
        p, t = self.params, self._t_us
        if self.flying or not self.land_detector.landed:
            self._idle_since_us = None
            return False
        if self.mode == "LAND" or (self.mode == "RTL") or self._auto_landed_done():
            since = max(self._touchdown_us, self._arm_us)
            if t - since >= p["LAND_DISARM_S"] * 1e6:
                self._disarm("Disarmed: landed")
                return True
            return False
        if p["DISARM_DELAY"] <= 0:
            return False
        if self.mode == "STABILIZE":
            fw_att = getattr(self.firmware, "attitude_setpoint", None)
            idle = (fw_att is None or fw_att.thrust_n <= 1.01 * p["MOT_SPIN_ARM"] * self._hover_n())
            if not idle:
                self._idle_since_us = None
                return False
        if self._idle_since_us is None:
            self._idle_since_us = t
        if t - self._idle_since_us >= p["DISARM_DELAY"] * 1e6:
            self._disarm("Auto disarm: idle on the ground")
            return True
        return False

    # --- arming ---------------------------------------------------------------------
    def prearm_reason(self) -> str | None:
        """Why arming would be refused now, or None (also SYS_STATUS's PREARM_CHECK bit)."""
        p, s = self.params, self._sample
        if s is None:
            return "no sensor data yet"
        e = s.estimate
        if not all(math.isfinite(v) for v in e):
            return "navigation solution not valid"
        if self.mode in NOT_ARMABLE:
            return f"mode {self.mode} is not armable"
        if not self.land_detector.landed:
            return "not landed"
        if self.mode == "AUTO" and (reason := self._auto_check()):
            return reason
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(e.phi_rad) * math.cos(e.theta_rad)))))
        if tilt > p["ARM_TILT_DEG"]:
            return f"tilted {tilt:.0f} deg (max {p['ARM_TILT_DEG']:.0f})"
        if math.isfinite(s.battery_v) and p["BATT_ARM_VOLT"] > 0.0 and s.battery_v < p["BATT_ARM_VOLT"]:
            return f"battery low: {s.battery_v:.1f} V < {p['BATT_ARM_VOLT']:.1f} V"
        if p["BATT_CRT_VOLT"] > 0.0 and p["BATT_LOW_VOLT"] > 0.0 and p["BATT_LOW_VOLT"] <= p["BATT_CRT_VOLT"]:
            return "parameters inconsistent: BATT_LOW_VOLT must exceed BATT_CRT_VOLT"
        if p["LAND_SPD_MS"] > p["WP_SPD_DN"] and p["LAND_SPD_HIGH_MS"] == 0.0:
            return "parameters inconsistent: LAND_SPD_MS exceeds WP_SPD_DN"
        if self._max_n() < 1.1 * self._hover_n():
            return "parameters inconsistent: thrust-to-weight ratio below 1.1"
        gains = gain_inconsistency(p)
        if gains:
            return f"parameters inconsistent: {gains}"
        fence = self._fence_prearm()
        if fence:
            return fence
        if self.mode == "STABILIZE" and self._sticks_fresh() and self._sticks[2] > 0.1:
            return "throttle too high"
        if self.mode in ("ALT_HOLD", "LOITER", "POSHOLD") and self._pilot_climb(self._sticks_now()[2]) > 0.0:
            return "throttle too high"
        for check in self._prearm_hooks:
            reason = check()
            if reason:
                return reason
        return None

    def arm(self, force: bool = False) -> str | None:
        if self.armed:
            return None
        if self._sample is None:
            return "no sensor data yet"
        if not force and self.params["ARMING_CHECK"]:
            reason = self.prearm_reason()
            if reason:
                return reason
        self.armed = True
        self._arm_us = self._t_us
        self._idle_since_us = None
        self._speed_h = self._speed_v = None
        self._batt_fs_level = 0
        self.failsafe = None
        if not self.home_locked:
            self._set_home_here()
        self.flying = False
        self.takeoff_z = None
        self._reset_cascade()
        self._enter_mode(self.mode, force=True, keep_guided=True)
        self.message(SEV_INFO, "Armed" + (" (forced)" if force else ""))
        return None

    def disarm(self, force: bool = False) -> str | None:
        if not self.armed:
            return None
        if not force and not self.land_detector.landed:
            return "in flight: land first (or force)"
        self._disarm("Disarmed" + (" (forced)" if force else ""))
        return None

    def _disarm(self, text: str) -> None:
        self.armed = False
        self.flying = False
        self.takeoff_z = None
        self.guided.clear_to_hold()
        self._idle_since_us = None
        self.message(SEV_INFO, text)

    # --- modes ----------------------------------------------------------------------
    def set_mode(self, mode: str) -> str | None:
        mode = str(mode).upper()
        if mode not in MODES:
            return f"unknown mode {mode}"
        if mode == self.mode:
            return None
        if mode == "AUTO" and (reason := self._auto_check()):
            return reason
        if (mode == "STABILIZE" and self.armed and not self.land_detector.landed and not self._sticks_fresh()):
            return "STABILIZE needs manual control input"
        if (mode == "GUIDED" and self.guided_is_offboard
                and self._t_us - self._offboard_t_us > self.params["COM_OF_LOSS_T"] * 1e6):
            return "Offboard needs a setpoint stream: send setpoints first"
        self._enter_mode(mode)
        return None

    def _enter_mode(self, mode: str, force: bool = False, keep_guided: bool = False) -> None:
        """Switch and start the mode from where the vehicle is (bumpless). keep_guided: at
        arming, keep a GUIDED target sent just before (the client streams it anyway)."""
        if mode == self.mode and not force:
            return
        if self.mode == "AUTO" and mode != "AUTO":
            self._auto_leave()
        self.mode = mode
        s = self._sample
        self.flying = self.armed and s is not None and not self.land_detector.landed
        if mode != "GUIDED":
            self.takeoff_z = None
        self._landed_since_us = None
        self._touchdown_us = self._t_us
        self._left_ground = True
        self._liftoff_us = self._t_us
        if s is None:
            return
        est = s.estimate
        self._hold_here(est)
        here_xy = (est.x_m, est.y_m)
        if mode == "GUIDED" and not keep_guided:
            self.guided.clear_to_hold()
            pend = self._pending_guided
            if pend is not None and self._t_us - pend[0] <= 1e6:
                pend[1]()
            self._pending_guided = None
        elif mode == "LAND":
            self.land_xy = here_xy
        elif mode == "RTL":
            self.rtl_phase = "climb" if self.flying else "land"
            self.rtl_xy = here_xy
            alt = self.params["RTL_ALT_M"]
            self.rtl_z = est.z_m if alt <= 0.0 else max(est.z_m, self.home_pos[2] + alt)
            self.land_xy = (self.home_pos[0], self.home_pos[1])
        elif mode == "AUTO":
            self._auto_enter()
        elif mode == "ALT_HOLD":
            pos = getattr(getattr(self.firmware, "cascade", None), "position", None)
            if pos is not None:      # the held x/y integrators would tilt the sticks' zero
                pos.x.reset()
                pos.y.reset()

    def takeoff(self, alt_m: float | None) -> str | None:
        if alt_m is None or math.isnan(alt_m) or alt_m == 0.0:   # unused param: NaN or 0
            alt_m = self.params["PILOT_TKO_ALT_M"]
        if not 0.0 < alt_m <= MAX_TAKEOFF_ALT_M:
            return f"take-off altitude {alt_m:g} m out of range (0, {MAX_TAKEOFF_ALT_M:g}]"
        if not self.armed:
            return "not armed"
        if self.mode != "GUIDED":        # a take-off needs no offboard stream (px4: Takeoff)
            self._enter_mode("GUIDED")
        est = self._sample.estimate
        self.takeoff_xy = (est.x_m, est.y_m)
        self.takeoff_z = self.home_pos[2] + alt_m
        if not self.flying:
            self._liftoff(est)
        self.message(SEV_INFO, f"Takeoff to {alt_m:.1f} m")
        return None

    def land(self) -> str | None:
        return self.set_mode("LAND")

    def return_to_launch(self) -> str | None:
        return self.set_mode("RTL")

    def manual_control(self, x: float, y: float, z: float, r: float) -> None:
        vals = (x, y, z, r)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
            return
        c = lambda v, lo: min(1.0, max(lo, float(v)))
        self._sticks = (c(x, -1.0), c(y, -1.0), c(z, 0.0), c(r, -1.0), self._t_us)

    # --- home, reboot -----------------------------------------------------------------
    def _set_home_here(self) -> None:
        e = self._sample.estimate
        n, east, d = frames.ned_from_paper(e.x_m, e.y_m, e.z_m)
        self.home = frames.global_from_ned(n, east, d, *self.origin)
        self.home_pos = (e.x_m, e.y_m, e.z_m)

    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float) -> str | None:
        if not all(math.isfinite(v) for v in (lat_deg, lon_deg, alt_m)):
            return "home not finite"
        if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
            return "home latitude/longitude out of range"
        ned = frames.ned_from_global(lat_deg, lon_deg, alt_m, *self.origin)
        pos = frames.paper_from_ned(*ned)
        if math.hypot(pos[0], pos[1]) > self.params["HOME_MAX_DIST"] or abs(pos[2]) > 10000.0:
            return "home too far from the local origin"
        self.home = (float(lat_deg), float(lon_deg), float(alt_m))
        self.home_pos = pos
        self.home_locked = True
        return None

    def set_home_current(self) -> str | None:
        """DO_SET_HOME with param1 = 1: here."""
        if self._sample is None:
            return "no position yet"
        self._set_home_here()
        self.home_locked = True
        return None

    def reboot(self) -> str | None:
        if self.armed:
            return "disarm first"
        self._boot()
        if self.on_reboot is not None:
            self.on_reboot()
        return None

    # --- telemetry --------------------------------------------------------------------
    def status(self) -> VehicleStatus:
        return vehicle_status(self)


_RUNNERS = {"STABILIZE": "_run_stabilize", "ALT_HOLD": "_run_alt_hold", "LOITER": "_run_loiter",
            "POSHOLD": "_run_loiter", "GUIDED": "_run_guided", "AUTO": "_run_auto",
            "RTL": "_run_rtl", "LAND": "_run_land", "BRAKE": "_run_brake"}
