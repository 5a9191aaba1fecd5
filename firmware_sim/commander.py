"""The commander: arming, modes, failsafes, home and the battery estimate; the firmware's
setpoint source.  It implements CommanderAPI (commander_api.py) for the MAVLink layer, which
speaks NED/FRD; everything is converted to the paper frame here, through frames.py, and
the mode logic (flight_modes.py) works in the paper frame.

Wiring:  fw = Firmware(params);  cmd = Commander(params, lat, lon, alt, firmware=fw)
(which sets fw.setpoint_source = cmd).  Firmware.update() calls cmd.update(sample, t_us)
at the position-loop rate; the answer is a PositionSetpoint (full cascade), an
AttitudeSetpoint (attitude loop alone) or None (disarmed).  API calls between updates act
on the next update; every delay counts in the vehicle time of the samples.
"""
from __future__ import annotations

import math
from typing import Callable

from . import frames
from .airframe import GRAVITY_M_S2
from .commander_api import MODES, VehicleStatus
from .commander_params import COMMANDER_PARAMS
from .flight_modes import FlightModes
from .land_detector import LandDetector
from .params import ParamStore
from .trajectory import Trajectory, YawSlew
from .types import NAN, AttitudeSetpoint, PositionSetpoint, SensorSample

# MAVLink severities, for pop_messages()
SEV_CRITICAL, SEV_WARNING, SEV_NOTICE, SEV_INFO = 2, 4, 5, 6
NOT_ARMABLE = ("RTL", "LAND", "AUTO")
MAX_TAKEOFF_ALT_M = 1000.0
MAX_MESSAGES = 32
_NAN3 = (NAN, NAN, NAN)


class GuidedTarget:
    """The last GUIDED target [paper frame]. kind: hold | pos | vel | acc | att."""

    def __init__(self) -> None:
        self.clear_to_hold()
        self.t_us = -(1 << 62)

    def clear_to_hold(self) -> None:
        self.kind = "hold"
        self.pos = self.vel = self.acc = None
        self.psi = self.psi_rate = None
        self.att = (0.0, 0.0)
        self.thrust_n = 0.0

    def set_position(self, pos, vel, t_us: int, acc=None) -> None:
        self.kind, self.pos, self.vel, self.acc, self.t_us = "pos", pos, vel, acc, t_us


class Commander(FlightModes):
    def __init__(self, params: ParamStore, home_lat_deg: float, home_lon_deg: float, home_alt_m: float,
                 firmware=None, on_reboot: Callable[[], None] | None = None,
                 initial_mode: str = "STABILIZE"):
        """params: the firmware's store (COMMANDER_PARAMS are added if missing).
        home_*: the boot position, also the origin of the local NED frame [deg, deg, m AMSL].
        firmware: the Firmware whose cascade this commands (hover/max thrust, telemetry).
        on_reboot: called by reboot() for the host to reset the physics."""
        missing = [d for d in COMMANDER_PARAMS if d.name not in params]
        if missing:
            params.add(missing)
        if initial_mode not in MODES:
            raise ValueError(f"unknown mode {initial_mode}")
        self.params = params
        self.origin = (float(home_lat_deg), float(home_lon_deg), float(home_alt_m))
        self.on_reboot = on_reboot
        self.initial_mode = initial_mode
        self.firmware = None
        self._prearm_hooks: list[Callable[[], str | None]] = []
        self.land_detector = LandDetector()
        self.traj = Trajectory()
        self.yaw = YawSlew()
        self.guided = GuidedTarget()
        self._messages: list[tuple[int, str]] = []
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
        self._batt_low_since = self._batt_crt_since = None
        self._batt_fs_level = 0                  # 0 none, 1 low, 2 critical (latched)
        self._man_fs = False
        self.guided.clear_to_hold()
        self.guided.t_us = -(1 << 62)
        self.land_detector.reset(landed=True)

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

    def _failsafes(self) -> None:
        p, t = self.params, self._t_us
        # Manual control lost while flying STABILIZE: nothing holds the throttle -> LAND.
        if self.mode == "STABILIZE" and not self.land_detector.landed and not self._sticks_fresh():
            self.message(SEV_CRITICAL, "Manual control lost: LAND")
            self._enter_mode("LAND")
        v = self._sample.battery_v
        if not (math.isfinite(v) and self.flying):
            return
        for level, name, since_attr, act in ((2, "BATT_CRT_VOLT", "_batt_crt_since", "BATT_FS_CRT_ACT"),
                                             (1, "BATT_LOW_VOLT", "_batt_low_since", "BATT_FS_LOW_ACT")):
            limit = p[name]
            if limit > 0.0 and v < limit:
                since = getattr(self, since_attr)
                if since is None:
                    setattr(self, since_attr, t)
                elif t - since >= p["BATT_LOW_TIMER"] * 1e6 and self._batt_fs_level < level:
                    self._batt_fs_level = level
                    action = int(p[act])
                    word = "critical" if level == 2 else "low"
                    target = {1: "LAND", 2: "RTL"}.get(action)
                    self.message(SEV_CRITICAL, f"Battery {word} ({v:.1f} V)" + (f": {target}" if target else ""))
                    if target and self.mode != "LAND" and not (target == "RTL" and self.mode == "RTL"):
                        self._enter_mode(target)
                    return
            else:
                setattr(self, since_attr, None)

    def _auto_disarm(self) -> bool:
        p, t = self.params, self._t_us
        if self.flying or not self.land_detector.landed:
            self._idle_since_us = None
            return False
        if self.mode == "LAND" or (self.mode == "RTL"):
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
        if not self.home_locked:
            self._set_home_here()
        self.flying = False
        self.takeoff_z = None
        self._reset_cascade()
        self._enter_mode(self.mode, force=True)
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
        if mode == "AUTO":
            return "AUTO: no mission"
        if (mode == "STABILIZE" and self.armed and not self.land_detector.landed and not self._sticks_fresh()):
            return "STABILIZE needs manual control input"
        self._enter_mode(mode)
        return None

    def _enter_mode(self, mode: str, force: bool = False) -> None:
        if mode == self.mode and not force:
            return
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
        if mode == "GUIDED":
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
        elif mode == "ALT_HOLD":
            pos = getattr(getattr(self.firmware, "cascade", None), "position", None)
            if pos is not None:      # the held x/y integrators would tilt the sticks' zero
                pos.x.reset()
                pos.y.reset()

    def takeoff(self, alt_m: float | None) -> str | None:
        if alt_m is None or not math.isfinite(alt_m) or alt_m == 0.0:
            alt_m = self.params["PILOT_TKO_ALT_M"]
        if not 0.0 < alt_m <= MAX_TAKEOFF_ALT_M:
            return f"take-off altitude {alt_m:g} m out of range (0, {MAX_TAKEOFF_ALT_M:g}]"
        if not self.armed:
            return "not armed"
        if self.mode != "GUIDED":
            reason = self.set_mode("GUIDED")
            if reason:
                return reason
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

    # --- GUIDED targets (NED in, paper frame inside) ----------------------------------
    def _guided_call(self, apply: Callable[[], None]) -> None:
        """Apply now in GUIDED; otherwise keep it for a switch to GUIDED within 1 s (MAVSDK
        sends the first offboard setpoint before the mode command)."""
        if self.mode == "GUIDED":
            apply()
        else:
            self._pending_guided = (self._t_us, apply)

    def _too_far(self, pos_paper) -> str | None:
        lim = self.params["HOME_MAX_DIST"]
        if math.hypot(pos_paper[0], pos_paper[1]) > lim or abs(pos_paper[2]) > lim:
            return f"target farther than HOME_MAX_DIST ({lim:g} m)"
        return None

    def reposition(self, pos_ned_m, yaw_rad) -> str | None:
        if not self.armed:
            return "not armed"
        if not self.flying:
            return "not flying: take off first"
        cur = self._current_target_paper()
        want = frames.paper_from_ned(*pos_ned_m)
        pos = tuple(w if math.isfinite(w) else c for w, c in zip(want, cur))
        reason = self._too_far(pos)
        if reason:
            return reason
        if self.mode != "GUIDED":
            self._enter_mode("GUIDED")
        g = self.guided
        g.set_position(pos, None, self._t_us)
        if yaw_rad is not None and math.isfinite(yaw_rad):
            g.psi, g.psi_rate = frames.paper_yaw_from_ned(yaw_rad), None
        self.takeoff_z = None
        return None

    def _current_target_paper(self) -> tuple[float, float, float]:
        g = self.guided
        if self.mode == "GUIDED" and g.kind == "pos":
            return g.pos
        return tuple(self.traj.pos)

    def set_speed(self, horizontal_m_s, vertical_m_s) -> str | None:
        for v, top, what in ((horizontal_m_s, 30.0, "horizontal"), (vertical_m_s, 10.0, "vertical")):
            if v is not None and math.isfinite(v) and v > top:
                return f"{what} speed {v:g} m/s above {top:g}"
        if horizontal_m_s is not None and math.isfinite(horizontal_m_s) and horizontal_m_s > 0:
            self._speed_h = float(horizontal_m_s)
        if vertical_m_s is not None and math.isfinite(vertical_m_s) and vertical_m_s > 0:
            self._speed_v = float(vertical_m_s)
        return None

    def set_position_target(self, pos_ned_m, vel_ned_m_s, acc_ned_m_s2, yaw_rad, yaw_rate_rad_s) -> str | None:
        if pos_ned_m is None and vel_ned_m_s is None and acc_ned_m_s2 is None \
                and yaw_rad is None and yaw_rate_rad_s is None:
            return "empty setpoint"
        pos = frames.paper_from_ned(*pos_ned_m) if pos_ned_m is not None else None
        vel = frames.paper_from_ned(*vel_ned_m_s) if vel_ned_m_s is not None else None
        acc = frames.paper_from_ned(*acc_ned_m_s2) if acc_ned_m_s2 is not None else None
        for v in (pos, vel, acc):
            if v is not None and not all(math.isfinite(c) for c in v):
                return "setpoint not finite"
        if pos is not None:
            reason = self._too_far(pos)
            if reason:
                return reason
        psi = frames.paper_yaw_from_ned(yaw_rad) if yaw_rad is not None else None
        psi_rate = (frames.paper_rates_from_frd(0.0, 0.0, yaw_rate_rad_s)[2]
                    if yaw_rate_rad_s is not None else None)

        def apply() -> None:
            g, t = self.guided, self._t_us
            if pos is not None:
                g.set_position(pos, vel, t, acc)
            elif vel is not None:
                g.kind, g.vel, g.acc, g.t_us = "vel", vel, None, t
            elif acc is not None:
                if g.kind not in ("vel", "acc"):
                    g.vel = tuple(self.traj.vel)
                g.kind, g.acc, g.t_us = "acc", acc, t
            else:
                g.t_us = t
                if g.kind == "hold":                    # yaw only: hold here, turn
                    g.set_position(self._current_target_paper(), None, t)
            if psi is not None:
                g.psi, g.psi_rate = psi, None
            elif psi_rate is not None:
                g.psi, g.psi_rate = None, psi_rate
            if pos is not None or vel is not None or acc is not None:
                self.takeoff_z = None           # a target replaces a take-off in progress

        self._guided_call(apply)
        return None

    def set_attitude_target(self, roll_rad, pitch_rad, yaw_rad, yaw_rate_rad_s, thrust_fraction) -> str | None:
        vals = [roll_rad, pitch_rad, thrust_fraction] + [v for v in (yaw_rad, yaw_rate_rad_s) if v is not None]
        if not all(math.isfinite(v) for v in vals):
            return "attitude target not finite"
        tilt_max = math.radians(self.params["ANGLE_MAX_DEG"]) if "ANGLE_MAX_DEG" in self.params else 0.6
        if abs(roll_rad) > tilt_max or abs(pitch_rad) > tilt_max:
            return f"attitude target beyond {math.degrees(tilt_max):.0f} deg"
        if not 0.0 <= thrust_fraction <= 1.0:
            return "thrust must be in [0, 1]"
        phi, theta, _ = frames.paper_euler_from_ned(roll_rad, pitch_rad, 0.0)
        psi = frames.paper_yaw_from_ned(yaw_rad) if yaw_rad is not None else None
        psi_rate = (frames.paper_rates_from_frd(0.0, 0.0, yaw_rate_rad_s)[2]
                    if yaw_rate_rad_s is not None else 0.0)
        thrust = thrust_fraction * self._max_n()

        def apply() -> None:
            g = self.guided
            g.kind, g.att, g.thrust_n, g.t_us = "att", (phi, theta), thrust, self._t_us
            g.psi, g.psi_rate = psi, (None if psi is not None else psi_rate)
            self.takeoff_z = None

        self._guided_call(apply)
        return None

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
            self.mode == "LAND" or (self.mode == "RTL" and self.rtl_phase == "land"))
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
            home_ned_m=frames.ned_from_paper(*self.home_pos))


_RUNNERS = {"STABILIZE": "_run_stabilize", "ALT_HOLD": "_run_alt_hold", "LOITER": "_run_loiter",
            "POSHOLD": "_run_loiter", "GUIDED": "_run_guided", "AUTO": "_run_brake",
            "RTL": "_run_rtl", "LAND": "_run_land", "BRAKE": "_run_brake"}
